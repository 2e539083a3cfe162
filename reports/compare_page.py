"""The comparison page of two runs on the same scenario: metrics side by side, tracks overlaid.

Run A is drawn solid, run B dashed; the plots name them only "A" and "B"
(the page says which run each is).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mhbench.reports.leaderboard import COLUMNS, format_value, params_text
from mhbench.reports.plot_map import map_figure
from mhbench.reports.plot_trajectories import Series, trajectory_figure
from mhbench.reports.render import Entry, write_page
from mhbench.reports.run_page import Plot
from mhbench.reports.summary import metric_groups
from mhbench.reports.tracks import RunTracks

if TYPE_CHECKING:
    import jinja2

__all__ = ["MetricPair", "compare_href", "metric_pairs", "write_compare_page"]


@dataclass(frozen=True)
class MetricPair:
    """One metric of runs A and B as text; ``better`` is "a", "b" or "" (equal or unranked)."""

    name: str
    a: str
    b: str
    better: str = ""


def compare_href(a: Entry, b: Entry) -> str:
    """Link to the comparison page of ``a`` and ``b`` from the site root."""
    return f"compare/{a.page}--{b.page}/index.html"


def metric_pairs(a: Entry, b: Entry) -> list[MetricPair]:
    """Headline metrics (with the better run marked), then every other metric of either run."""
    out = []
    for col in COLUMNS:
        va, vb = col.value(a.run), col.value(b.run)
        better = ""
        if va is not None and vb is not None and va == va and vb == vb and va != vb:
            better = "a" if (va > vb) == col.higher_is_better else "b"
        out.append(
            MetricPair(
                col.label, format_value(va, col.digits), format_value(vb, col.digits), better
            )
        )
    rows_a = {(g.title, n): v for g in metric_groups(a.run) for n, v in g.rows}
    rows_b = {(g.title, n): v for g in metric_groups(b.run) for n, v in g.rows}
    for key in list(rows_a) + [k for k in rows_b if k not in rows_a]:
        out.append(MetricPair(f"{key[0]}: {key[1]}", rows_a.get(key, "–"), rows_b.get(key, "–")))
    return out


def write_compare_page(
    env: jinja2.Environment,
    a: Entry,
    b: Entry,
    tracks_a: RunTracks | None,
    tracks_b: RunTracks | None,
    root: Path,
) -> None:
    """Write the comparison page of ``a`` and ``b`` (same scenario) under the site ``root``."""
    out = root / Path(compare_href(a, b)).parent
    out.mkdir(parents=True, exist_ok=True)
    scene = a.scene
    plots = []
    series = [
        Series(label, t, ls)
        for label, t, ls in (("A", tracks_a, "-"), ("B", tracks_b, "--"))
        if t is not None
    ]
    if scene is not None and series:
        plots = [
            Plot(
                "trajectories",
                "Trajectories, A solid and B dashed",
                trajectory_figure(scene, series, out / "trajectories.svg"),
                "Per target: X and Y against time (ground truth black), and each run's "
                "ground-plane distance to the ground truth (m).",
            ),
            Plot(
                "map",
                "Top-down map, A solid and B dashed",
                map_figure(scene, series, out / "map.svg"),
                "Ground truth wide and pale; tracks in the colour of the target each is mapped to.",
            ),
        ]
    write_page(
        env,
        "compare.html",
        out / "index.html",
        root_prefix="../../",
        a=a,
        b=b,
        params_a=params_text(a.run.params),
        params_b=params_text(b.run.params),
        pairs=metric_pairs(a, b),
        plots=plots,
    )
