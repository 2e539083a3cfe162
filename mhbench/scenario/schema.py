"""JSON Schema of scenario files, for editors (``mhbench schema > scenario.schema.json``)."""

from __future__ import annotations

from typing import Any

from mhbench.scenario.model import Scenario

__all__ = ["scenario_json_schema"]


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) that scenario YAML files follow."""
    schema = Scenario.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "mhbench scenario"
    return schema
