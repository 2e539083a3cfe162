"""Tracker plug-ins found through the entry-point group ``mhbench.trackers``.

A package registers a tracker with, in its ``pyproject.toml``::

    [project.entry-points."mhbench.trackers"]
    mytracker = "mypackage.tracker:MyTracker"

A plug-in that fails to import, or is not a `Tracker`, is reported with its
name and error and does not hide the others. Parameters are named as in
`Tracker.param_names`: a group's fields as ``<group>__<field>``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

from mhbench.errors import UserInputError
from mhbench.tracker import Tracker

__all__ = ["ENTRY_POINT_GROUP", "TrackerEntry", "load_tracker", "tracker_entries"]

ENTRY_POINT_GROUP = "mhbench.trackers"


@dataclass(frozen=True)
class TrackerEntry:
    """One registered plug-in: its class, or why it could not be loaded."""

    name: str
    target: str
    """``module:attribute`` as registered."""
    cls: type[Tracker] | None
    error: str | None = None


def _load(ep: Any) -> TrackerEntry:
    try:
        obj = ep.load()
    except Exception as exc:  # a broken plug-in must not break the others
        return TrackerEntry(ep.name, ep.value, None, f"cannot import: {type(exc).__name__}: {exc}")
    if not (isinstance(obj, type) and issubclass(obj, Tracker)):
        return TrackerEntry(ep.name, ep.value, None, "is not a subclass of mhbench.tracker.Tracker")
    return TrackerEntry(ep.name, ep.value, obj)


def tracker_entries() -> dict[str, TrackerEntry]:
    """Every registered tracker by name, sorted; broken ones carry their error."""
    eps = entry_points(group=ENTRY_POINT_GROUP)
    return {ep.name: _load(ep) for ep in sorted(eps, key=lambda e: e.name)}


def load_tracker(name: str, **params: Any) -> Tracker:
    """An instance of the tracker registered as ``name``, built with ``params``."""
    entries = tracker_entries()
    entry = entries.get(name)
    if entry is None:
        known = ", ".join(entries) or "none"
        raise UserInputError(f"no tracker named {name!r}; registered trackers: {known}")
    if entry.cls is None:
        raise UserInputError(f"tracker {name!r} ({entry.target}) {entry.error}")
    unknown = entry.cls.check_param_names(params)
    if unknown:
        raise UserInputError(
            f"tracker {name!r}: unknown parameter(s) {', '.join(unknown)}; "
            f"its parameters are {', '.join(entry.cls.param_names()) or 'none'}"
        )
    return entry.cls.from_params(**params)
