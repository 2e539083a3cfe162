"""Write a scenario back as YAML: the resolved form with every default filled in."""

from __future__ import annotations

from typing import Any

import yaml

from mhbench.scenario.model import Scenario

__all__ = ["mapping_to_yaml", "scenario_to_yaml"]


class _Dumper(yaml.SafeDumper):
    """Short lists of numbers in flow style (``[1.0, 2.0]``), everything else in block style."""


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flat = all(isinstance(v, (int, float, str, bool)) or v is None for v in data)
    nested = all(isinstance(v, list) and all(isinstance(x, (int, float)) for x in v) for v in data)
    return dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=bool(data) and (flat or nested)
    )


_Dumper.add_representer(list, _represent_list)


def scenario_to_yaml(scenario: Scenario) -> str:
    """The resolved scenario as YAML text; same scenario, same bytes."""
    return mapping_to_yaml(scenario.resolved_dict())


def mapping_to_yaml(data: dict[str, Any]) -> str:
    """A scenario's data (as `Scenario.resolved_dict` gives it) as YAML text, keys in their
    order, short lists of numbers in flow style; same data, same bytes."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)
