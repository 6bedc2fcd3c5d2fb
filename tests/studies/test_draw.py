"""``symbio draw`` (issue 12): the model's segments, joints, markers and muscles' lines of
action at a posture (checked against the geometry worked by hand), or a GIF over a motion."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from symbio.model import load_model
from symbio.studies.draw import DrawError, draw_model, model_shapes

UPPER = load_model("upper_limb")
POINTS = load_model("upper_limb_points")
L1, L2 = 0.311, 0.295  # seed 004 Table 2


def test_segments_and_joints_by_hand():
    """φ is measured from the downward vertical, counter-clockwise: with the shoulder at
    90° the arm points along +x; with the elbow at 90° more the forearm points up."""
    s = model_shapes(UPPER, {"S": math.pi / 2, "E": math.pi / 2})
    np.testing.assert_allclose(s["segments"]["S1"], [[0, 0], [L1, 0]], atol=1e-12)
    np.testing.assert_allclose(s["segments"]["S2"], [[L1, 0], [L1, L2]], atol=1e-12)
    np.testing.assert_allclose(s["joints"]["E"], [L1, 0], atol=1e-12)
    hang = model_shapes(UPPER, {})
    np.testing.assert_allclose(hang["segments"]["S2"][1], [0, -L1 - L2], atol=1e-12)
    assert set(s["markers"]) == {"S", "E", "W"}


def test_effective_paths_are_circles_of_their_moment_arm():
    """m1 about the elbow at θ_E = 90° (α = 90°): Table 1's cubic, by hand."""
    a, b, c, d = 5.864e-05, -2.500e-02, 2.831e00, -2.760e01  # mm / deg^k
    alpha = 90.0
    r = (a * alpha**3 + b * alpha**2 + c * alpha + d) * 1e-3
    s = model_shapes(UPPER, {"S": 0.3, "E": math.pi / 2})
    (centre, radius), = s["muscles"]["m1"]["circles"]
    assert radius == pytest.approx(r, rel=1e-12)
    np.testing.assert_allclose(centre, s["joints"]["E"])
    assert len(s["muscles"]["m4"]["circles"]) == 2  # m4 crosses S and E


def test_points_paths_run_through_their_points():
    s = model_shapes(POINTS, {"S": 0.0, "E": 0.0})
    for m in POINTS.muscles:
        line = s["muscles"][m.name]["line"]
        pts = m.path.as_path_points()
        assert line.shape == (len(pts), 2)
        for p, xy in zip(pts, line, strict=True):
            if p.body == "S1":  # hanging arm: ξ down, η towards +x
                np.testing.assert_allclose(xy, [p.at[1], -p.at[0]], atol=1e-12)


@pytest.mark.parametrize("suffix,magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"),
                                          (".pdf", b"%PDF")])
def test_draw_writes_each_format(tmp_path, suffix, magic):
    out = draw_model(POINTS, tmp_path / f"m{suffix}", {"E": 1.0})
    assert out.read_bytes().startswith(magic)


def test_a_gif_over_a_motion(tmp_path):
    from PIL import Image

    from symbio.motion import load_motion

    traj = load_motion(UPPER, "synthetic")
    out = draw_model(UPPER, tmp_path / "m.gif", motion=traj)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 60


def test_draw_errors(tmp_path):
    with pytest.raises(DrawError, match="pictures are written as png, pdf, svg, gif"):
        draw_model(UPPER, tmp_path / "m.bmp")
    with pytest.raises(DrawError, match="a .gif animates a motion"):
        draw_model(UPPER, tmp_path / "m.gif")
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "draw", "upper_limb", "--posture", "X=3",
         "-o", str(tmp_path / "m.png")], capture_output=True, text=True,
    )
    assert done.returncode == 2 and "unknown joint(s) X" in done.stderr


def test_the_command(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "draw", "upper_limb", "--posture", "E=90",
         "-o", str(tmp_path / "m.svg")], capture_output=True, text=True,
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "m.svg").read_bytes().startswith(b"<?xml")
