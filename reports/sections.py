"""The optional parts of ``results.json`` that timelines read: occlusion recovery and light changes.

Both are absent from older results (None here; the report leaves their marks
out). When present they are checked field by field.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mhbench.errors import UserInputError
from mhbench.reports.runs import RESULTS, Run

__all__ = ["LightChange", "Recovery", "light_changes", "recoveries"]


@dataclass(frozen=True)
class Recovery:
    """One occlusion event of ``results.json`` ``occlusion.events`` (frames inclusive).

    ``any_id_frame``/``same_id_frame``: first frame matched again to any id /
    to the id held before (None: censored).
    """

    target_id: int
    start_frame: int
    end_frame: int
    any_id_frame: int | None
    same_id_frame: int | None


@dataclass(frozen=True)
class LightChange:
    """One light change of ``results.json`` ``lighting.changes``: its frames, the frame
    conditions before and after (empty when not given), seconds until every target is
    matched again (None: censored or not given), targets lost and tracks ended after it."""

    start_frame: int
    end_frame: int
    recovery_s: float | None
    censored: bool
    before: str = ""
    after: str = ""
    targets_lost: tuple[int, ...] = ()
    tracks_ended: tuple[int, ...] = ()


def _items(run: Run, section: str, key: str) -> list[tuple[dict[str, Any], str]] | None:
    """The records of ``results.json`` ``section.key``, each with its field name for
    messages (``occlusion.events[3]``); None when absent."""
    block = run.results.get(section)
    if block is None:
        return None
    where = run.folder / RESULTS
    if not isinstance(block, dict):
        raise UserInputError(f"{where}: field {section}: expected an object")
    items = block.get(key)
    if items is None:
        return None
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise UserInputError(f"{where}: field {section}.{key}: expected a list of objects")
    return [(item, f"{section}.{key}[{n}]") for n, item in enumerate(items)]


def _int(item: dict, key: str, where: Path, field: str) -> int:
    value = item.get(key)
    if isinstance(value, bool) or not isinstance(value, int):
        raise UserInputError(f"{where}: field {field}.{key}: expected an integer, got {value!r}")
    return value


def _ids(item: dict, key: str, where: Path, field: str) -> tuple[int, ...]:
    value = item.get(key, [])
    ok = isinstance(value, list) and all(
        isinstance(v, int) and not isinstance(v, bool) for v in value
    )
    if not ok:
        raise UserInputError(f"{where}: field {field}.{key}: expected a list of integer ids")
    return tuple(value)


def _opt_int(item: dict, key: str, where: Path, field: str) -> int | None:
    return None if item.get(key) is None else _int(item, key, where, field)


def recoveries(run: Run) -> list[Recovery] | None:
    """The run's occlusion events with their recovery frames, or None when not scored."""
    items = _items(run, "occlusion", "events")
    if items is None:
        return None
    where = run.folder / RESULTS
    return [
        Recovery(
            _int(item, "target_id", where, f),
            _int(item, "start_frame", where, f),
            _int(item, "end_frame", where, f),
            _opt_int(item, "any_id_frame", where, f),
            _opt_int(item, "same_id_frame", where, f),
        )
        for item, f in items
    ]


def light_changes(run: Run) -> list[LightChange] | None:
    """The run's light changes with recovery times, or None when not scored."""
    items = _items(run, "lighting", "changes")
    if items is None:
        return None
    where = run.folder / RESULTS
    out = []
    for item, f in items:
        rec = item.get("recovery_s")
        if rec is not None and (isinstance(rec, bool) or not isinstance(rec, int | float)):
            raise UserInputError(f"{where}: field {f}.recovery_s: expected a number or null")
        out.append(
            LightChange(
                _int(item, "start_frame", where, f),
                _int(item, "end_frame", where, f),
                None if rec is None else float(rec),
                bool(item.get("censored", rec is None)),
                str(item.get("before", "")),
                str(item.get("after", "")),
                _ids(item, "targets_lost", where, f),
                _ids(item, "tracks_ended", where, f),
            )
        )
    return out
