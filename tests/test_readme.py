"""README.md stays true: its example model file is valid and solves, the bundled models it
names exist, and its two commands use commands and options that exist."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from symbio.cli import build_parser
from symbio.model import loads_model
from symbio.model.bundled import bundled_models
from symbio.solve import solve_motion

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_example_model_is_valid_and_solves():
    block = re.search(r"```toml\n(.*?)```", README, re.S).group(1)
    model = loads_model(block, "README.md")
    assert [s.name for s in model.segments] == ["upper", "fore"]
    assert {m.path.type for m in model.muscles} == {"points", "effective"}
    sol = solve_motion(model, "synthetic")
    assert sol.force.shape == (360, 2) and np.isfinite(sol.residual).all()


def test_named_bundled_models_exist():
    for name in ("upper_limb", "upper_limb_oi", "upper_limb_m4split", "upper_limb_points"):
        assert name in README and name in bundled_models()


def test_the_two_commands_parse():
    blocks = re.findall(r"```sh\n(.*?)```", README, re.S)
    assert len(blocks) == 2
    parser = build_parser()
    for block in blocks:
        for part in block.strip().split("&&"):
            words = part.split()
            if words and words[0] == "symbio":
                parser.parse_args(words[1:])  # exits (SystemExit) on an unknown option
    assert "pip install ." in blocks[0] and "-e" not in blocks[0]
    assert 'pip install ".[test]"' in blocks[1] and "python -m pytest -q" in blocks[1]
