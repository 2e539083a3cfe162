"""Every scenario field documents itself, and the generated reference is current."""

from __future__ import annotations

from pathlib import Path

from mhbench.scenario.model import Scenario
from mhbench.scenario.reference import _models, markdown_reference

DOC = Path(__file__).parent.parent / "docs" / "scenario-reference.md"


def test_every_field_has_a_description() -> None:
    seen: list = []
    _models(Scenario, seen)
    assert len(seen) > 25
    undocumented = [
        f"{m.__name__}.{name}"
        for m in seen
        for name, field in m.model_fields.items()
        if name != "type" and not (field.description or "").strip()
    ]
    assert undocumented == []


def test_committed_reference_is_up_to_date() -> None:
    assert DOC.read_text(encoding="utf-8") == markdown_reference(), (
        "docs/scenario-reference.md is stale: run "
        "`python -m mhbench.scenario.reference > docs/scenario-reference.md`"
    )
