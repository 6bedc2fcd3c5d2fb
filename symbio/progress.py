"""Progress of long work (compile, long solves, Monte Carlo, reproduce) as a bar with an
ETA (tqdm) on standard error — shown only when standard error is a terminal, so logs,
pipes and CI output stay clean.

>>> with bar(3, "frames", enabled=False) as b:  # a no-op bar: same calls, nothing shown
...     b.update(3)
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["bar", "shown"]


def shown(enabled: bool = True) -> bool:
    """Whether a bar would be drawn: asked for, and standard error is a terminal."""
    try:
        return bool(enabled) and sys.stderr.isatty()
    except (AttributeError, ValueError):  # a closed or replaced stream
        return False


class _NoBar:
    """The calls of a tqdm bar, doing nothing."""

    def update(self, n: int = 1) -> None:
        pass

    def set_description_str(self, text: str) -> None:
        pass

    def set_postfix_str(self, text: str) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self) -> _NoBar:
        return self

    def __exit__(self, *exc: Any) -> None:
        pass


def bar(total: int | None, desc: str, *, enabled: bool = True, unit: str = "it") -> Any:
    """A tqdm progress bar of ``total`` steps on standard error (with rate and ETA), or a
    bar that shows nothing when not :func:`shown`."""
    if not shown(enabled):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                dynamic_ncols=True, mininterval=0.2)
