"""Loading model files: TOML parsing, variants (``base`` + ``changes``), located errors."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Any

from symbio.model.bundled import bundled_models, resolve_model_file
from symbio.model.errors import ModelError
from symbio.model.inputs import InputFileError, read_input_text
from symbio.model.parse import build_model
from symbio.model.processor import apply_change
from symbio.model.reader import Table
from symbio.model.types import Model

NO_SUCH_FILE = "no such file"
#: the largest model file read (the bundled ones have about 10 kB)
MAX_MODEL_BYTES = 1_000_000


def load_model(path: str | Path) -> Model:
    """Read, validate and build the model in TOML file ``path``.

    A file with a ``base`` key is a variant: the base file (relative to this one) is
    loaded, then each ``[[changes]]`` entry is applied in order (see
    :mod:`symbio.model.operations`).

    Raises :class:`ModelError` naming the file, key path and line for anything malformed.

    ``path`` may also name a bundled model (``"upper_limb"``, see
    :mod:`symbio.model.bundled`) when no such file exists.

    >>> m = load_model("upper_limb")
    >>> m.dof, [s.name for s in m.segments]
    (2, ['S1', 'S2'])
    """
    return _load(resolve_model_file(path), ())


def loads_model(text: str, file: str = "<string>", base_dir: str | Path = ".") -> Model:
    """Like :func:`load_model`, from TOML text (``base`` resolved against ``base_dir``)."""
    return _load_text(text, file, Path(base_dir), ())


def _load(path: Path, chain: tuple[Path, ...]) -> Model:
    try:
        text = read_input_text(path, MAX_MODEL_BYTES, "TOML model file")
    except InputFileError as exc:
        raise ModelError(str(exc), file=path) from None
    except FileNotFoundError:
        hint = f" (bundled models, by name: {', '.join(bundled_models())})"
        raise ModelError(NO_SUCH_FILE + hint, file=path) from None
    except IsADirectoryError:
        raise ModelError("is a directory, expected a TOML model file", file=path) from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # ValueError: a NUL in the name
        raise ModelError(f"cannot read: {exc}", file=path) from None
    return _load_text(text, str(path), path.parent, chain + (path.resolve(),))


def parse_toml(text: str, file: str) -> dict[str, Any]:
    """Parse TOML, turning syntax errors into a :class:`ModelError` with the line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        line = getattr(exc, "lineno", None)
        msg = getattr(exc, "msg", None) or str(exc)
        if line is None:  # Python < 3.14 gives the position only in the message
            found = re.search(r"\(at line (\d+), column \d+\)", msg)
            line = int(found.group(1)) if found else None
        raise ModelError(f"invalid TOML: {msg}", file=file, line=line) from None
    except RecursionError:
        raise ModelError("invalid TOML: the document is nested too deeply", file=file) from None


def _load_text(text: str, file: str, base_dir: Path, chain: tuple[Path, ...]) -> Model:
    doc = parse_toml(text, file)
    try:
        if "base" in doc:
            return _variant(doc, file, base_dir, chain)
        return build_model(doc, source=file)
    except ModelError as exc:
        raise exc.located(file, text) from None
    except RecursionError:
        raise ModelError("the document is nested too deeply", file=file) from None


def _variant(doc: dict[str, Any], file: str, base_dir: Path, chain: tuple[Path, ...]) -> Model:
    root = Table(doc)
    base = root.string("base")
    if not base.strip() or "\x00" in base or len(base) > 4096:
        raise root.error("base", f"expected the path of the base model file, got {base!r:.80}")
    try:
        base_path = (base_dir / base).resolve()
    except (OSError, ValueError, RuntimeError) as exc:  # a loop of symbolic links, …
        raise root.error("base", f"base model file '{base}': {exc}") from None
    if base_path in chain:
        raise root.error("base", f"'{base}' is already being loaded: variants form a loop")
    try:
        model = _load(base_dir / base, chain)
    except ModelError as exc:
        if exc.file and Path(exc.file).resolve() == base_path and not exc.key:
            if exc.message.startswith(NO_SUCH_FILE):
                raise root.error("base", f"base model file '{base}' does not exist") from None
            if exc.line is None:  # not readable at all (a directory, bad encoding, …)
                raise root.error("base", f"base model file '{base}': {exc.message}") from None
        raise
    meta = root.table("model", {})
    changes = root.array("changes", [])
    for i, change in enumerate(changes):
        model = apply_change(model, Table(change, f"changes[{i}]"))
    from symbio.model.operations import rename  # local: keeps the public surface small

    name = meta.string("name", model.name)
    title = meta.string("title", model.title)
    assumptions = meta.array("assumptions", [])
    for i, a in enumerate(assumptions):
        if not isinstance(a, str):
            raise ModelError("expected a string", key=f"model.assumptions[{i}]")
    meta.finish()
    root.finish()
    if name != model.name:
        model = rename(model, name)
    from dataclasses import replace

    return replace(
        model,
        title=title,
        source=file,
        assumptions=model.assumptions + tuple(assumptions),
    )
