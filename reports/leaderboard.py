"""The index's leaderboard: one row per run (tracker x scenario), one column per headline metric.

Runs of different protocols (`mhbench.protocol`: what the tracker saw) are
never ranked together: `protocol_groups` splits the rows into one table per
protocol, in the registry's order, runs that record none last.

Each value comes from ``results.json`` when it has it, else from
``summary.csv`` or ``run.json``; a value that no file holds is None (shown
as a dash and sorted last). Occlusion recovery is the median time to the same
id after an occlusion; the lighting column is the worst ratio of HOTA under a
lighting condition to HOTA under good light (``lighting.degradation``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from mhbench.errors import UserInputError
from mhbench.reports.runs import RESULTS, Run

__all__ = [
    "COLUMNS",
    "NOT_RECORDED",
    "Column",
    "ProtocolGroup",
    "Row",
    "format_value",
    "leaderboard_rows",
    "params_text",
    "protocol_groups",
]

NOT_RECORDED = "not recorded"
"""The protocol column of a run whose files name none (made before protocols existed)."""


@dataclass(frozen=True)
class Column:
    """A leaderboard column; ``value(run)`` -> float or None."""

    key: str
    label: str
    title: str
    higher_is_better: bool
    digits: int
    value: Callable[[Run], float | None]


def _first(
    run: Run, path: str, summary_key: str | None = None, info_key: str | None = None
) -> float | None:
    v = run.metric(path)
    if v is None and summary_key is not None:
        s = run.summary.get(summary_key)
        v = s if isinstance(s, float) else None
    if v is None and info_key is not None:
        i = run.info.get(info_key)
        v = float(i) if isinstance(i, int | float) and not isinstance(i, bool) else None
    return v


def lighting_ratio(run: Run) -> float | None:
    """Worst (smallest) HOTA ratio of a condition other than good to good
    (``lighting.degradation``), else ``light_HOTA_ratio`` of summary.csv."""
    block: Any = run.results.get("lighting")
    deg = block.get("degradation") if isinstance(block, dict) else None
    if deg is None:
        return _first(run, "lighting.HOTA_ratio", "light_HOTA_ratio")
    if not isinstance(deg, dict):
        raise UserInputError(
            f"{run.folder / RESULTS}: field lighting.degradation: expected an object"
        )
    ratios = []
    for condition in sorted(c for c in deg if c != "good"):
        v = run.metric(f"lighting.degradation.{condition}.HOTA")
        if v is not None and math.isfinite(v):
            ratios.append(v)
    return min(ratios) if ratios else None


def occlusion_recovery(run: Run) -> float | None:
    """Median seconds to the same id after an occlusion (``occlusion.same_id.median_s``)."""
    v = run.metric("occlusion.same_id.median_s")
    return v if v is not None else _first(run, "occlusion.median_same_s", "occl_same_id_median_s")


COLUMNS: tuple[Column, ...] = (
    Column(
        "hota",
        "HOTA",
        "Higher Order Tracking Accuracy, mean over the 19 localisation thresholds",
        True,
        3,
        lambda r: _first(r, "hota.hota", "HOTA"),
    ),
    Column(
        "mota",
        "MOTA",
        "Multiple Object Tracking Accuracy (CLEAR MOT)",
        True,
        3,
        lambda r: _first(r, "clear.mota", "MOTA"),
    ),
    Column(
        "idf1", "IDF1", "Identity F1 score", True, 3, lambda r: _first(r, "identity.idf1", "IDF1")
    ),
    Column(
        "rmse_x",
        "RMSE X (m)",
        "Root mean square error along world x, metres",
        False,
        3,
        lambda r: _first(r, "axis_errors.overall.x.rmse", "RMSE_x"),
    ),
    Column(
        "rmse_y",
        "RMSE Y (m)",
        "Root mean square error along world y, metres",
        False,
        3,
        lambda r: _first(r, "axis_errors.overall.y.rmse", "RMSE_y"),
    ),
    Column(
        "rmse_z",
        "RMSE Z (m)",
        "Root mean square error along world z, metres",
        False,
        3,
        lambda r: _first(r, "axis_errors.overall.z.rmse", "RMSE_z"),
    ),
    Column(
        "occlusion",
        "Occl. recovery (s)",
        "Median seconds until a target is matched to its earlier id after an occlusion",
        False,
        2,
        occlusion_recovery,
    ),
    Column(
        "lighting",
        "Light ratio",
        "Worst HOTA under a lighting condition over HOTA in good light (1 = no degradation)",
        True,
        2,
        lighting_ratio,
    ),
    Column(
        "fps",
        "fps",
        "Frames the tracker processes per second of step time",
        True,
        1,
        lambda r: _first(r, "runtime.frames_per_second", "fps", "frames_per_second"),
    ),
)


@dataclass(frozen=True)
class Row:
    """One leaderboard row; ``values`` in the order of ``COLUMNS``; ``protocol`` the run's
    protocol name (`NOT_RECORDED` when its files name none)."""

    href: str
    tracker: str
    params: str
    scenario: str
    values: tuple[float | None, ...]
    protocol: str = NOT_RECORDED
    suite: str = ""
    """The suite the run belongs to; empty for a single evaluation."""


@dataclass(frozen=True)
class ProtocolGroup:
    """The rows of one protocol, ranked among themselves only.

    ``name``: the protocol (or `NOT_RECORDED`); ``description``, ``prior_knowledge``:
    from `mhbench.protocol.PROTOCOLS` (empty and None for a name it does not know);
    ``anchor``: ``[a-z0-9-]`` id of its table.
    """

    name: str
    description: str
    prior_knowledge: bool | None
    anchor: str
    rows: tuple[Row, ...]


def protocol_groups(rows: Sequence[Row]) -> list[ProtocolGroup]:
    """``rows`` split by protocol, in the registry's order, then unknown names, then
    `NOT_RECORDED`; each group keeps the rows' order."""
    import re

    from mhbench.protocol import PROTOCOLS

    known = list(PROTOCOLS)
    by_name: dict[str, list[Row]] = {}
    for row in rows:
        by_name.setdefault(row.protocol, []).append(row)

    def order(name: str) -> tuple[int, str]:
        rank = known.index(name) if name in known else len(known) + (name == NOT_RECORDED)
        return rank, name

    groups = []
    for name in sorted(by_name, key=order):
        p = PROTOCOLS.get(name)
        groups.append(
            ProtocolGroup(
                name,
                p.description if p is not None else "",
                p.prior_knowledge if p is not None else None,
                "protocol-" + (re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "none"),
                tuple(by_name[name]),
            )
        )
    return groups


def params_text(params: dict[str, Any]) -> str:
    """``key=value, ...`` with values as JSON (strings bare), keys sorted."""
    return ", ".join(
        f"{k}={v if isinstance(v, str) else json.dumps(v, default=str)}"
        for k, v in sorted(params.items())
    )


def leaderboard_rows(entries: Sequence[tuple[Run, str, str]]) -> list[Row]:
    """Rows for ``(run, scenario name, page href)`` entries, in their order."""
    return [
        Row(
            href,
            run.tracker,
            params_text(run.params),
            scenario,
            tuple(c.value(run) for c in COLUMNS),
            run.protocol or NOT_RECORDED,
            run.suite or "",
        )
        for run, scenario, href in entries
    ]


def format_value(value: float | None, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals; a dash for None or NaN; infinity as ``inf``."""
    if value is None or math.isnan(value):
        return "–"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return f"{value:.{digits}f}"
