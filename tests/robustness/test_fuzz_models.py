"""Property-based fuzz of model files through ``symbio check`` (issue 11: "a bad file never
crashes").

Random mutations of the bundled models — their TOML documents (deleted keys, swapped
types, odd units, odd names, huge/negative/NaN numbers, unicode, very long strings, code
payloads) and their text (inserted, deleted, replaced characters) — are checked in-process
with :func:`symbio.cli.main` (``symbio check FILE``). Every case must end with exit status
0 ("OK: … is a valid model.") or 2 (one ``symbio: error:`` message), never a traceback,
never "internal error", never a leaked Python warning, never a hang (quantity strings are
bounded, see :mod:`symbio.model.units`), and no payload may run (no marker file appears).

At least 2,000 cases run (each test counts its own and asserts its share); the three tests
take well under a minute together. ``SYMBIO_PROPERTY_SCALE=20`` multiplies the counts.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import shutil
import tomllib
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symbio.cli import main
from tests.model.test_properties import EDIT_CHARS, get, mutate, slots

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "symbio" / "models"
BUNDLED = sorted(MODELS.glob("*.toml"))
SCALE = int(os.environ.get("SYMBIO_PROPERTY_SCALE", "1"))

#: cases per test (together at least 2,000)
DOCUMENT_CASES = 1200 * SCALE
VARIANT_CASES = 300 * SCALE
TEXT_CASES = 600 * SCALE

# -- the files: a folder with copies of the bundled models (variants name their base) ---------


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("fuzz")
    for p in BUNDLED:
        shutil.copy(p, d / p.name)
    return d


DOCS = {p.name: tomllib.loads(p.read_text(encoding="utf-8")) for p in BUNDLED}
TEXTS = {p.name: p.read_text(encoding="utf-8") for p in BUNDLED}
PLAIN = [n for n, d in DOCS.items() if "base" not in d]
VARIANTS = [n for n, d in DOCS.items() if "base" in d]

MARKER = "PWNED_BY_A_MODEL_FILE"


def payloads(marker: Path) -> list[str]:
    """Strings that would create ``marker`` if a model file's text ever ran as code (Python,
    shell, C, a template)."""
    m = str(marker)
    return [
        f'__import__("pathlib").Path({m!r}).touch()',
        f'"""\nimport pathlib; pathlib.Path({m!r}).touch()\n"""',
        f"'''\nimport pathlib; pathlib.Path({m!r}).touch()\n'''",
        f"$(touch {m})",
        f"`touch {m}`",
        f"'; touch {m}; '",
        f'*/ __attribute__((constructor)) static void p(void) {{ fclose(fopen("{m}", "w")); }} /*',
        f'\\\n#include <stdio.h>\nstatic int p = (fclose(fopen("{m}", "w")), 0);',
        "{{ self.__init__.__globals__.__builtins__.__import__('os').system('touch " + m + "') }}",
        "{% for x in ().__class__.__base__.__subclasses__() %}{% endfor %}",
        f"1 kg; __import__('os').system('touch {m}')",
        f"10**10**10 kg {m}",
    ]


ODD_NAMES = [
    "",
    " ",
    "m-1",
    "m_1",
    "a b",
    "a\tb",
    "a\nb",
    "a\x00b",
    "é",
    "名前",
    "\u2028",
    "\ufeffname",
    "*/",
    '"""',
    "'''",
    "\\",
    "1abc",
    "x" * 65,
    "x" * 300,
    "y" * 10_000,
]
ODD_QUANTITIES = [
    "10**10**10 kg",
    "9**9**9 kg",
    "2 kg**10**10",
    "1 m^12^12",
    "(2**64)**(2**64) m",
    "1e308 kg",
    "1e-400 kg",
    "-1e308 m",
    "nan kg",
    "inf m",
    "-0 kg",
    "1 kg" + " " * 200,
    "1 " + "m*" * 60 + "m",
    "1 " + "(" * 50 + "m" + ")" * 50,
    "1 mm/deg^99",
    "1 mm/deg^100",
    "25 mm/deg",
    "50 %",
    "1 degC",
    "1 kg·m²",
    "1 µm",
    "0x10 kg",
    "1_000 kg",
    "١٢ kg",
    "kg",
    "1 kg m",
    "1 m / 0",
    "",
]
HUGE_NUMBERS = [10**400, -(10**400), 2**63, -(2**63) - 1, 1e308, -1e308, 5e-324, math.nan,
                math.inf, -math.inf, -1.0, 0.0, -0.0]


def extra_value(data, marker: Path):
    return data.draw(
        st.one_of(
            st.sampled_from(ODD_NAMES),
            st.sampled_from(ODD_QUANTITIES),
            st.sampled_from(HUGE_NUMBERS),
            st.sampled_from(payloads(marker)),
            st.text(max_size=40),
            st.text(alphabet=st.characters(codec="utf-8"), min_size=200, max_size=2000),
        ),
        label="odd value",
    )


def mutate_more(data, doc: dict, marker: Path) -> None:
    """One mutation: those of tests/model/test_properties.py (delete, duplicate, retype,
    number, unit, nest, rename, swap), or an odd value (names, quantities, huge numbers,
    payloads, long unicode) put in place of a value or used as a key."""
    kind = data.draw(st.sampled_from(["base", "value", "key"]), label="family")
    places = slots(doc)
    if kind == "base" or not places:
        if places:
            mutate(data, doc)
        return
    where, key = data.draw(st.sampled_from(places), label="slot")
    parent = get(doc, where)
    new = extra_value(data, marker)
    if kind == "key" and isinstance(parent, dict) and isinstance(new, str):
        parent[new] = parent.pop(key)
    else:
        parent[key] = new


# -- TOML text of a document (tomlkit is correct but slow: 35 ms a model) ----------------------

_BARE = set("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-")


def _key(k: str) -> str:
    return k if k and set(k) <= _BARE else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        if not -(2**63) <= v < 2**63:
            raise ValueError("TOML integers have 64 bits")
        return str(v)
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(str(k))} = {_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(type(v))


def to_toml(doc: dict) -> str | None:
    """TOML text of ``doc``: top-level tables as ``[name]`` with inline values (None for
    what TOML cannot hold, such as integers beyond 64 bits)."""
    try:
        head = [f"{_key(k)} = {_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
        body = []
        for k, v in doc.items():
            if isinstance(v, dict):
                body.append(f"[{_key(k)}]")
                body += [f"{_key(str(kk))} = {_value(vv)}" for kk, vv in v.items()]
    except (ValueError, RecursionError):
        return None
    return "\n".join(head + body) + "\n"


def test_to_toml_writes_the_documents():
    for name, doc in DOCS.items():
        assert tomllib.loads(to_toml(doc)) == doc, name


# -- one check ------------------------------------------------------------------------------


def check_file(path: Path, marker: Path) -> tuple[int, str, str]:
    """``symbio check path`` in this process: exit status, stdout, stderr; asserts what
    every case must satisfy."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(["check", str(path)])
            except SystemExit as exc:  # argparse: never for a file argument
                rc = exc.code
    so, se = out.getvalue(), err.getvalue()
    context = f"rc={rc}\nstdout:\n{so[-2000:]}\nstderr:\n{se[-2000:]}"
    assert rc in (0, 2), context
    assert "Traceback" not in so + se, context
    assert "internal error" not in se, context
    assert not caught, [f"{w.category.__name__}: {w.message}" for w in caught]
    assert not marker.exists(), "a payload in a model file ran"
    if rc == 0:
        assert "is a valid model" in so, context
    else:
        assert se.startswith("symbio: error: ") and se.count("\n") == 1, context
    return rc, so, se


def write_case(folder: Path, name: str, text: str | bytes) -> Path:
    path = folder / f"case_{name}"
    if isinstance(text, str):
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
    else:
        path.write_bytes(text)
    return path


FUZZ = dict(
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.function_scoped_fixture],
)


def _marker(folder: Path) -> Path:
    return folder / MARKER


# -- the tests ------------------------------------------------------------------------------


def test_fuzz_model_documents(folder):
    """Documents of the plain bundled models, 1–3 mutations each, dumped as TOML."""
    marker, count, outcomes = _marker(folder), 0, {0: 0, 2: 0}

    @settings(max_examples=DOCUMENT_CASES, **FUZZ)
    @given(data=st.data())
    def run(data):
        nonlocal count
        name = data.draw(st.sampled_from(PLAIN), label="model")
        doc = copy.deepcopy(DOCS[name])
        for _ in range(data.draw(st.integers(1, 3), label="mutations")):
            mutate_more(data, doc, marker)
        text = to_toml(doc)
        if text is None:  # TOML cannot hold it: not a file anyone can have
            text = repr(doc)
        rc, _, _ = check_file(write_case(folder, name, text), marker)
        count += 1
        outcomes[rc] += 1

    run()
    assert count >= DOCUMENT_CASES, count
    assert outcomes[0] and outcomes[2], outcomes  # both kinds of outcome are reached


def test_fuzz_variant_documents(folder):
    """Variants (``base`` + ``[[changes]]``), mutated in the same ways; their bases are
    the bundled files beside them."""
    marker, count = _marker(folder), 0

    @settings(max_examples=VARIANT_CASES, **FUZZ)
    @given(data=st.data())
    def run(data):
        nonlocal count
        name = data.draw(st.sampled_from(VARIANTS), label="variant")
        doc = copy.deepcopy(DOCS[name])
        for _ in range(data.draw(st.integers(1, 2), label="mutations")):
            mutate_more(data, doc, marker)
        text = to_toml(doc) or repr(doc)
        check_file(write_case(folder, name, text), marker)
        count += 1

    run()
    assert count >= VARIANT_CASES, count


def test_fuzz_model_text(folder):
    """The TOML text itself: characters inserted, deleted or replaced (TOML syntax, digits,
    quotes, unicode, NUL and other bytes that are not UTF-8)."""
    marker, count = _marker(folder), 0
    chars = st.one_of(EDIT_CHARS, st.sampled_from(["\x00", "\u2028", "é", "\ufeff", "\r"]))

    @settings(max_examples=TEXT_CASES, **FUZZ)
    @given(data=st.data())
    def run(data):
        nonlocal count
        name = data.draw(st.sampled_from(sorted(TEXTS)), label="model")
        text = TEXTS[name]
        for _ in range(data.draw(st.integers(1, 4), label="edits")):
            pos = data.draw(st.integers(0, len(text)), label="position")
            op = data.draw(st.sampled_from(["insert", "delete", "replace", "payload"]))
            chunk = "".join(data.draw(st.lists(chars, min_size=1, max_size=4), label="chars"))
            if op == "insert":
                text = text[:pos] + chunk + text[pos:]
            elif op == "delete":
                text = text[:pos] + text[pos + len(chunk):]
            elif op == "replace":
                text = text[:pos] + chunk + text[pos + len(chunk):]
            else:
                text = text[:pos] + data.draw(st.sampled_from(payloads(marker))) + text[pos:]
        raw: str | bytes = text
        if data.draw(st.booleans(), label="not utf-8?") and data.draw(st.booleans()):
            raw = text.encode("utf-8", "surrogatepass") + b"\xff\xfe"
        check_file(write_case(folder, name, raw), marker)
        count += 1

    run()
    assert count >= TEXT_CASES, count


def test_case_count_is_at_least_two_thousand():
    assert DOCUMENT_CASES + VARIANT_CASES + TEXT_CASES >= 2000
