"""Readers and writers: round trips, OpenSim formats, and clean errors for bad files."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.motion import (
    MarkerData,
    MotionError,
    read_angles,
    read_markers,
    read_sto,
    read_sto_table,
    synthetic_task,
    write_csv,
    write_markers,
    write_sto,
)
from tests.motion._util import upper, write

T = np.linspace(0.0, 1.0, 11)
THETA = {"S": 0.3 + 0.2 * np.sin(3 * T), "E": 1.2 - 0.5 * np.cos(2 * T)}
SUPPORT = {"S0_x": 0.002 * T, "S0_y": -0.001 * T**2}


# -- markers ---------------------------------------------------------------------------------


@pytest.mark.parametrize("units", ["m", "mm"])
def test_marker_csv_round_trip(tmp_path, units):
    data = synthetic_task(upper(), noise_std=1e-3)
    path = write_markers(tmp_path / "m.csv", data, units=units)
    text = path.read_text()
    assert f"# units={units}" in text and "# synthetic=yes" in text and "SYNTHETIC" in text
    back = read_markers(path)
    assert back.synthetic and back.notes == data.notes and back.source == str(path)
    np.testing.assert_array_equal(back.t, data.t)
    for n in data.markers:
        np.testing.assert_allclose(back.markers[n], data.markers[n], rtol=1e-15, atol=1e-17)


def test_marker_csv_units_option(tmp_path):
    path = write(tmp_path / "m.csv", "time,S_x,S_y\n0,1000,0\n0.1,1001,2\n")
    assert np.allclose(read_markers(path, units="mm").markers["S"][1], [1.001, 0.002])
    assert np.allclose(read_markers(path).markers["S"][1], [1001, 2])  # metres by default
    labelled = write(tmp_path / "l.csv", "# units=mm\ntime,S_x,S_y\n0,1000,0\n0.1,1001,2\n")
    with pytest.raises(MotionError, match="units='mm' but units='m'"):
        read_markers(labelled, units="m")
    with pytest.raises(MotionError, match="length"):
        read_markers(path, units="kg")


@pytest.mark.parametrize("axes", [("X", "Y"), ("-Z", "Y"), ("Y", "X")])
def test_trc_round_trip(tmp_path, axes):
    data = synthetic_task(upper())
    path = write_markers(tmp_path / "m.trc", data, units="mm", axes=axes)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("PathFileType\t4\t(X/Y/Z)\tm.trc\tSYNTHETIC")
    assert lines[3].split("\t")[:3] == ["Frame#", "Time", "S"]
    back = read_markers(path, axes=axes)
    assert back.synthetic and back.notes == data.notes
    np.testing.assert_allclose(back.t, data.t, rtol=0, atol=1e-15)
    for n in data.markers:
        np.testing.assert_allclose(back.markers[n], data.markers[n], atol=1e-15)
    if axes != ("X", "Y"):  # read with the default axes, the plane is another one
        assert not np.allclose(read_markers(path).markers["W"], data.markers["W"])


OPENSIM_TRC = (
    "PathFileType\t4\t(X/Y/Z)\ttrial.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n"
    "50.00\t50.00\t3\t2\tmm\t50.00\t1\t3\n"
    "Frame#\tTime\tS\t\t\tE\t\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n"
    "\n"
    "1\t0.00\t0\t0\t5\t0\t-311\t5\t\n"  # a trailing tab
    "2\t0.02\t1\t0\t5\t10\t-311\t5\n"
    "3\t0.04\t2\t0\t5\t20\t-310\t5\n"
)


def test_trc_opensim_style_file(tmp_path):
    path = write(tmp_path / "trial.trc", OPENSIM_TRC)
    d = read_markers(path)
    assert not d.synthetic and d.names == ["S", "E"]
    np.testing.assert_allclose(d.t, [0, 0.02, 0.04])
    np.testing.assert_allclose(d.markers["E"][2], [0.020, -0.310])


def test_trc_errors(tmp_path):
    bad = write(tmp_path / "a.trc", OPENSIM_TRC.replace("50.00\t50.00\t3", "50.00\t50.00\t4"))
    with pytest.raises(MotionError, match=r"a\.trc \(line 3\): NumFrames=4"):
        read_markers(bad)
    gap = write(tmp_path / "b.trc", OPENSIM_TRC.replace("20\t-310\t5\n", "\t\t\n"))
    with pytest.raises(MotionError, match=r"column 'E \(X2\)' \(line 9\): missing value"):
        read_markers(gap)
    with pytest.raises(MotionError, match="PathFileType"):
        read_markers(write(tmp_path / "c.trc", "hello\n"))
    with pytest.raises(MotionError, match="two different axes"):
        read_markers(write(tmp_path / "d.trc", OPENSIM_TRC), axes=("X", "-X"))


def test_c3d_round_trip(tmp_path):
    pytest.importorskip("ezc3d")
    data = synthetic_task(upper(), noise_std=5e-4)
    path = write_markers(tmp_path / "m.c3d", data, units="mm")
    back = read_markers(path)
    assert back.synthetic and back.notes == data.notes
    np.testing.assert_allclose(back.t, data.t, atol=1e-6)
    for n in data.markers:  # C3D stores single precision
        np.testing.assert_allclose(back.markers[n], data.markers[n], atol=1e-7)


def test_marker_csv_errors(tmp_path):
    nan = write(tmp_path / "n.csv", "time,S_x,S_y\n0,0,0\n0.1,nan,0\n")
    with pytest.raises(MotionError, match=r"n\.csv: column 'S_x' \(line 3\): missing value"):
        read_markers(nan)
    back = write(tmp_path / "t.csv", "# c\ntime,S_x,S_y\n0,0,0\n0.2,0,0\n0.1,0,0\n")
    with pytest.raises(MotionError, match=r"column 'time' \(line 5\): time must increase"):
        read_markers(back)
    half = write(tmp_path / "h.csv", "time,S_x\n0,0\n0.1,0\n")
    with pytest.raises(MotionError, match=r"column 'S_y'.*no y column"):
        read_markers(half)
    odd = write(tmp_path / "o.csv", "time,S_x,S_y,label\n0,0,0,1\n0.1,0,0,1\n")
    with pytest.raises(MotionError, match=r"column 'label'.*<marker>_x"):
        read_markers(odd)
    short = write(tmp_path / "s.csv", "time,S_x,S_y\n0,0,0\n0.1,0\n")
    with pytest.raises(MotionError, match=r"line 3\): expected 3 fields"):
        read_markers(short)
    word = write(tmp_path / "w.csv", "time,S_x,S_y\n0,0,0\n0.1,0,abc\n")
    with pytest.raises(MotionError, match=r"column 'S_y' \(line 3\): expected a number"):
        read_markers(word)
    with pytest.raises(MotionError, match="no such file"):
        read_markers(tmp_path / "missing.csv")
    with pytest.raises(MotionError, match="unknown marker file type"):
        read_markers(tmp_path / "m.xls")
    with pytest.raises(MotionError, match="first column must be 'time'"):
        read_markers(write(tmp_path / "f.csv", "t,S_x,S_y\n0,0,0\n"))


# -- angles ----------------------------------------------------------------------------------


@pytest.mark.parametrize("in_degrees", [True, False])
def test_sto_round_trip(tmp_path, in_degrees):
    path = write_sto(
        tmp_path / "a.sto",
        T,
        THETA | SUPPORT,
        in_degrees,
        "trial",
        linear=SUPPORT,
        notes="two\nlines",
        synthetic=True,
    )
    lines = path.read_text().splitlines()
    assert lines[:5] == [
        "trial",
        "version=1",
        "nRows=11",
        "nColumns=5",
        f"inDegrees={'yes' if in_degrees else 'no'}",
    ]
    assert "endheader" in lines and "notes=two | lines" in lines
    assert lines[lines.index("endheader") + 1] == "time\tS\tE\tS0_x\tS0_y"
    raw = read_sto_table(path)  # values as written
    scale = np.rad2deg(1.0) if in_degrees else 1.0
    np.testing.assert_allclose(raw.columns["E"], THETA["E"] * scale, rtol=1e-15)
    np.testing.assert_allclose(raw.columns["S0_x"], SUPPORT["S0_x"], rtol=1e-15)
    data = read_sto(path, upper())
    assert data.kind == "relative" and data.synthetic
    for n in THETA:
        np.testing.assert_allclose(data.angles[n], THETA[n], rtol=1e-14)
    np.testing.assert_allclose(data.support[:, 1], SUPPORT["S0_y"], rtol=1e-15)


@pytest.mark.parametrize("in_degrees", [True, False])
def test_angle_csv_round_trip_absolute(tmp_path, in_degrees):
    phi = {"S1": THETA["S"], "S2": THETA["S"] + THETA["E"]}
    path = write_csv(tmp_path / "a.csv", T, phi, in_degrees)
    assert f"# inDegrees={'yes' if in_degrees else 'no'}" in path.read_text()
    data = read_angles(path, upper())
    assert data.kind == "absolute" and data.support is None and "nominal" in data.notes
    np.testing.assert_allclose(data.absolute(upper())[:, 1], phi["S2"], rtol=1e-14)


def test_angle_csv_without_header_needs_in_degrees(tmp_path):
    path = write(tmp_path / "a.csv", "time,S,E\n0,10,90\n0.1,12,95\n")
    with pytest.raises(MotionError, match=r"a\.csv: the header has no inDegrees"):
        read_angles(path, upper())
    deg = read_angles(path, upper(), in_degrees=True)
    rad = read_angles(path, upper(), in_degrees=False)
    assert np.isclose(deg.angles["E"][0], np.pi / 2) and rad.angles["E"][0] == 90.0


def test_sto_in_degrees_values(tmp_path):
    text = "x\nversion=1\ninDegrees={}\nendheader\ntime\tS\tE\n0\t10\t90\n0.1\t12\t95\n"
    with pytest.raises(MotionError, match=r"\(line 3\): inDegrees must be 'yes' or 'no'"):
        read_sto(write(tmp_path / "a.sto", text.format("true")), upper())
    said = r"the header says inDegrees=yes but --in-radians \(in_degrees=False\)"
    with pytest.raises(MotionError, match=said):
        read_sto(write(tmp_path / "b.sto", text.format("yes")), upper(), in_degrees=False)
    assert np.isclose(
        read_sto(write(tmp_path / "c.sto", text.format("YES")), upper()).angles["E"][0], np.pi / 2
    )
    nohead = "x\nendheader\ntime\tS\tE\n0\t10\t90\n0.1\t12\t95\n"
    with pytest.raises(MotionError, match="no inDegrees"):
        read_sto(write(tmp_path / "d.sto", nohead), upper())


def test_sto_unknown_and_missing_columns(tmp_path):
    head = "x\ninDegrees=yes\nendheader\n"
    unknown = write(
        tmp_path / "u.sto", head + "time\tS\tE\telbow_flexion\n0\t1\t2\t3\n1\t1\t2\t3\n"
    )
    with pytest.raises(MotionError) as err:
        read_sto(unknown, upper())
    msg = str(err.value)
    assert "u.sto: column 'elbow_flexion' (line 4)" in msg and "silently" in msg
    ok = read_sto(unknown, upper(), ignore=["elbow_flexion"])
    assert set(ok.angles) == {"S", "E"}
    missing = write(tmp_path / "m.sto", head + "time\tS\n0\t1\n1\t2\n")
    with pytest.raises(MotionError, match=r"column 'E' \(line 4\): no column for relative"):
        read_sto(missing, upper())
    mixed = write(tmp_path / "x.sto", head + "time\tS\tS2\n0\t1\t2\n1\t1\t2\n")
    with pytest.raises(MotionError, match="mixes relative"):
        read_sto(mixed, upper())
    lone = write(tmp_path / "l.sto", head + "time\tS\tE\tS0_x\n0\t1\t2\t0\n1\t1\t2\t0\n")
    with pytest.raises(MotionError, match="column 'S0_y'.*without"):
        read_sto(lone, upper())


def test_sto_opensim_paths_and_header_checks(tmp_path):
    text = (
        "states\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\n"
        "time\t/jointset/S/S/value\t/jointset/E/E/value\n0\t0.1\t1.0\n0.01\t0.2\t1.1\n"
    )
    d = read_sto(write(tmp_path / "s.sto", text), upper())
    np.testing.assert_allclose(d.angles["E"], [1.0, 1.1])
    with pytest.raises(MotionError, match=r"\(line 3\): nRows=3 but the file has 2"):
        read_sto(write(tmp_path / "r.sto", text.replace("nRows=2", "nRows=3")), upper())
    with pytest.raises(MotionError, match="no 'endheader'"):
        read_sto(write(tmp_path / "e.sto", text.replace("endheader", "")), upper())
    nonmono = text.replace("0.01\t0.2", "0\t0.2")
    with pytest.raises(MotionError, match=r"column 'time' \(line 9\)"):
        read_sto(write(tmp_path / "n.sto", nonmono), upper())
    old_mot = "knee\ndatacolumns 3\ndatarows 2\nrange 0 1\ninDegrees=yes\nendheader\n"
    d = read_sto(write(tmp_path / "o.mot", old_mot + "time S E\n0 0 90\n1 0 80\n"), upper())
    assert np.isclose(d.angles["E"][1], np.deg2rad(80))


def test_marker_data_requires_matching_shapes():
    with pytest.raises(MotionError):
        MarkerData(T, {"S": np.zeros((10, 2))})


def test_c3d_without_ezc3d_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "ezc3d", None)  # import ezc3d fails
    with pytest.raises(MotionError, match=r"install symbio\[c3d\]"):
        read_markers(tmp_path / "m.c3d")
    with pytest.raises(MotionError, match=r"install symbio\[c3d\]"):
        write_markers(tmp_path / "m.c3d", synthetic_task(upper()))


# -- long files: NumPy's reader first, the field-by-field parser for what it refuses --------


def _long_sto(n: int, *, crlf: bool = False, spaces: bool = False) -> str:
    t = np.arange(n) / 200.0
    s, e = 30 * np.sin(t) ** 2, 10 + 100 * np.sin(t / 2) ** 2
    sep = "  " if spaces else "\t"
    rows = [sep.join(repr(v) for v in r) for r in zip(t.tolist(), s.tolist(), e.tolist(),
                                                       strict=True)]
    end = "\r\n" if crlf else "\n"
    head = ["long", "version=1", f"nRows={n}", "nColumns=3", "inDegrees=yes", "endheader",
            sep.join(["time", "S", "E"]), ""]
    return end.join(head[:-1]) + end + "\n".join(rows[:5]) + end + end.join(rows[5:]) + end


def _tables(path, monkeypatch, reader):
    from symbio.motion.formats import _common

    fast = reader(path)
    monkeypatch.setattr(_common, "FAST_FROM_ROWS", 10**9)  # field by field
    slow = reader(path)
    monkeypatch.undo()
    return fast, slow


@pytest.mark.parametrize("variant", [{}, {"crlf": True}, {"spaces": True}])
def test_long_sto_files_read_as_the_field_by_field_parser_reads_them(tmp_path, monkeypatch,
                                                                     variant):
    from symbio.motion.formats.sto import read_sto_table

    path = tmp_path / "long.mot"
    path.write_bytes(_long_sto(3000, **variant).encode())
    fast, slow = _tables(path, monkeypatch, read_sto_table)
    assert np.array_equal(fast.t, slow.t) and fast.t.size == 3000
    assert fast.columns.keys() == slow.columns.keys()
    for c in fast.columns:
        assert np.array_equal(fast.columns[c], slow.columns[c])
    assert (fast.first_data_line, fast.header_line, fast.meta) == (
        slow.first_data_line, slow.header_line, slow.meta)


def test_long_csv_files_read_as_the_field_by_field_parser_reads_them(tmp_path, monkeypatch):
    from symbio.motion.formats.csv_files import read_csv_table

    path = tmp_path / "long.csv"
    n = 2500
    t = np.arange(n) / 100.0
    lines = ["# inDegrees=yes", "time,S,E"] + [f"{a!r},{a * 3!r}, {a * 7!r}" for a in t.tolist()]
    path.write_text("\n".join(lines) + "\n")
    fast, slow = _tables(path, monkeypatch, read_csv_table)
    assert np.array_equal(fast.t, slow.t) and fast.meta == slow.meta == {"inDegrees": "yes"}
    for c in ("S", "E"):
        assert np.array_equal(fast.columns[c], slow.columns[c])


@pytest.mark.parametrize(("bad", "message"), [
    ("1.0\tx\t3", "expected a number, got 'x'"),
    ("1.0\tnan\t3", "missing value (nan)"),
    ("1.0\t2", "expected 3 fields"),
    ("0.0\t2\t3", "time must increase strictly"),
    ("{t}\t1_0\t3", None),  # Python's float reads it, NumPy's reader does not: still read
])
def test_a_bad_row_deep_in_a_long_file_is_named_by_its_line(tmp_path, bad, message):
    from symbio.motion import MotionError
    from symbio.motion.formats.sto import read_sto_table

    lines = _long_sto(3000).splitlines()
    at = len(lines) - 10  # a row near the end
    lines[at] = bad.format(t=lines[at].split("\t")[0])
    path = tmp_path / "bad.mot"
    path.write_text("\n".join(lines) + "\n")
    if message is None:
        tab = read_sto_table(path)
        assert tab.t.size == 3000 and tab.columns["S"][at - 7] == 10.0
        return
    with pytest.raises(MotionError) as err:
        read_sto_table(path)
    assert message in str(err.value) and f"line {at + 1}" in str(err.value)


def test_a_tab_among_white_space_is_read_line_by_line(tmp_path):
    """The field-by-field parser splits each line at its tabs when it has one, else at
    white space: a space-separated long file with one line holding a tab must be read as
    that parser reads it (here: two fields on that line, an error), not by NumPy's reader."""
    from symbio.motion import MotionError
    from symbio.motion.formats.sto import read_sto_table

    lines = _long_sto(3000, spaces=True).splitlines()
    lines[12] = "0.05 \t0.1 0.2"
    path = tmp_path / "mixed.mot"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MotionError, match="line 13.*expected 3 fields"):
        read_sto_table(path)
