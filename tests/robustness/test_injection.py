"""A model file is data (issue 11; ../shared/DESIGN.md, "Trust").

- Every name (model, support, segment, joint, muscle, marker, sub-muscles of a split,
  renames) follows one grammar, and anything else is a located ModelError (exit 2).
- No two names map to one identifier of the generated code (kernel parameters,
  coordinates, intermediates): a ModelError naming both keys, from ``symbio check`` on.
- Free text (title, full names, assumptions, notes, folder names) is escaped for every
  place it lands: it cannot break out of a C comment, a Python docstring or comment, a
  CSV or .sto header line or a Markdown cell. Each break-out is tried in each field; the
  generated package still compiles, imports and loads in every target, and the payloads —
  which would create a marker file if they ran — never run.
"""

from __future__ import annotations

import ast
import csv
import json
import re
import subprocess
import sys
import types
import warnings
from pathlib import Path

import numpy as np
import pytest

from symbio.codegen import compile_model
from symbio.codegen.escape import TEXT_LIMIT, c_comment, py_comment, py_text
from symbio.model import ModelError, loads_model, rename, split_muscle
from symbio.model.names import MAX_NAME_LENGTH, check_name
from symbio.model.text import one_line

ROOT = Path(__file__).resolve().parents[2]


# -- a small model whose every name can be replaced ------------------------------------------


def q(text: str) -> str:
    """A TOML basic string (JSON's escapes are TOML's)."""
    return json.dumps(text)


def chain(
    *,
    model="chain",
    support="S0",
    seg1="A",
    seg2="B",
    j1="b_c",
    j2="c",
    mus1="a",
    mus2="d",
    marker="tip",
    title="two links",
    full_name="a muscle",
    assumptions=("an assumption",),
) -> str:
    """The TOML text of a two-link chain with two effective muscles (constant arms)."""
    seg = '\nmass = "2 kg"\nlength = "0.3 m"\ncom = ["0.15 m", "0 m"]\ninertia = "0.02 kg m^2"\n'
    return f"""
[model]
name = {q(model)}
title = {q(title)}
assumptions = [{", ".join(q(a) for a in assumptions)}]

[support]
name = {q(support)}

[segments.{q(seg1)}]{seg}
[segments.{q(seg2)}]{seg}
[joints.{q(j1)}]
parent = {q(support)}
child = {q(seg1)}

[joints.{q(j2)}]
parent = {q(seg1)}
child = {q(seg2)}

[muscles.{q(mus1)}]
pcsa = "100 mm^2"
full_name = {q(full_name)}
[muscles.{q(mus1)}.path]
type = "effective"
origin = {{ body = {q(support)}, at = ["-0.1 m", "0 m"] }}
insertion = {{ body = {q(seg1)} }}
[muscles.{q(mus1)}.path.joints.{q(j1)}]
action = "flexor"
moment_arm = "20 mm"

[muscles.{q(mus2)}]
pcsa = "100 mm^2"
full_name = {q(full_name)}
[muscles.{q(mus2)}.path]
type = "effective"
origin = {{ body = {q(seg1)}, at = ["0.1 m", "0 m"] }}
insertion = {{ body = {q(seg2)} }}
[muscles.{q(mus2)}.path.joints.{q(j2)}]
action = "flexor"
moment_arm = "20 mm"

[markers]
{q(marker)} = {{ body = {q(seg2)}, at = ["0.3 m", "0 m"] }}
"""


def write(tmp_path: Path, text: str, name: str = "model.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def cli(*args, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "symbio.cli", *map(str, args)],
        cwd=cwd or ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_chain_model_is_valid():
    m = loads_model(chain())
    assert [j.name for j in m.joints] == ["b_c", "c"] and len(m.muscles) == 2


# -- 1. the name grammar ---------------------------------------------------------------------

BAD_NAMES = [
    "",
    "m-1",
    "a b",
    "x*/y",
    'q"',
    "q'",
    "t\tab",
    "new\nline",
    "cr\r",
    "nul\x00",
    "sep\u2028x",
    "1st",
    "_x",
    "é",
    "x" * (MAX_NAME_LENGTH + 1),
    "x" * 10_000,
    "a.b",
    "a;b",
    "$x",
    "x\\",
]

#: where each kind of name sits in the chain model, and the key its error names
KINDS = {
    "model": ("model", lambda n: "model.name"),
    "support": ("support", lambda n: "support.name"),
    "segment": ("seg1", lambda n: f"segments.{n}"),
    "joint": ("j1", lambda n: f"joints.{n}"),
    "muscle": ("mus1", lambda n: f"muscles.{n}"),
    "marker": ("marker", lambda n: f"markers.{n}"),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("bad", BAD_NAMES, ids=lambda s: repr(s)[:20])
def test_a_name_outside_the_grammar_is_a_located_model_error(kind, bad):
    arg, key = KINDS[kind]
    with pytest.raises(ModelError) as err:
        loads_model(chain(**{arg: bad}))
    e = err.value
    assert e.key == key(bad)
    assert f"invalid {kind} name" in e.message and "ASCII letter" in e.message
    assert str(MAX_NAME_LENGTH) in e.message


@pytest.mark.parametrize("kind", KINDS)
def test_a_name_of_the_longest_length_is_accepted(kind):
    arg, _ = KINDS[kind]
    name = ("N" + "_9" * MAX_NAME_LENGTH)[:MAX_NAME_LENGTH]
    assert len(name) == MAX_NAME_LENGTH
    m = loads_model(chain(**{arg: name}))
    assert name in {m.name, m.support.name, *m.body_names, *(j.name for j in m.joints),
                    *(mu.name for mu in m.muscles), *(mk.name for mk in m.markers)}


@pytest.mark.parametrize("bad", ["m-1", "new\nline", "x*/y", "x" * 300])
def test_check_exits_2_naming_the_key(tmp_path, bad):
    done = cli("check", write(tmp_path, chain(mus1=bad)))
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert "invalid muscle name" in done.stderr and "muscles." in done.stderr


def test_split_and_rename_names_follow_the_grammar():
    m = loads_model(chain())
    with pytest.raises(ModelError, match="invalid sub-muscle name") as err:
        split_muscle(m, "a", 2, names=["a1", "a-2"])
    assert err.value.key == "names[1]"
    with pytest.raises(ModelError, match="invalid sub-muscle name"):
        split_muscle(m, "a", 2, names=['a"""', "a2"])
    long = "a" * (MAX_NAME_LENGTH - 1)
    with pytest.raises(ModelError, match="more than 64") as err:  # <muscle>_<i> grows
        split_muscle(loads_model(chain(mus1=long)), long, 30)
    assert err.value.key == "muscle"
    with pytest.raises(ModelError, match="invalid model name") as err:
        rename(m, "chain */ x")
    assert err.value.key == "model.name"
    assert [mu.name for mu in split_muscle(m, "a", 2).muscles] == ["aa", "ab", "d"]


def test_a_variant_file_with_a_bad_name_exits_2(tmp_path):
    write(tmp_path, chain(), "base.toml")
    v = write(
        tmp_path,
        'base = "base.toml"\n[model]\nname = "v"\n'
        '[[changes]]\nop = "split"\nmuscle = "a"\ninto = 2\nnames = ["a1", "a 2"]\n',
        "v.toml",
    )
    done = cli("check", v)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert "invalid sub-muscle name" in done.stderr
    v.write_text('base = "base.toml"\n[model]\nname = "v\\u2028"\n', encoding="utf-8")
    done = cli("check", v)
    assert done.returncode == 2 and "invalid model name" in done.stderr, done.stderr


def test_check_name_is_the_grammar():
    assert check_name("S1", "k") == "S1"
    for bad in BAD_NAMES:
        with pytest.raises(ModelError):
            check_name(bad, "k")
    with pytest.raises(ModelError, match="a string"):
        check_name(3, "k")


# -- 2. one identifier per thing ---------------------------------------------------------------


def test_two_names_joining_into_one_parameter_are_rejected_naming_both_keys(tmp_path):
    """muscle a crossing joint b_c and muscle a_b crossing joint c both make a_b_c_r."""
    text = chain(mus1="a", j1="b_c", mus2="a_b", j2="c")
    model = loads_model(text)  # each name is fine on its own
    from symbio.formulations.identifiers import check_identifiers

    with pytest.raises(ModelError) as err:
        check_identifiers(model)
    msg = err.value.message
    assert "'a_b_c_r'" in msg
    assert "muscles.a.path.joints.b_c" in msg and "muscles.a_b.path.joints.c" in msg
    with pytest.raises(ModelError, match="a_b_c_r"):
        compile_model(model, tmp_path / "pkg", coords=["joint"], build_c=False)
    assert not (tmp_path / "pkg").exists()
    path = write(tmp_path, text)
    for args in (["check", path], ["compile", path, "-q", "--no-build", "-o", tmp_path / "o"]):
        done = cli(*args)
        assert done.returncode == 2, (args, done.stderr)
        assert "Traceback" not in done.stderr and "a_b_c_r" in done.stderr
        assert "muscles.a.path" in done.stderr and "muscles.a_b.path" in done.stderr
    # the same model with distinct identifiers is fine
    check_identifiers(loads_model(chain(mus1="a", j1="b_c", mus2="d", j2="c")))


def test_a_coordinate_and_a_parameter_of_one_name_are_rejected(tmp_path):
    """Segments 'phi' and 'm': the mass of phi and the angle of m are both phi_m."""
    from symbio.formulations import derive
    from symbio.formulations.identifiers import check_identifiers

    model = loads_model(chain(seg1="phi", seg2="m"))
    with pytest.raises(ModelError) as err:
        check_identifiers(model)
    msg = err.value.message
    assert "'phi_m'" in msg and "segments.phi.mass" in msg and "'segments.m'" in msg
    with pytest.raises(ModelError, match="phi_m"):
        derive(model, "absolute_angles")
    done = cli("check", write(tmp_path, chain(seg1="phi", seg2="m")))
    assert done.returncode == 2 and "phi_m" in done.stderr, done.stderr


def test_an_intermediate_of_the_same_name_as_a_parameter_is_rejected(tmp_path):
    """Segment 'rne_w' has the mass rne_w_m; the angular velocity of segment 'm' in the
    recursive inverse dynamics is the intermediate rne_w_m too."""
    model = loads_model(chain(seg1="rne_w", seg2="m"))
    with pytest.raises(ModelError, match="rne_w_m") as err:
        compile_model(model, tmp_path / "pkg", coords=["joint_angles"], build_c=False)
    assert "segments.rne_w.mass" in err.value.message
    assert not (tmp_path / "pkg").exists()


def test_a_joint_named_like_a_default_end_marker_is_rejected():
    text = chain(j2="B_end").replace('[markers]\n"tip" = { body = "B", at = ["0.3 m", "0 m"] }\n',
                                     "")
    with pytest.raises(ModelError, match="default marker 'B_end'") as err:
        loads_model(text)
    assert err.value.key == "joints.B_end"


def test_the_bundled_and_test_models_have_distinct_identifiers():
    from symbio.formulations.identifiers import check_identifiers
    from symbio.model import load_model
    from symbio.model.library import planar_chain

    for name in ("upper_limb", "upper_limb_oi", "upper_limb_m4split", "upper_limb_points"):
        check_identifiers(load_model(name))
    check_identifiers(load_model(ROOT / "tests" / "data" / "leg.toml"))
    for extras in (False, True):
        check_identifiers(planar_chain(4, extras=extras))


# -- 3. free text, escaped for every place it lands ------------------------------------------


def payloads(marker: Path) -> dict[str, str]:
    """Break-outs of each target; each creates ``marker`` if it ever runs."""
    m = str(marker)
    c_run = f'extern int system(const char *); __attribute__((constructor)) static void ' \
            f'symbio_pwn(void) {{ system("touch {m}"); }}'
    py_run = f"import pathlib; pathlib.Path({m!r}).touch()"
    return {
        "c_comment_end": f"*/ {c_run} /*",
        "c_newline": f"x\n{c_run}\n",
        "c_include": "x\n#include </dev/zero>\n",
        "c_trigraph_splice": "x ??/",
        "c_backslash_end": "x \\",
        "py_triple_double": f'"""\n{py_run}\n"""',
        "py_triple_single": f"'''\n{py_run}\n'''",
        "py_backslash_end": "x\\",
        "py_escapes": "\\N{oops} \\x \\u12 \\",
        "py_newline_comment": f"x\n{py_run}\n# ",
        "nul": f"x\x00{py_run}",
        "line_separators": f"x\u2028{py_run}\u2029{c_run}\x85\x0b\x0c\r",
        "control": "x\x1b[31mred\x07\x08",
        "long": "x" * 100_000 + f'"""{py_run}"""',
    }


PAYLOAD_NAMES = list(payloads(Path("/m")))


def _python_sources(pkg: Path):
    for path in sorted(pkg.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # an invalid escape is a SyntaxWarning
            compile(text, str(path), "exec")
        yield path, text


@pytest.mark.parametrize("which", PAYLOAD_NAMES)
def test_free_text_cannot_break_out_of_generated_code(tmp_path, which):
    marker = tmp_path / "MARKER"
    payload = payloads(marker)[which]
    text = chain(title=payload, full_name=payload, assumptions=(payload, "second"))
    model = loads_model(text)
    assert model.title == payload and model.assumptions[0] == payload  # data, kept as given

    # symbio check prints it on one line, without control characters
    path = write(tmp_path, text)
    done = cli("check", path)
    assert done.returncode == 0, done.stderr
    assert all(line.isprintable() for line in done.stdout.splitlines()), done.stdout
    assert done.stdout.count("OK:") == 1

    pkg = tmp_path / "gen" / "chain"
    compile_model(model, pkg, coords=["joint"], targets=["c", "python", "casadi"])
    _assert_nothing_runs(pkg, marker, f"'chain' ({one_line(payload, TEXT_LIMIT)})")


@pytest.mark.parametrize("which", PAYLOAD_NAMES)
def test_text_in_c_comments_cannot_break_out(tmp_path, which, monkeypatch):
    """Free text of a model file reaches Python docstrings only; the C comments hold the
    model's name and the kernels' descriptions. A model built in Python (no parser, no
    name grammar) and descriptions carrying each payload: still escaped."""
    import dataclasses

    import symbio.codegen.emit as emit

    marker = tmp_path / "MARKER"
    payload = payloads(marker)[which]
    # (a library file name is made of the model name: a long one is a file name too long)
    model = dataclasses.replace(loads_model(chain()), name=payload[:60], title=payload)

    def context(sl, *args):
        return dict(made(sl, *args), doc=payload)

    made = emit._kernel_context
    monkeypatch.setattr(emit, "_kernel_context", context)
    pkg = tmp_path / "gen" / "chain"
    compile_model(model, pkg, coords=["joint"], targets=["c", "python", "casadi"])
    assert "__attribute__" in (pkg / "kernels.c").read_text() or "attribute" not in payload
    _assert_nothing_runs(pkg, marker, None)


def _assert_nothing_runs(pkg: Path, marker: Path, title: str | None) -> None:
    assert not marker.exists()
    # every Python file parses, and the title is the docstring's text, exactly
    for p, source in _python_sources(pkg):
        if p.name == "__init__.py" and title is not None:
            doc = ast.get_docstring(ast.parse(source), clean=False)
            assert doc.splitlines()[0] == f"Generated kernels of model {title}."
        for node in ast.walk(ast.parse(source)):
            assert not (isinstance(node, ast.Name) and node.id == "pathlib"), p
    # the C sources hold only their own preprocessor lines and no constructor
    for name in ("kernels.c", "kernels.h"):
        src = (pkg / name).read_text(encoding="utf-8")
        assert "\x00" not in src and "\u2028" not in src
        directives = [s for s in src.splitlines() if s.lstrip().startswith("#")]
        own = r"#(include (<math.h>|\"kernels.h\")|ifndef |ifdef __cplusplus$|define |endif)"
        assert all(re.match(own, d) for d in directives), directives
        # and the only C++ guard is kernels.h's extern "C" block
        assert src.count("extern \"C\"") == (name == "kernels.h")
        comments_closed = re.sub(r"/\*.*?\*/", "", src, flags=re.S)
        assert "__attribute__((" not in comments_closed and 'system("' not in comments_closed

    # import it, build and load the C library, run every target: nothing runs
    probe = (
        "import sys, numpy; sys.path.insert(0, sys.argv[1]); import chain as k\n"
        "q = numpy.array([0.1, 0.2])\n"
        "for b in ('numpy', 'c'):\n"
        "    kern = k.load(b); assert kern.backend == b\n"
        "    kern.absolute_angles_mass_matrix(q)\n"
        "k.load('casadi')['absolute_angles_mass_matrix'](q, k.DEFAULT_PARAMETERS)\n"
        "print(k.__doc__.splitlines()[0][:60])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe, str(pkg.parent)], capture_output=True, text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert not marker.exists(), "a payload ran"


def test_a_folder_name_cannot_break_out_of_the_package_docstring(tmp_path):
    marker = tmp_path / "MARKER"
    folder = tmp_path / f'p"""; open({str(marker)!r}, "w"); """\\'
    compile_model(loads_model(chain()), folder, coords=["joint"], targets=["python"],
                  build_c=False)
    source = (folder / "__init__.py").read_text(encoding="utf-8")
    list(_python_sources(folder))
    assert f"import {folder.name} as k" in ast.get_docstring(ast.parse(source))
    from symbio.kernels import import_package

    pkg = import_package(folder, fresh=True)
    assert pkg.load("numpy").backend == "numpy"
    assert not marker.exists()


@pytest.mark.parametrize("which", PAYLOAD_NAMES)
def test_the_escapes_of_each_target(which):
    payload = payloads(Path("/m"))[which]
    c = c_comment(payload)
    assert c.isprintable() and "*/" not in c and "/*" not in c and "??" not in c
    assert not c.endswith("\\") and len(c) <= TEXT_LIMIT
    compiled = compile(f'"""{py_text(payload)}"""', "<t>", "eval")
    assert eval(compiled) == one_line(payload, TEXT_LIMIT)
    assert "\n" not in py_comment(payload) and py_comment(payload).isprintable()


# -- CSV, .sto and Markdown ------------------------------------------------------------------


def _solution(notes: str):
    from symbio.solve import MotionSolution

    K = 3
    return MotionSolution(
        model="chain", coords="absolute_angles", cost="stress", p=2.0,
        time=np.arange(K) * 0.1, muscle_names=("a", "d"), joint_names=("b_c", "c"),
        sigma=np.ones((K, 2)), force=np.ones((K, 2)),
        reactions={"b_c": np.zeros((K, 2)), "c": np.zeros((K, 2))},
        status=np.array(["optimal"] * K), residual=np.zeros(K),
        solution=types.SimpleNamespace(solver="test"), synthetic=True, notes=notes,
        force_max=np.full(2, 10.0),
    )


@pytest.mark.parametrize("which", PAYLOAD_NAMES)
def test_notes_stay_in_the_json_sidecar_and_sto_headers(tmp_path, which):
    import json

    from symbio.motion.formats.sto import read_sto_table

    payload = payloads(tmp_path / "m")[which] + "\nsecond\tline\r\nend"
    sol = _solution(payload)
    sol.to_csv(tmp_path / "r.csv")
    lines = (tmp_path / "r.csv").read_text(encoding="utf-8").split("\n")
    rows = list(csv.reader(s for s in lines if s))
    assert rows[0][:2] == ["time", "status"] and len(rows) == 4  # no text in the table
    meta = json.loads((tmp_path / "r.csv.json").read_text(encoding="utf-8"))
    notes = meta["motion"]["notes"]
    assert all(n.isprintable() for n in notes) and notes[-1] == "end"

    sol.to_sto(tmp_path / "r.sto")
    for name in ("r.sto", "r_activation.sto"):
        raw = (tmp_path / name).read_text(encoding="utf-8").split("\n")
        end = raw.index("endheader")
        assert all(s.isprintable() and "\t" not in s for s in raw[:end])
        assert read_sto_table(tmp_path / name).t.size == 3


@pytest.mark.parametrize("which", PAYLOAD_NAMES)
def test_notes_stay_in_their_markdown_line(tmp_path, which):
    from symbio.studies import write_report
    from symbio.studies.tables import md_cell

    payload = payloads(tmp_path / "m")[which] + "\n# heading | cell <script>x</script> [l](j:x)"
    cell = md_cell(payload)
    bare = re.sub(r"\\.", "", cell)  # what is left when the escaped characters are taken out
    assert cell.isprintable() and not any(c in bare for c in "<[]|\\")
    report = write_report([], tmp_path / "rep", notes=[payload])
    text = report.read_text(encoding="utf-8").split("\n")
    quoted = [s for s in text if s.startswith("> ")]
    assert quoted == [f"> {cell}"]
    assert not any(s.startswith("# heading") for s in text)


# -- names and text from OpenSim --------------------------------------------------------------


def _opensim() -> bool:
    from tests.opensim.test_opensim import _opensim_available

    return _opensim_available()


@pytest.fixture(scope="module")
def osim_file(tmp_path_factory) -> Path:
    if not _opensim():
        pytest.skip("opensim is not importable in a subprocess")
    out = tmp_path_factory.mktemp("osim") / "points.osim"
    done = subprocess.run(
        [sys.executable, "-m", "symbio.opensim.export", "upper_limb_points", str(out)],
        capture_output=True, text=True, cwd=out.parent, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    return out


@pytest.mark.parametrize("bad", ["m-1", "a.b", "1st", "m&amp;1", "x" * 65])
def test_an_opensim_name_outside_the_grammar_is_refused(osim_file, tmp_path, bad):
    xml = osim_file.read_text(encoding="utf-8")
    edited, count = re.subn(r'<PathActuator name="m1">', f'<PathActuator name="{bad}">', xml)
    assert count == 1
    src = write(tmp_path, edited, "bad.osim")
    done = cli("import-osim", src, "-o", tmp_path / "out.toml", cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert "PathActuator" in done.stderr and "is not a symbio name" in done.stderr
    assert not (tmp_path / "out.toml").exists()


@pytest.mark.parametrize("bad, becomes", [("W-1", "W_1"), ("R.Heel", "R_Heel"),
                                          ("1st", "m_1st"), ("W&amp;1", "W_1")])
def test_an_opensim_marker_name_is_made_a_symbio_name(osim_file, tmp_path, bad, becomes):
    """OpenSim's own models name markers R.Heel: they are renamed, and the notes say so
    (a name that cannot be made one, 65 characters, is still refused)."""
    xml = osim_file.read_text(encoding="utf-8")
    edited, count = re.subn(r'<Marker name="W">', f'<Marker name="{bad}">', xml)
    assert count == 1
    src = write(tmp_path, edited, "bad.osim")
    out = tmp_path / "out.toml"
    done = cli("import-osim", src, "-o", out, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert f"-> {becomes}" in done.stdout
    assert f"{becomes} = " in out.read_text(encoding="utf-8")
    long = re.sub(r'<Marker name="W">', f'<Marker name="{"x" * 65}">', xml)
    done = cli("import-osim", write(tmp_path, long, "long.osim"), "-o", tmp_path / "l.toml",
               cwd=tmp_path)
    assert done.returncode == 2 and "Marker" in done.stderr


def test_an_opensim_file_name_stays_in_its_comment(osim_file, tmp_path):
    src = tmp_path / "odd\nname ]] [model] x.osim"
    src.write_bytes(osim_file.read_bytes())
    out = tmp_path / "out.toml"
    done = cli("import-osim", src, "-o", out, "--support-name", "S0", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    first = out.read_text(encoding="utf-8").splitlines()[0]
    assert first.startswith("# Imported from the OpenSim model odd name ]] [model] x.osim")
    from symbio.model import load_model

    assert load_model(out).title.endswith("x.osim")
