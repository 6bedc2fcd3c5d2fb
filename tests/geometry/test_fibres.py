"""Fibre lengths of Hill-type units over the joints' ranges (symbio.geometry.fibres)."""

from __future__ import annotations

import math

import pytest

from symbio.cli import main
from symbio.geometry.fibres import check_fibres, fibre_ranges
from symbio.geometry.posture import path_length
from symbio.model import ModelError, load_model, set_parameter


def test_ranges_hold_the_reference_posture_and_the_shortest_length():
    model = load_model("upper_limb_hill")
    ranges = fibre_ranges(model)
    assert set(ranges) == {"m1", "m2", "m3", "m4", "m5", "m6"}  # m7, m8 are ideal
    for name, r in ranges.items():
        # the file puts every fibre at l̃ = 1 at the reference posture, inside the range
        assert r.l_tilde_min < 1.0 < r.l_tilde_max, name
        # the reported shortest posture is where the reported slack is
        unit = model.muscle(name).physiology
        assert path_length(model, r.shortest, name) - unit.tendon_slack_length == (
            pytest.approx(r.slack))
    # m3 (a flexor) is shortest with the elbow fully flexed
    assert math.degrees(ranges["m3"].shortest["E"]) == pytest.approx(150.0)


def test_a_tendon_longer_than_the_unit_is_an_error_with_the_posture(capsys):
    model = set_parameter(load_model("upper_limb_hill"),
                          "muscles.m3.physiology.tendon_slack_length", "0.15 m")
    with pytest.raises(ModelError) as exc:
        check_fibres(model)
    text = str(exc.value)
    assert "muscles.m3.physiology.tendon_slack_length" in text and "E = 150 deg" in text


def test_check_prints_the_fibre_ranges(capsys):
    assert main(["check", "upper_limb_hill"]) == 0
    out = capsys.readouterr().out
    assert "Hill-type units" in out and "m3 " in out
    assert main(["check", "upper_limb"]) == 0
    assert "Hill-type units" not in capsys.readouterr().out


def test_compile_refuses_a_unit_without_fibre(tmp_path, capsys):
    import tomlkit

    from symbio.model import model_to_document

    model = set_parameter(load_model("upper_limb_hill"),
                          "muscles.m3.physiology.tendon_slack_length", "0.15 m")
    path = tmp_path / "bad.toml"
    path.write_text(tomlkit.dumps(model_to_document(model)))
    assert main(["compile", str(path), "-o", str(tmp_path / "out"), "--no-build", "-q"]) == 2
    err = capsys.readouterr().err
    assert "muscles.m3.physiology.tendon_slack_length" in err and "E = 150 deg" in err
    assert not (tmp_path / "out").exists()
