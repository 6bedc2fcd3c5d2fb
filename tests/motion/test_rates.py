"""A motion file that carries velocities and accelerations (``<column>_d``,
``<column>_dd``) is used exactly, at its frames, without smoothing (issue 12)."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.model import Coordinate, load_model
from symbio.motion import MotionError, load_motion, save_trajectory, synthetic_trajectory
from symbio.solve import solve_motion

MODEL = load_model("upper_limb")
EXACT = synthetic_trajectory(MODEL)  # the analytic motion: φ, φ̇, φ̈ in closed form


@pytest.mark.parametrize("suffix", [".mot", ".csv"])
def test_the_file_s_rates_are_used_exactly(tmp_path, suffix):
    path = save_trajectory(tmp_path / f"m{suffix}", EXACT, rates=True)
    got = load_motion(MODEL, path)  # whatever the default smoothing: the file is exact
    np.testing.assert_array_equal(got.t, EXACT.t)
    for a in ("phi", "phi_d", "phi_dd", "r_S", "r_S_d", "r_S_dd"):
        np.testing.assert_allclose(getattr(got, a), getattr(EXACT, a), rtol=0, atol=1e-12,
                                   err_msg=a)
    assert "exact: velocities and accelerations from the file" in got.notes
    # without the rate columns the same samples are smoothed, with a visible error
    plain = save_trajectory(tmp_path / f"p{suffix}", EXACT)
    smoothed = load_motion(MODEL, plain, resample=1, output="samples")
    assert np.abs(smoothed.phi_dd - EXACT.phi_dd).max() > 1e-3


def test_solving_the_file_equals_solving_the_exact_motion(tmp_path):
    path = save_trajectory(tmp_path / "m.mot", EXACT, rates=True)
    a = solve_motion(MODEL, path)
    b = solve_motion(MODEL, EXACT)
    f_max = np.array([m.force_max for m in MODEL.muscles])
    assert np.abs(a.force - b.force).max() < 1e-9 * f_max.max()


def _columns(path):
    lines = path.read_text().splitlines()
    k = lines.index("endheader") + 1
    return lines, k


def _drop(path, out, drop):
    lines, k = _columns(path)
    cols = lines[k].split("\t")
    keep = [i for i, c in enumerate(cols) if c not in drop]
    head = [s.replace(f"nColumns={len(cols)}", f"nColumns={len(keep)}") for s in lines[:k]]
    rows = ["\t".join(r.split("\t")[i] for i in keep) for r in lines[k:]]
    out.write_text("\n".join([*head, *rows]) + "\n")
    return out


@pytest.mark.parametrize(
    "drop,phrase",
    [
        (("E_d", "E_dd"), "given for ['S'] but not for ['E']"),
        (("E_dd",), "have only one of"),
        (("S0_x_d",), "needs the support's too"),
    ],
)
def test_incomplete_rates_are_an_error(tmp_path, drop, phrase):
    path = save_trajectory(tmp_path / "m.mot", EXACT, rates=True)
    with pytest.raises(MotionError, match=phrase.replace("[", r"\[").replace("]", r"\]")):
        load_motion(MODEL, _drop(path, tmp_path / "d.mot", drop))


def test_smoothing_an_exact_motion_is_refused(tmp_path):
    path = save_trajectory(tmp_path / "m.mot", EXACT, rates=True)
    with pytest.raises(MotionError, match="used exactly, at its own frames, without smoothing"):
        load_motion(MODEL, path, lowpass=6.0)


def test_a_rate_of_nothing_is_an_unknown_column(tmp_path):
    path = save_trajectory(tmp_path / "m.mot", EXACT, rates=True)
    lines, k = _columns(path)
    n = len(lines[k].split("\t"))
    head = [s.replace(f"nColumns={n}", f"nColumns={n + 1}") for s in lines[:k]]
    bad = tmp_path / "x.mot"
    bad.write_text("\n".join([*head, lines[k] + "\tX_dd",
                              *[r + "\t0.0" for r in lines[k + 1:]]]) + "\n")
    with pytest.raises(MotionError, match="unknown column.*X_dd"):
        load_motion(MODEL, bad)


def test_a_mapped_angle_s_rates_take_its_sign(tmp_path):
    """elbow_ext = 150° − θ_E: its rates are −θ̇_E, −θ̈_E (the offset has none)."""
    path = save_trajectory(tmp_path / "m.mot", EXACT, rates=True)
    lines, k = _columns(path)
    cols = lines[k].split("\t")
    rows = []
    for line in lines[k + 1:]:
        v = line.split("\t")
        for c in ("E", "E_d", "E_dd"):
            i = cols.index(c)
            v[i] = repr((150.0 if c == "E" else 0.0) - float(v[i]))
        rows.append("\t".join(v))
    cols = [{"E": "elbow_ext", "E_d": "elbow_ext_d", "E_dd": "elbow_ext_dd"}.get(c, c)
            for c in cols]
    other = tmp_path / "o.mot"
    other.write_text("\n".join([*lines[:k], "\t".join(cols), *rows]) + "\n")
    names = {"elbow_ext": ("E", Coordinate("elbow_ext", -1.0, np.radians(150.0)))}
    got = load_motion(MODEL, other, names=names)
    np.testing.assert_allclose(got.phi_dd, EXACT.phi_dd, rtol=0, atol=1e-12)
