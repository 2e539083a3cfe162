"""The scenario DSL: a YAML file validated into pure data (no Blender needed).

>>> from mhbench.scenario import load_scenario
>>> loaded = load_scenario("my-lab.yaml")          # doctest: +SKIP
>>> loaded.scenario.n_frames, [c.name for c in loaded.scenario.cameras]  # doctest: +SKIP
"""

from mhbench.scenario.catalog import (
    builtin_names,
    builtin_path,
    builtin_summary,
    resolve_scenario,
)
from mhbench.scenario.dump import scenario_to_yaml
from mhbench.scenario.loader import (
    LoadedScenario,
    ScenarioError,
    load_scenario,
    load_scenarios,
)
from mhbench.scenario.model import Limits, Scenario, Sweep
from mhbench.scenario.schema import scenario_json_schema

__all__ = [
    "Limits",
    "LoadedScenario",
    "Scenario",
    "ScenarioError",
    "Sweep",
    "builtin_names",
    "builtin_path",
    "builtin_summary",
    "load_scenario",
    "load_scenarios",
    "resolve_scenario",
    "scenario_json_schema",
    "scenario_to_yaml",
]
