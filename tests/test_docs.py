"""docs/model-format.md stays true to the model reader.

The keys a model file may hold are whatever the reader asks for: every typed accessor of
:class:`symbio.model.reader.Table` goes through ``Table.raw``, so wrapping ``raw`` while
loading every bundled model, every test-data model and a few hand-written documents (which
reach the optional keys those leave out) records every key path the reader accepts. The
paths are normalized: array indices become ``[]`` and the names a file chooses (segments,
joints, muscles, tasks, markers; joints in ``reference_posture``, ``angles`` and an
effective path's ``joints``) become ``<name>`` or ``<joint>``, as in
``joints.<name>.range``.

The reference documents each key as one table row whose first cell is the key path in
backticks: ``| `joints.<name>.range` | … |``. Rows under the heading ``## Variant files``
(up to the next ``##`` heading) are the keys of a variant file (``base`` + ``[[changes]]``);
all other rows are keys of a model file. The tests check both directions: every key the
reader asks for has a row in its section, and every row names a key the reader asks for.

They also check the reference's TOML examples: every block is valid TOML, and every block
that is a whole model (it has ``[support]``, ``[segments]`` and ``[joints]``) or a variant
(it has ``base``) loads with
:func:`symbio.model.load_model`. Each is written to ``<model.name>.toml`` in one folder,
models first, so a variant example names its base by the model example's name. Every key of
every example, fragments included, must have a row. And every command-line option that
docs/motion-formats.md names must be an option of ``symbio solve``.

Run ``python -m pytest -q tests/test_docs.py``; to see a check fail, delete a row of the
reference (``test_the_checks_can_fail`` does so on a copy of its text).
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from symbio.model import load_model
from symbio.model.bundled import models_dir
from symbio.model.errors import ModelError
from symbio.model.reader import Table

ROOT = Path(__file__).resolve().parents[1]
DOC_PATH = ROOT / "docs" / "model-format.md"
VARIANT_HEADING = "## Variant files"

#: key paths whose children are names the file chooses → the placeholder the reference uses
NAME_TABLES = {
    "external_loads": "<name>",
    "segments": "<name>",
    "joints": "<name>",
    "muscles": "<name>",
    "tasks": "<name>",
    "markers": "<name>",
    "model.reference_posture": "<joint>",
    "tasks.<name>.angles": "<joint>",
    "muscles.<name>.path.joints": "<joint>",
}

#: documented keys that the reader does not ask for yet. `joints.NAME.coordinates` (the names
#: a joint's angle goes by in motion files) is being added in main by another engineer; its
#: rows are exempt from the reverse check (documented → read) only while the reader does not
#: ask for `joints.<name>.coordinates`: once it does, every row is checked again. Remove this
#: when `coordinates` has landed. Nothing is exempt from the forward check (read → documented).
PENDING = ("joints.<name>.coordinates",)


def normalize(key: str) -> str:
    """``muscles.m4.path.via[0].at`` → ``muscles.<name>.path.via[].at``."""
    out: list[str] = []
    for part in re.sub(r"\[\d+\]", "[]", key).split("."):
        prefix = ".".join(out)
        out.append(NAME_TABLES.get(prefix, part))
    return ".".join(out)


# -- hand-written documents reaching the keys the bundled models leave out ----------------------
EXTRA_MODEL = """
[model]
name = "extra"
title = "every optional key"
gravity = "9.81 m/s^2"
stress_min = "0 MPa"
stress_max = "1 MPa"
reference_posture = { hip = "10 deg" }
assumptions = ["hand-written for tests/test_docs.py"]

[tasks.lift]
description = "a lift"
angles = { hip = ["0 deg", "40 deg"] }
duration = "2 s"
frames = 50
rate = "25 Hz"

[support]
name = "base"
motion = "fixed"
position = ["0 m", "1 m"]
coordinates = ["base_tx", "base_ty"]

[segments.thigh]
mass = "7 kg"
length = "0.4 m"
com = ["0.2 m", "0 m"]
inertia = "0.1 kg m^2"

[segments.shank]
mass = "3 kg"
length = "0.4 m"
com = ["0.2 m", "0 m"]
inertia = "0.05 kg m^2"

[joints.hip]
parent = "base"
child = "thigh"
at = ["0 m", "0 m"]
range = ["-20 deg", "100 deg"]

[joints.knee]
parent = "thigh"
child = "shank"
at = ["0.4 m", "0 m"]
range = ["-120 deg", "0 deg"]

[markers]
hip = { body = "base", at = ["0 m", "0 m"] }
toe = { body = "shank", at = ["0.4 m", "0 m"] }

[muscles.a]
full_name = "a muscle"
pcsa = "10 cm^2"
stress_min = "0 MPa"
stress_max = "0.8 MPa"
[muscles.a.path]
type = "points"
origin = { body = "base", at = ["50 mm", "50 mm"] }
via = [{ body = "thigh", at = ["100 mm", "30 mm"] }]
insertion = { body = "thigh", at = ["200 mm", "30 mm"] }

[muscles.b]
pcsa = "10 cm^2"
[muscles.b.path]
type = "effective"
origin = { body = "thigh", at = ["200 mm", "40 mm"] }
insertion = { body = "shank" }
l0 = "0.3 m"
[muscles.b.path.joints.knee]
action = "flexor"
moment_arm = { constant = "30 mm" }
[muscles.b.physiology]
max_isometric_force = "800 N"
optimal_fiber_length = "100 mm"
tendon_slack_length = "150 mm"
pennation_angle = "5 deg"
max_contraction_velocity = 10
activation_time = "15 ms"
deactivation_time = "60 ms"
min_activation = 0.01
passive_force = true
curves = "DeGroote2016"

[muscles.c]
pcsa = "10 cm^2"
[muscles.c.path]
type = "effective"
origin = { body = "base", at = ["-60 mm", "-60 mm"] }
insertion = { body = "thigh" }
[muscles.c.path.joints.hip]
action = "extensor"
[muscles.c.path.joints.hip.moment_arm]
variable = "relative_angle"
variable_unit = "deg"
unit = "mm"
degree = 1
coefficients = ["0 mm/deg", 40]

[[point_masses]]
body = "shank"
mass = "1 kg"
at = ["0.4 m", "0 m"]

[[loads]]
body = "shank"
at = ["0.3 m", "0 m"]
force = ["0 N", "-10 N"]

[external_loads.reaction]
body = "shank"
description = "the ground's push"
applied_to = "foot_bone"

[muscles.d]
pcsa = "5 cm^2"
[muscles.d.path]
type = "points"
[muscles.d.path.origin]
body = "thigh"
z = "1 cm"
[muscles.d.path.origin.moving]
joint = "knee"
xi = { theta = [-2.0, 0.0], value = [0.1, 0.11] }
eta = { theta = [-2.0, 0.0], value = [0.03, 0.04] }
[[muscles.d.path.via]]
body = "thigh"
z = "1 cm"
active = { joint = "knee", range = ["-120 deg", "-30 deg"] }
[muscles.d.path.via.moving]
joint = "knee"
xi = { theta = [-2.0, -1.0, 0.0], value = [0.3, 0.31, 0.32] }
eta = { theta = [-2.0, 0.0], value = [0.04, 0.05] }
[muscles.d.path.insertion]
body = "shank"
at = ["50 mm", "30 mm"]
z = "2 cm"
"""

EXTRA_VARIANT = """
base = "extra.toml"

[model]
name = "extra_variant"
title = "every change"
assumptions = ["more"]

[[changes]]
op = "replace_path"
muscle = "a"
[changes.path]
type = "points"
origin = { body = "base", at = ["50 mm", "50 mm"] }
insertion = { body = "thigh", at = ["200 mm", "30 mm"] }

[[changes]]
op = "split"
muscle = "a"
into = 2
pcsa = [0.25, 0.75]
names = ["a1", "a2"]

[[changes]]
op = "set"
key = "segments.thigh.mass"
value = "7.5 kg"

[[changes]]
op = "scale"
length = { thigh = 1.1 }
mass = 1.2
inertia = 1.3

[[changes]]
op = "rename"
name = "extra_renamed"
"""

#: a joint with `coordinates` (pending in main: loaded only once the reader accepts the key)
EXTRA_COORDINATES = EXTRA_MODEL.replace(
    'range = ["-20 deg", "100 deg"]',
    'range = ["-20 deg", "100 deg"]\n'
    'coordinates = ["hip_flexion_r", { name = "hip_angle", sign = -1, offset = "90 deg" }]',
).replace('name = "extra"', 'name = "extra_coordinates"')


def _record(tmp: Path) -> set[tuple[str, str]]:
    """(kind, normalized key) of every key the reader asks for, kind "model" or "variant"."""
    recorded: set[tuple[str, str]] = set()
    init, raw, table = Table.__init__, Table.raw, Table.table

    def rec_init(self, data, path=""):
        init(self, data, path)
        self._doc_kind = (
            "variant"
            if (path == "" and "base" in data) or path.startswith("changes[")
            else "model"
        )

    def rec_raw(self, name, *args, **kwargs):
        recorded.add((self._doc_kind, normalize(self.key(name))))
        return raw(self, name, *args, **kwargs)

    def rec_table(self, name, *args, **kwargs):
        child = table(self, name, *args, **kwargs)
        child._doc_kind = self._doc_kind  # a variant's [model] is the variant's
        return child

    (tmp / "extra.toml").write_text(EXTRA_MODEL, encoding="utf-8")
    (tmp / "extra_variant.toml").write_text(EXTRA_VARIANT, encoding="utf-8")
    (tmp / "extra_coordinates.toml").write_text(EXTRA_COORDINATES, encoding="utf-8")
    files = [
        *sorted(models_dir().glob("*.toml")),
        *sorted((ROOT / "tests" / "data").glob("*.toml")),
        tmp / "extra.toml",
        tmp / "extra_variant.toml",
    ]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Table, "__init__", rec_init)
        mp.setattr(Table, "raw", rec_raw)
        mp.setattr(Table, "table", rec_table)
        for f in files:
            load_model(f)
        try:
            load_model(tmp / "extra_coordinates.toml")
        except ModelError as exc:  # not in this branch's reader yet (see PENDING)
            if "unknown key 'coordinates'" not in exc.message:
                raise
    return recorded


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> set[tuple[str, str]]:
    return _record(tmp_path_factory.mktemp("docs_models"))


def documented(text: str) -> set[tuple[str, str]]:
    """(kind, key) of every row of the reference: a table row whose first cell is a key in
    backticks; kind "variant" under the variant heading, else "model"."""
    out: set[tuple[str, str]] = set()
    kind = "model"
    for line in text.splitlines():
        if line.startswith("## "):
            kind = "variant" if line.strip() == VARIANT_HEADING else "model"
        row = re.match(r"\|\s*`([^`]+)`\s*\|", line)
        if row:
            out.add((kind, row.group(1)))
    return out


def undocumented(recorded: set[tuple[str, str]], text: str) -> list[str]:
    """The keys the reader asks for that have no row in their section."""
    rows = documented(text)
    return sorted(f"{kind}: {key}" for kind, key in recorded - rows)


def unread(recorded: set[tuple[str, str]], text: str) -> list[str]:
    """The rows that name no key the reader asks for (except :data:`PENDING`, while it is)."""
    landed = {key for _, key in recorded}
    pending = [p for p in PENDING if p not in landed]

    def exempt(kind: str, key: str) -> bool:
        return kind == "model" and any(key.startswith(p) for p in pending)

    return sorted(
        f"{kind}: {key}" for kind, key in documented(text) - recorded if not exempt(kind, key)
    )


def doc_text() -> str:
    return DOC_PATH.read_text(encoding="utf-8")


def test_the_reader_is_recorded(recorded):
    # the instrumentation works: a sample of keys from each kind of table is there
    for key in (
        ("model", "segments.<name>.mass"),
        ("model", "joints.<name>.range"),
        ("model", "muscles.<name>.path.joints.<joint>.moment_arm.coefficients"),
        ("model", "point_masses[].mass"),
        ("model", "model.reference_posture.<joint>"),
        ("variant", "base"),
        ("variant", "changes[].names"),
        ("variant", "model.title"),
    ):
        assert key in recorded
    assert len(recorded) > 60


def test_every_key_the_reader_accepts_is_documented(recorded):
    missing = undocumented(recorded, doc_text())
    assert not missing, (
        "keys the model reader accepts with no row in docs/model-format.md "
        "(add a row | `key` | type | unit | default | meaning |): " + ", ".join(missing)
    )


def test_every_documented_key_is_read(recorded):
    extra = unread(recorded, doc_text())
    assert not extra, "rows of docs/model-format.md the reader never asks for: " + ", ".join(
        extra
    )


def test_the_checks_can_fail(recorded):
    # a reference with one row removed, or one extra row, is caught
    text = doc_text()
    row = next(
        line for line in text.splitlines() if line.startswith("| `segments.<name>.inertia`")
    )
    assert undocumented(recorded, text.replace(row + "\n", "")) == [
        "model: segments.<name>.inertia"
    ]
    bogus = row.replace("inertia", "inertial")
    assert unread(recorded, text.replace(row, row + "\n" + bogus)) == [
        "model: segments.<name>.inertial"
    ]


def test_examples_are_valid(tmp_path):
    blocks = re.findall(r"```toml\n(.*?)```", doc_text(), re.S)
    assert blocks
    whole: list[tuple[bool, str, str]] = []
    for block in blocks:
        try:
            doc = tomllib.loads(block)
        except tomllib.TOMLDecodeError as exc:
            pytest.fail(f"invalid TOML example in docs/model-format.md ({exc}):\n{block}")
        if {"support", "segments", "joints"} <= set(doc) or "base" in doc:
            name = doc.get("model", {}).get("name", "model")
            whole.append(("base" in doc, name, block))
    assert any(not v for v, _, _ in whole) and any(v for v, _, _ in whole)
    for _, name, block in sorted(whole, key=lambda w: w[0]):  # models before variants
        path = tmp_path / f"{name}.toml"
        path.write_text(block, encoding="utf-8")
        model = load_model(path)
        assert model.name == name


#: command-line options docs/motion-formats.md names that are being added in main
PENDING_OPTIONS = {"--map"}


def test_motion_formats_names_options_that_exist():
    from symbio.cli import build_parser

    parser = build_parser()
    commands = next(a for a in parser._actions if a.choices and "solve" in a.choices).choices
    options = {o for a in commands["solve"]._actions for o in a.option_strings}
    text = (ROOT / "docs" / "motion-formats.md").read_text(encoding="utf-8")
    named = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", text))
    assert {"--frames", "--in-degrees", "--in-radians", "--ignore", "--axes"} <= named
    assert named - PENDING_OPTIONS <= options, sorted(named - PENDING_OPTIONS - options)


#: tables whose keys are values, not keys of the format (a scale factor per segment, a value)
VALUE_TABLES = {"changes[].length", "changes[].mass", "changes[].inertia", "changes[].value"}


def example_keys(doc: dict, prefix: str = "") -> set[str]:
    """The normalized key path of every table and value in a parsed TOML example."""
    out: set[str] = set()
    for k, v in doc.items():
        key = normalize(f"{prefix}.{k}" if prefix else k)
        out.add(key)
        if isinstance(v, dict) and key not in VALUE_TABLES:
            out |= example_keys(v, f"{prefix}.{k}" if prefix else k)
        elif isinstance(v, list):
            for item in v:
                if isinstance(item, dict):
                    out |= example_keys(item, f"{prefix}.{k}[0]" if prefix else f"{k}[0]")
    return out


def test_examples_use_documented_keys():
    # a fragment cannot be loaded on its own, but its keys can be checked against the rows
    text = doc_text()
    rows = documented(text)
    for block in re.findall(r"```toml\n(.*?)```", text, re.S):
        doc = tomllib.loads(block)
        kind = "variant" if "base" in doc or "changes" in doc else "model"
        for key in example_keys(doc):
            if key.startswith("changes[].path."):  # a path table as in a model file
                key, want = "muscles.<name>" + key[len("changes[]") :], "model"
            else:
                want = kind
            assert (want, key) in rows, f"example key {key!r} has no row:\n{block}"
