"""Every example of docs/ecosystem.md runs: each ```python block that starts with
``# example: NAME`` is one test, executed as written."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "ecosystem.md"
_BLOCK = re.compile(r"```python\n(# example: (\S+)\n.*?)```", re.S)
EXAMPLES = {name: code for code, name in _BLOCK.findall(DOC.read_text())}
# what each framework section must show (the "done when": MAPPO and PettingZoo run in CI)
REQUIRED = {"seeding", "torchrl-pipeline", "layout-flat-mlp", "layout-channels-last-cnn",
            "one-hot-actions", "mappo", "gymnasium", "pettingzoo", "benchmarl"}


def test_the_page_has_every_example():
    assert set(EXAMPLES) >= REQUIRED
    assert len(_BLOCK.findall(DOC.read_text())) == len(EXAMPLES)  # names are unique
    assert DOC.read_text().count("```python") == len(EXAMPLES)  # no block escapes the tests


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_example_runs(name):
    if name == "benchmarl" and importlib.util.find_spec("benchmarl") is None:
        from panama.integrations.benchmarl import INCOMPATIBILITY

        pytest.skip(f"BenchMARL is not installed: {INCOMPATIBILITY}")
    if name == "pettingzoo":
        pytest.importorskip("pettingzoo")
    exec(compile(EXAMPLES[name], f"{DOC}:{name}", "exec"), {"__name__": f"ecosystem_{name}"})
