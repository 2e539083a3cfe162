"""Robustness curves: the headline metrics of a sweep's variants against the swept value.

A sweep (docs/scenario.md) expands one file into datasets named
``<base>-<label>...`` (``smoke-power_w400-seed1``) whose resolved
``scenario.yaml`` files differ only in the swept fields; the file records
the values, not which field was swept. :func:`find_sweeps` recovers the
sweeps among a report's runs: datasets sharing a base name whose resolved
scenarios differ only in fields their names' labels account for (a grid
field ``a.b[*].c`` by ``c<value>``, ``n_humans`` by ``n<count>``, the seed by
``seed<value>``). The seed is the replicate: each point is the mean over
seeds (and over runs) with its 95% bootstrap interval
(:func:`mhbench.metrics.bootstrap.mean_interval`). The first other swept
field is the x axis (numbers on a numeric axis, logarithmic when they are positive
and span 10x or more; anything else as numbered categories); one line per tracker
(its parameters named where one tracker ran with several) and per value of any
further field.

Plots carry no user strings: series are letters and categories numbers, and
the page (autoescaped) says what each is.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mhbench.metrics.bootstrap import Interval, mean_interval
from mhbench.reports.figures import svg_figure
from mhbench.reports.leaderboard import format_value, params_text
from mhbench.reports.palette import colour_of
from mhbench.reports.render import Entry, slug, write_page

if TYPE_CHECKING:
    import jinja2
    from matplotlib.figure import Figure

__all__ = [
    "METRICS",
    "Curve",
    "Point",
    "Sweep",
    "curve_figure",
    "draw_curves",
    "find_sweeps",
    "letter",
    "log_x",
    "metrics_present",
    "sweep_curves",
    "write_curves_page",
    "x_values",
]

METRICS: tuple[tuple[str, str], ...] = (
    ("MOTA", "clear.mota"),
    ("IDF1", "identity.idf1"),
    ("HOTA", "hota.hota"),
    ("MODA", "mod.moda"),
)
"""Headline metric -> its path in results.json (else the summary.csv column of that name)."""

SEED = "seed"
N_HUMANS = "n_humans"


@dataclass(frozen=True)
class Sweep:
    """The runs of one sweep: ``base`` name, the swept ``variables`` (x axis first, the seed
    left out), each entry's values of them, and whether the seed varies."""

    base: str
    variables: list[str]
    entries: list[Entry]
    values: list[tuple[Any, ...]]
    seeds: list[Any]

    @property
    def page(self) -> str:
        """The folder of its page under ``curves/`` (``[a-z0-9-]`` only): the base name, with
        a digest of it where the slug changed it, so two bases never share a folder."""
        folder = slug(self.base)
        if folder == self.base:
            return folder
        return f"{folder}-{hashlib.sha256(self.base.encode()).hexdigest()[:8]}"

    @property
    def href(self) -> str:
        return f"curves/{self.page}/index.html"

    @property
    def xs(self) -> list[Any]:
        """The x axis' values in order (:func:`x_values`)."""
        return x_values(self)

    @property
    def numeric(self) -> bool:
        """Whether the x values are numbers (else categories)."""
        return all(_is_number(v) for v in self.xs)

    @property
    def seed_texts(self) -> list[str]:
        """The seeds among the runs, as text."""
        seeds = {repr(s): s for s in self.seeds}.values()
        return [repr(s) for s in sorted(seeds, key=lambda s: (str(type(s)), s))]


@dataclass(frozen=True)
class Point:
    """One x value of one curve: the metric over the runs there (one per seed)."""

    x: Any
    interval: Interval
    runs: list[Entry]


@dataclass(frozen=True)
class Curve:
    """One line: ``letter`` on the plot, ``tracker`` (with parameters) and ``others`` (the
    values of the swept fields beyond the first) on the page; points per metric."""

    letter: str
    tracker: str
    others: tuple[Any, ...]
    colour: str
    points: dict[str, list[Point]]


def _flatten(node: Any, prefix: str, out: dict[str, Any]) -> None:
    """Leaves of a scenario's data by path (``lights[0].power_w``); a list of scalars is one
    leaf (a tuple), another list also gives its length under ``#path``."""
    if isinstance(node, dict):
        for k, v in node.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(node, list):
        if all(not isinstance(v, dict | list) for v in node):
            out[prefix] = tuple(node)
            return
        out[f"#{prefix}"] = len(node)
        for i, v in enumerate(node):
            _flatten(v, f"{prefix}[{i}]", out)
    else:
        out[prefix] = node


def _scenario_leaves(entry: Entry) -> dict[str, Any] | None:
    import yaml

    if entry.scene is None:
        return None
    path = Path(entry.scene.root) / "scenario.yaml"
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict):
        return None
    out: dict[str, Any] = {}
    _flatten(data, "", out)
    return out


def _label_matches(token: str, last: str, value: Any) -> bool:
    """Whether the name token ``token`` is the sweep's label of ``last`` = ``value``
    (the loader's ``_label``; a number may read back as float: 400 vs 400.0)."""
    if not token.startswith(last):
        return False
    rest = token[len(last) :]
    if rest == re.sub(r"[^A-Za-z0-9.]+", "_", str(value)).strip("_"):
        return True
    if isinstance(value, int | float) and not isinstance(value, bool):
        try:
            return float(rest) == float(value)
        except ValueError:
            return False
    return False


def _variables(leaves: list[dict[str, Any]]) -> list[tuple[str, str, list[Any]]] | None:
    """The swept fields of datasets with these leaves: (name, label prefix, value per
    dataset), the seed included; None when a difference is no sweep field."""
    keys = sorted(set().union(*leaves) - {"name"})
    varying = [k for k in keys if len({repr(d.get(k, "<absent>")) for d in leaves}) > 1]
    lists = [k[1:] for k in varying if k.startswith("#")]
    out: dict[str, tuple[str, str, list[Any]]] = {}
    for k in varying:
        if any(k.startswith(f"{p}[") or k.startswith(f"#{p}[") for p in lists):
            continue  # inside a list whose length is swept
        values = [d.get(k) for d in leaves]
        if k.startswith("#"):
            if k != "#humans":
                return None
            out[N_HUMANS] = (N_HUMANS, "n", values)
            continue
        if any(v is None for v in values):
            return None
        name = re.sub(r"\[\d+\]", "[*]", k)
        last = re.sub(r"\[.*?\]", "", name.split(".")[-1])
        if name in out and out[name][2] != values:
            name = k  # items of a list set to different values: not one [*] field
        out.setdefault(name, (name, "seed" if k == SEED else last, values))
    return list(out.values())


def _as_sweep(base: str, entries: list[Entry], leaves: list[dict[str, Any]]) -> Sweep | None:
    variables = _variables(leaves)
    if not variables:  # None: not a sweep; []: the same scenario under two names
        return None
    names = [str(d.get("name", e.scenario)) for d, e in zip(leaves, entries, strict=True)]
    for i, name in enumerate(names):
        tokens = name[len(base) + 1 :].split("-")
        for _, last, values in variables:
            if not any(_label_matches(t, last, values[i]) for t in tokens):
                return None
    order = {t: j for j, t in enumerate(names[0][len(base) + 1 :].split("-"))}

    def position(var: tuple[str, str, list[Any]]) -> int:
        hits = [
            j for t, j in order.items() if _label_matches(t, var[1], var[2][0]) and var[0] != SEED
        ]
        return min(hits) if hits else len(order)

    swept = sorted((v for v in variables if v[0] != SEED), key=position)
    seed = [v for v in variables if v[0] == SEED]
    return Sweep(
        base,
        [v[0] for v in swept],
        entries,
        [tuple(v[2][i] for v in swept) for i in range(len(entries))],
        seed[0][2] if seed else [leaves[i].get(SEED) for i in range(len(entries))],
    )


def find_sweeps(entries: Sequence[Entry]) -> list[Sweep]:
    """The sweeps among ``entries`` (their datasets' ``scenario.yaml``; see the module
    docstring): groups of at least 2 datasets, the shortest base name first."""
    datasets: dict[Path, list[Entry]] = {}
    leaves: dict[Path, dict[str, Any]] = {}
    for e in entries:
        d = _scenario_leaves(e)
        if d is None or e.scene is None:
            continue
        key = Path(e.scene.root).resolve()
        datasets.setdefault(key, []).append(e)
        leaves[key] = d
    names = {k: str(leaves[k].get("name", datasets[k][0].scenario)) for k in datasets}
    bases = sorted(
        {"-".join(n.split("-")[:i]) for n in names.values() for i in range(1, n.count("-") + 1)},
        key=lambda b: (b.count("-"), b),
    )
    taken: set[Path] = set()
    out = []
    for base in bases:
        group = [k for k in datasets if k not in taken and names[k].startswith(f"{base}-")]
        if len(group) < 2:
            continue
        group.sort(key=lambda k: names[k])
        flat = [e for k in group for e in datasets[k]]
        sweep = _as_sweep(base, flat, [leaves[k] for k in group for _ in datasets[k]])
        if sweep is not None:
            taken.update(group)
            out.append(sweep)
    return out


def _metric(entry: Entry, label: str, path: str) -> float:
    v = entry.run.metric(path)
    if v is None:
        s = entry.run.summary.get(label)
        v = s if isinstance(s, float) else None
    return math.nan if v is None else v


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def letter(i: int) -> str:
    """The plot's name of series ``i``: A..Z, then S27, S28, ..."""
    return chr(ord("A") + i) if i < 26 else f"S{i + 1}"


def x_values(sweep: Sweep) -> list[Any]:
    """The x axis' values in order: numbers ascending, else categories by their text."""
    xs = {repr(v[0]): v[0] for v in sweep.values} if sweep.variables else {}
    vals = list(xs.values())
    if all(_is_number(v) for v in vals):
        return sorted(vals)
    return sorted(vals, key=str)


def log_x(xs: Sequence[Any]) -> bool:
    """Whether numbers ``xs`` are drawn on a log axis: all positive, spanning 10x or more."""
    return bool(xs) and min(xs) > 0 and max(xs) >= 10 * min(xs)


def metrics_present(sweep: Sweep) -> list[str]:
    """The headline metrics some run of the sweep holds (MODA only where scored)."""
    return [
        label
        for label, path in METRICS
        if any(math.isfinite(_metric(e, label, path)) for e in sweep.entries)
    ]


def sweep_curves(sweep: Sweep) -> list[Curve]:
    """A curve per tracker (with parameters) and values of the further swept fields; each
    point the mean over the runs at that x (one per seed) with its 95% bootstrap interval."""
    groups: dict[tuple[str, str], dict[str, Any]] = {}
    variants: dict[str, set[str]] = {}
    for e in sweep.entries:
        variants.setdefault(e.run.tracker, set()).add(params_text(e.run.params))
    for e, vals in zip(sweep.entries, sweep.values, strict=True):
        params = params_text(e.run.params)
        several = len(variants[e.run.tracker]) > 1  # name the parameters only where they differ
        tracker = f"{e.run.tracker} ({params})" if params and several else e.run.tracker
        key = (tracker, repr(vals[1:]))
        g = groups.setdefault(key, {"others": vals[1:], "at": {}})
        g["at"].setdefault(repr(vals[0]) if vals else "", []).append(e)
    xs = x_values(sweep)
    metrics = metrics_present(sweep)
    out = []
    for i, key in enumerate(sorted(groups)):
        g = groups[key]
        points: dict[str, list[Point]] = {m: [] for m in metrics}
        for x in xs or [None]:
            runs = g["at"].get(repr(x) if x is not None else "", [])
            if not runs:
                continue
            for label, path in METRICS:
                if label in points:
                    values = [_metric(e, label, path) for e in runs]
                    points[label].append(Point(x, mean_interval(values), runs))
        out.append(
            Curve(letter(i), key[0], g["others"], colour_of(list(range(len(groups))), i), points)
        )
    return out


def draw_curves(fig: Figure, sweep: Sweep, curves: Sequence[Curve]) -> None:
    """One panel per metric: each curve's means (line and dots) and intervals (band)."""
    metrics = metrics_present(sweep)
    xs = x_values(sweep)
    numeric = sweep.numeric
    axes = fig.subplots(1, len(metrics), squeeze=False)[0]
    for ax, metric in zip(axes, metrics, strict=True):
        for c in curves:
            pts = c.points[metric]
            x = [p.x if numeric else xs.index(p.x) + 1 for p in pts]
            mean = [p.interval.mean for p in pts]
            ax.plot(x, mean, marker="o", color=c.colour, label=c.letter, linewidth=1.4)
            ax.fill_between(
                x,
                [p.interval.low for p in pts],
                [p.interval.high for p in pts],
                color=c.colour,
                alpha=0.18,
                linewidth=0,
            )
        ax.set_title(metric)
        ax.set_xlabel("swept value" if numeric else "swept value (number, see the table)")
        if numeric and log_x(xs):
            ax.set_xscale("log")
        if not numeric:
            ax.set_xticks(range(1, len(xs) + 1))
        ax.legend(loc="best")


def curve_figure(path: Path, sweep: Sweep, curves: Sequence[Curve]) -> None:
    """The curves of every headline metric side by side, as SVG at ``path``."""
    n = max(1, len(metrics_present(sweep)))
    with svg_figure(path, 2.6 * n + 0.4, 2.8) as fig:
        draw_curves(fig, sweep, curves)


def write_curves_page(env: jinja2.Environment, sweep: Sweep, root: Path) -> str:
    """Write ``curves/<base>/index.html`` (and its ``curves.svg``); returns its href."""
    page = root / "curves" / sweep.page / "index.html"
    page.parent.mkdir(parents=True, exist_ok=True)
    xs = x_values(sweep)
    curves = sweep_curves(sweep)
    metrics = metrics_present(sweep)
    drawn = len(xs) >= 2 and bool(metrics)
    if drawn:
        curve_figure(page.parent / "curves.svg", sweep, curves)
    rows = [
        {
            "curve": c,
            "x": p.x,
            "number": xs.index(p.x) + 1 if p.x in xs else None,
            "cells": [
                (
                    format_value(c.points[m][k].interval.mean),
                    format_value(c.points[m][k].interval.low),
                    format_value(c.points[m][k].interval.high),
                )
                for m in metrics
            ],
            "n": p.interval.n,
            "runs": p.runs,
        }
        for c in curves
        for k, p in enumerate(c.points[metrics[0]] if metrics else [])
    ]
    write_page(
        env,
        "curves.html",
        page,
        root_prefix="../../",
        sweep=sweep,
        curves=curves,
        metrics=metrics,
        drawn=drawn,
        rows=rows,
    )
    return sweep.href
