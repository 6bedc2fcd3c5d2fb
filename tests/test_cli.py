"""`symbio check`: summary of a valid model (exit 0), one clean message and exit 2 otherwise."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.cli import main

ROOT = Path(__file__).resolve().parents[1]
UPPER = ROOT / "symbio" / "models" / "upper_limb.toml"
UPPER_OI = ROOT / "symbio" / "models" / "upper_limb_oi.toml"

# seed 004 Table 1 (a, b, c, d) in mm/deg^k, and which joints each muscle crosses
TABLE1 = {
    "m1": (5.864e-05, -2.500e-02, 2.831e00, -2.760e01),
    "m2": (1.852e-05, -7.460e-03, 8.405e-01, -8.600e00),
    "m3": (4.321e-05, -1.587e-02, 1.671e00, -2.020e01),
    "m4": (4.321e-05, -1.976e-02, 2.587e00, -5.740e01),
    "m5": (-6.173e-06, 2.698e-03, -2.754e-01, 2.920e01),
    "m6": (-6.173e-06, 2.698e-03, -2.754e-01, 2.920e01),
}
SIGN = {  # + flexor, − extensor; shoulder arms are 25 mm (§2)
    "m1": {"E": 1},
    "m2": {"E": 1},
    "m3": {"E": 1},
    "m4": {"S": 1, "E": 1},
    "m5": {"S": -1, "E": -1},
    "m6": {"E": -1},
    "m7": {"S": -1},
    "m8": {"S": 1},
}


def expected_mm(muscle: str, joint: str, alpha_deg: float) -> float:
    if joint == "S":
        return SIGN[muscle]["S"] * 25.0
    a, b, c, d = TABLE1[muscle]
    return SIGN[muscle]["E"] * (a * alpha_deg**3 + b * alpha_deg**2 + c * alpha_deg + d)


def run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "symbio.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )


def muscle_arms(stdout: str) -> dict[str, dict[str, float]]:
    """{muscle: {joint: moment arm in mm}} from the muscles table of the summary."""
    out: dict[str, dict[str, float]] = {}
    for line in stdout.splitlines():
        m = re.match(r"\s+(m\d\w*)\s+(effective|points)\s", line)
        if m:
            arms = re.findall(r"\b([SE]): ([+-]\d+\.\d+)", line)
            out[m.group(1)] = {j: float(v) for j, v in arms}
    return out


@pytest.fixture(scope="module")
def upper_check():
    return run("check", "upper_limb")


def test_check_valid_model(upper_check):
    r = upper_check
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    out = r.stdout
    assert "degrees of freedom: 2" in out
    assert re.search(r"^segments \(2\)", out, re.M)
    assert re.search(r"^joints \(2", out, re.M)
    assert re.search(r"^\s+S1\s+3\.2\s+0\.311\s+0\.184\s+-0\.016\s+0\.035\s*$", out, re.M)
    assert re.search(r"^\s+S2\s+5\.2\s+0\.295\s+0\.256\s+-0\.005\s+0\.022\s*$", out, re.M)
    assert re.search(r"^\s+S\s+S0 -> S1", out, re.M)
    assert re.search(r"^\s+E\s+S1 -> S2", out, re.M)
    assert "valid model" in out


def test_check_lists_every_muscle_with_its_joints_and_moment_arms(upper_check):
    arms = muscle_arms(upper_check.stdout)
    assert sorted(arms) == [f"m{i}" for i in range(1, 9)]
    # reference posture θ_S = 30°, θ_E = 90°: included elbow angle α = 90°
    for muscle, joints in SIGN.items():
        assert set(arms[muscle]) == set(joints), muscle
        for joint in joints:
            assert arms[muscle][joint] == pytest.approx(
                expected_mm(muscle, joint, 90.0), abs=0.006
            ), (muscle, joint)
    assert arms["m4"]["E"] == pytest.approx(47, abs=0.5)  # DESIGN.md check


def test_check_pcsa_and_force_columns(upper_check):
    line = next(x for x in upper_check.stdout.splitlines() if re.match(r"\s+m7\s", x))
    assert "1500" in line and "1125" in line  # 1500 mm², F_max = 1500 mm² × 0.75 MPa


def test_check_posture_option():
    r = run("check", UPPER, "--posture", "E=0", "--posture", "S=10")
    assert r.returncode == 0, r.stderr
    arms = muscle_arms(r.stdout)
    assert arms["m4"]["E"] == pytest.approx(20.04, abs=0.01)  # α = 180°: ~20 mm
    for muscle in TABLE1:
        assert arms[muscle]["E"] == pytest.approx(expected_mm(muscle, "E", 180.0), abs=0.006)
    assert "reference theta = 0 deg (included 180 deg)" in r.stdout
    assert "reference theta = 10 deg" in r.stdout


def test_check_points_paths_report_geometric_moment_arms(capsys):
    """For the oi variant, m5 and m6 report −∂l/∂θ (here by finite differences)."""
    from symbio.geometry.posture import path_length
    from symbio.model import load_model

    assert main(["check", str(UPPER_OI)]) == 0
    arms = muscle_arms(capsys.readouterr().out)
    model = load_model(UPPER_OI)
    theta = {"S": math.radians(30), "E": math.radians(90)}
    h = 1e-6
    for muscle, joints in (("m5", "SE"), ("m6", "E")):
        path = model.muscle(muscle).path
        for j in joints:
            lp = path_length(model, dict(theta, **{j: theta[j] + h}), path)
            lm = path_length(model, dict(theta, **{j: theta[j] - h}), path)
            assert arms[muscle][j] == pytest.approx(-(lp - lm) / (2 * h) * 1e3, abs=0.006)
    assert set(arms["m6"]) == {"E"}


def test_check_unknown_posture_joint(capsys):
    assert main(["check", str(UPPER), "--posture", "W=10"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("symbio: error: ") and "unknown joint" in err and "W" in err


def test_check_bad_posture_value():
    r = run("check", UPPER, "--posture", "E=ninety")
    assert r.returncode != 0
    assert "not a number" in r.stderr
    assert "Traceback" not in r.stderr + r.stdout


def test_check_missing_file():
    r = run("check", "models/no_such_model.toml")
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.startswith("symbio: error: models/no_such_model.toml: no such file")
    assert "bundled models, by name: upper_limb" in r.stderr
    assert "Traceback" not in r.stderr


def test_check_invalid_model(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(UPPER.read_text(encoding="utf-8").replace('"3.2 kg"', '"3.2 m"'))
    r = run("check", bad)
    assert r.returncode == 2
    assert r.stdout == ""
    assert f"{bad}: segments.S1.mass (line " in r.stderr
    assert "expected a mass" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1  # one clear message
    assert "Traceback" not in r.stderr


def test_main_returns_two_in_process(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[model\n")
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad} (line 1): invalid TOML" in err


def test_usage_error_exits_with_argparse_status():
    r = run("check")
    assert r.returncode == 2 and "usage" in r.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["solve", "upper_limb", "--p", "0"],
        ["solve", "upper_limb", "--cost", "pseudoinverse", "--coords", "natural"],
        ["solve", "upper_limb", "-o", "/proc/no/such/dir/r.csv"],
        ["compile", "upper_limb", "-o", "/proc/no/such/dir", "--no-build"],
        ["solve", "upper_limb", "--solver", "newton"],  # p = 2: a QP
        ["solve", "upper_limb", "--p", "1", "--solver", "daqp"],
        ["solve", "upper_limb", "--cost", "pseudoinverse", "--solver", "ipopt"],
    ],
)
def test_bad_command_line_values_exit_2(args):
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", *args, "-q"], capture_output=True, text=True
    )
    assert done.returncode == 2, done.stderr
    assert "symbio: error:" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize(
    "coords", ["absolute_angles", "joint", "joint_angles", "natural", "absolute", "matrix_r"]
)
def test_equations_lists_every_set(coords, capsys):
    assert main(["equations", "upper_limb", "--coords", coords, "--matrix", "mass_matrix"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# model upper_limb, coordinates: ")
    assert "# q: [" in out and "mass_matrix: " in out


def test_equations_default_set_and_constraints(capsys):
    assert main(["equations", "upper_limb"]) == 0
    assert "coordinates: absolute_angles" in capsys.readouterr().out
    assert main(["equations", "upper_limb", "--coords", "natural"]) == 0
    assert "# constraints: length_S1, length_S2, S_x, S_y" in capsys.readouterr().out


def test_output_into_a_closed_pipe_is_not_an_error():
    done = subprocess.run(
        f"{sys.executable} -m symbio.cli equations upper_limb | head -1",
        shell=True, capture_output=True, text=True, cwd=ROOT, timeout=120,
    )
    assert done.stdout.startswith("# model upper_limb") and done.stderr == ""


COMMANDS = ("check", "equations", "compile", "solve", "study", "reproduce", "cache",
            "export-osim", "import-osim")


@pytest.mark.parametrize("command", COMMANDS)
def test_quiet_and_verbose_mean_the_same_on_every_command(command):
    from symbio.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    flags = {s for a in sub._actions for s in a.option_strings}
    assert {"-q", "--quiet", "-v", "--verbose"} <= flags
    with pytest.raises(SystemExit):  # one or the other
        parser.parse_args([command, "-q", "-v"])


def test_compile_quiet_prints_one_line_and_verbose_the_table(tmp_path):
    quiet = run("compile", UPPER, "-o", tmp_path / "k", "--coords", "joint", "--no-build", "-q")
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout.strip().splitlines() == [f"wrote 7 files to {tmp_path / 'k'}/"]
    assert quiet.stderr == ""
    plain = run("compile", UPPER, "-o", tmp_path / "k", "--coords", "joint", "--no-build",
                "--force")
    assert "ops after CSE" not in plain.stdout and "derivation (absolute_angles)" in plain.stdout
    loud = run("compile", UPPER, "-o", tmp_path / "k", "--coords", "joint", "--no-build", "-v",
               "--force")
    assert "ops after CSE" in loud.stdout and "absolute_angles_mass_matrix" in loud.stdout


def test_compile_of_an_unchanged_model_reuses_the_package(tmp_path):
    """An up-to-date package is not derived again (issue 13: recompile <= 1 s); anything
    that differs — a damaged file, other coordinate sets or targets, --force, the model
    file (even a comment) — writes it again."""
    out = tmp_path / "k"
    args = ("compile", UPPER, "-o", out, "--coords", "absolute_angles")
    first = run(*args, "-q")
    assert first.returncode == 0 and "wrote 7 files" in first.stdout, first.stderr
    stamp = {f.name: f.stat().st_mtime_ns for f in out.iterdir() if f.is_file()}
    again = run(*args)
    assert again.returncode == 0 and "is up to date" in again.stdout, again.stderr
    assert {f.name: f.stat().st_mtime_ns for f in out.iterdir() if f.is_file()} == stamp
    # its library removed: built again, the package kept
    for lib in (out / "_build").glob("*.so"):
        lib.unlink()
    rebuilt = run(*args)
    assert "is up to date" in rebuilt.stdout and list((out / "_build").glob("*.so"))
    with open(out / "kernels.c", "a") as fh:
        fh.write("/* edited */\n")
    for changed in ((), ("--force",), ("--targets", "c,python")):
        redo = run(*args, *changed, "-q")
        assert redo.returncode == 0 and "wrote" in redo.stdout, (changed, redo.stdout)
    assert "up to date" in run(*args[:-1], "absolute_angles", "--targets", "c,python").stdout
    other = run("compile", UPPER, "-o", out, "--coords", "joint", "-q")
    assert "wrote" in other.stdout
    # the model file edited (a comment: the same content hash, another file)
    model = tmp_path / "m.toml"
    model.write_text(Path(UPPER).read_text())
    own = ("compile", model, "-o", tmp_path / "k2", "--coords", "joint", "--no-build")
    assert "wrote" in run(*own, "-q").stdout
    assert "up to date" in run(*own).stdout
    with open(model, "a") as fh:
        fh.write("# a comment\n")
    assert "wrote" in run(*own, "-q").stdout
    # made by another generator (an edited checkout of the same version): derived again
    assert "up to date" in run(*own).stdout
    manifest = json.loads((tmp_path / "k2" / "manifest.json").read_text())
    assert manifest["generator_fingerprint"].startswith(manifest["generator"].split()[1] + "+")
    manifest["generator_fingerprint"] += "0"
    (tmp_path / "k2" / "manifest.json").write_text(json.dumps(manifest))
    assert "wrote" in run(*own, "-q").stdout
    assert "up to date" in run(*own).stdout


def test_study_takes_a_motion_file_and_p(tmp_path):
    """`symbio study … --motion FILE` studies one's own motion (its own frames), and the
    cost power is spelled --p as in solve (--P still read)."""
    from symbio.model import load_model
    from symbio.motion import load_motion, save_trajectory

    model = load_model("upper_limb")
    path = tmp_path / "m.mot"
    save_trajectory(path, load_motion(model, "synthetic", frames=101, resample=1,
                                      output="samples"))
    done = run("study", "costs", "upper_limb", "--motion", path, "--p", "2",
               "-o", tmp_path / "st")
    assert done.returncode == 0, done.stderr
    # the file was made from the synthetic task and says so: the label follows it
    assert done.stdout.startswith("SYNTHETIC motion")
    text = (tmp_path / "st" / "costs.csv").read_text()
    assert "p2" in text and "p3" not in text  # p = 1..2 only
    rows = [r for r in text.splitlines() if r and r[0].isdigit()]
    assert len(rows) == 101  # the file's frames


def test_reproduce_reads_a_motion_file_with_the_reading_options(tmp_path):
    """`symbio reproduce --motion FILE` takes the same reading options as solve (an angle
    file without an inDegrees line, its unit given on the command line; its own frames)."""
    from symbio.model import load_model
    from symbio.motion import load_motion, save_trajectory

    model = load_model("upper_limb")
    path = tmp_path / "m.mot"
    save_trajectory(path, load_motion(model, "synthetic", frames=70, resample=1,
                                      output="samples"))
    bare = tmp_path / "bare.mot"
    bare.write_text("\n".join(s for s in path.read_text().splitlines()
                              if not s.startswith("inDegrees")) + "\n")
    refused = run("reproduce", "--motion", bare, "-o", tmp_path / "r0", "-q")
    assert refused.returncode == 2 and "--in-degrees or --in-radians" in refused.stderr
    done = run("reproduce", "--motion", bare, "--in-degrees", "-o", tmp_path / "r", "-q")
    assert done.returncode == 0, done.stderr
    costs = (tmp_path / "r" / "costs.csv").read_text().splitlines()  # one motion: one folder
    assert len([r for r in costs if r and r[0].isdigit()]) == 70


def test_angle_columns_follow_the_segments_whatever_the_joints_order(tmp_path):
    """A model file listing the elbow before the shoulder: θ_S is still the shoulder's."""
    pd = pytest.importorskip("pandas")
    text = UPPER.read_text(encoding="utf-8")
    s_start, e_start = text.index("[joints.S]"), text.index("[joints.E]")
    end = text.index("# --- markers")
    swapped = text[:s_start] + text[e_start:end] + text[s_start:e_start] + text[end:]
    model = tmp_path / "swapped.toml"
    model.write_text(swapped, encoding="utf-8")
    assert run("solve", model, "-o", tmp_path / "r.csv", "-q").returncode == 0
    frame = pd.read_csv(tmp_path / "r.csv")
    assert math.degrees(frame["theta_S"][0]) == pytest.approx(0.0, abs=1e-9)  # flexion task
    assert math.degrees(frame["theta_E"][0]) == pytest.approx(10.0, abs=1e-9)


@pytest.mark.parametrize(
    "args,phrase",
    [
        (["reproduce", "--frames", "input"], "--frames without a motion file"),
        (["draw", "upper_limb", "--map", "a=E"], "--map without a motion file"),
        (["draw", "upper_limb", "--task", "overhead"], "give --motion synthetic"),
    ],
)
def test_reading_options_without_a_motion_are_an_error(args, phrase, tmp_path):
    done = run(*args, "-o", tmp_path / "x.png" if args[0] == "draw" else tmp_path / "r")
    assert done.returncode == 2 and phrase in done.stderr


def test_monte_carlo_takes_the_motion_options(tmp_path):
    done = run("study", "montecarlo", "upper_limb", "--frames", "input", "--samples", "2",
               "--workers", "1", "-o", tmp_path / "mc", "-q")
    assert done.returncode == 0, done.stderr
    report = (tmp_path / "mc" / "report.md").read_text()
    assert "| frames per sample | 90 |" in report  # the task's own K = 90, not the refit


def test_reproduce_reads_an_angle_csv_of_mapped_names(tmp_path):
    """A CSV whose columns are all --map names is angles, not markers (as in solve)."""
    import numpy as np

    t = np.linspace(0, 1.79, 90)
    rows = ["# inDegrees=yes", "time,shoulder_flex,elbow_flex"]
    rows += [f"{x:.17g},{10 * np.sin(x):.17g},{60 + 40 * np.sin(2 * x):.17g}" for x in t]
    path = tmp_path / "allmap.csv"
    path.write_text("\n".join(rows) + "\n")
    done = run("reproduce", "--motion", path, "--map", "shoulder_flex=S", "--map",
               "elbow_flex=E", "-o", tmp_path / "r", "-q")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "r" / "report.md").is_file()


def test_solver_choices_are_static_optimizations():
    """The parser's --solver choices (written out: it imports no solver) are
    StaticOptimization's."""
    from symbio.cli import SOLVER_CHOICES
    from symbio.optimize.static import SOLVERS

    assert set(SOLVER_CHOICES) == set(SOLVERS) and SOLVER_CHOICES[0] == "auto"


def test_solve_p3_by_newton_or_by_ipopt(tmp_path):
    """``--p 3`` by Newton steps (the default) and by IPOPT give the same forces."""
    import json

    out = {}
    for solver in ("auto", "ipopt"):
        csv = tmp_path / f"{solver}.csv"
        r = run("solve", "upper_limb", "--p", "3", "--solver", solver, "-q", "-o", csv)
        assert r.returncode == 0, r.stderr
        out[solver] = np.genfromtxt(csv, delimiter=",", names=True, dtype=None,
                                    encoding="utf-8")
        meta = json.loads(csv.with_name(csv.name + ".json").read_text())
        assert meta["solver"].startswith("newton" if solver == "auto" else "ipopt"), meta
    a, b = out["auto"], out["ipopt"]
    forces = [n for n in a.dtype.names if n.startswith("F_")]
    assert len(forces) == 8 and (a["status"] == "optimal").all()
    for name in forces:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-6 * np.abs(b[name]).max())
