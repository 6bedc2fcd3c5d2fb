"""Effective paths are checked for a wrapping construction that exists over the joint
ranges: non-negative moment arms, an origin outside its first circle, and a common
tangent between consecutive circles — otherwise the forces would be NaN."""

from __future__ import annotations

from pathlib import Path

import pytest

from symbio.model import ModelError, load_model, loads_model

TEXT = Path("symbio/models/upper_limb.toml").read_text()


def test_negative_moment_arm_within_range_is_rejected():
    # the Table 1 polynomial of m1 is negative below α ≈ 15°, i.e. θ_E above 165°
    bad = TEXT.replace('range = ["0 deg", "150 deg"]', 'range = ["0 deg", "175 deg"]')
    with pytest.raises(ModelError) as e:
        loads_model(bad, "bad.toml", base_dir="symbio/models")
    assert "muscles.m1.path.joints.E.moment_arm" in str(e.value)
    assert "negative" in str(e.value)


def test_origin_inside_the_joint_circle_is_rejected():
    bad = TEXT.replace('origin = { body = "S1", at = ["260 mm", "5 mm"] }',
                       'origin = { body = "S1", at = ["300 mm", "5 mm"] }')
    with pytest.raises(ModelError) as e:
        loads_model(bad, "bad.toml", base_dir="symbio/models")
    msg = str(e.value)
    assert "muscles.m2.path.origin" in msg and "inside its largest moment arm" in msg


def test_joint_moved_close_to_the_origin_is_rejected():
    from symbio.model import set_parameter
    from symbio.model.library import planar_chain

    m = planar_chain(3, seed=11, extras=True, moving_support=False)
    origin = m.muscle("m2_1").path.origin.at  # effective path over J2, origin on S1
    with pytest.raises(ModelError) as e:
        set_parameter(m, "joints.J2.at", [origin[0] + 0.002, origin[1]])
    assert "muscles.m2_1.path.origin" in str(e.value)


def test_bundled_models_pass():
    for f in Path("symbio/models").glob("*.toml"):
        load_model(f)
