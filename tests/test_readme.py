"""The README's examples work as written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from mhbench.scenario import load_scenarios

README = Path(__file__).parent.parent / "README.md"


def test_readme_scenario_validates(tmp_path: Path) -> None:
    block = re.search(r"```yaml\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert block is not None
    loaded = load_scenarios(tmp_path / "corridor.yaml", text=block.group(1))
    assert [ls.scenario.name for ls in loaded] == [
        "corridor-pair-power_w200",
        "corridor-pair-power_w800",
    ]
    assert loaded[0].scenario.humans[1].appearance.same_as == 1


def test_readme_python_example_runs() -> None:
    block = re.search(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert block is not None
    namespace: dict[str, object] = {}
    exec(block.group(1), namespace)
    assert np.asarray(namespace["uv"]).shape == (1, 2)
