"""Helpers shared by the motion tests: models and small file utilities."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from symbio.model import Model, load_model, loads_model

ROOT = Path(__file__).resolve().parents[2]
UPPER = ROOT / "symbio" / "models" / "upper_limb.toml"

#: a generic 3-segment chain: a fixed support, a base joint off the support origin, a joint
#: not at its parent's distal end (J2), one at the distal end (J3), markers off the axes
CHAIN_TOML = """
[model]
name = "chain3"
[support]
name = "B"
motion = "fixed"
position = ["0.1 m", "1.0 m"]
[segments.A]
mass = "1 kg"
length = "0.4 m"
com = ["0.2 m", "0 m"]
inertia = "0.01 kg m^2"
[segments.C]
mass = "1 kg"
length = "0.3 m"
com = ["0.15 m", "0.01 m"]
inertia = "0.01 kg m^2"
[segments.D]
mass = "1 kg"
length = "0.2 m"
com = ["0.1 m", "0 m"]
inertia = "0.01 kg m^2"
[joints.J1]
parent = "B"
child = "A"
at = ["0.05 m", "-0.02 m"]
range = ["-90 deg", "90 deg"]
[joints.J2]
parent = "A"
child = "C"
at = ["0.35 m", "0.01 m"]
range = ["-10 deg", "140 deg"]
[joints.J3]
parent = "C"
child = "D"
range = ["-45 deg", "45 deg"]
[markers]
M1 = { body = "A", at = ["0.1 m", "0.02 m"] }
M2 = { body = "A", at = ["0.3 m", "-0.02 m"] }
M3 = { body = "C", at = ["0.1 m", "0.0 m"] }
M4 = { body = "C", at = ["0.25 m", "0.01 m"] }
M5 = { body = "D", at = ["0 m", "0 m"] }
M6 = { body = "D", at = ["0.2 m", "0.0 m"] }
"""


@lru_cache(maxsize=1)
def upper() -> Model:
    return load_model(UPPER)


@lru_cache(maxsize=2)
def chain(prescribed: bool = False) -> Model:
    text = CHAIN_TOML
    if prescribed:
        text = text.replace('motion = "fixed"', 'motion = "prescribed"')
    return loads_model(text)


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path
