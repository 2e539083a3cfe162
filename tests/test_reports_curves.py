"""Robustness curves (reports/curves.py): a sweep's runs found from their datasets, each
point the mean over seeds with its bootstrap interval, categories, a second swept field (a
line per tracker and value), one value, escaping.

The runs are the tiny dataset (tests/tiny_dataset.py) under a sweep variant's name and
swept values, run by the oracle and given chosen metric values; no Blender.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from test_reports import make_run
from tiny_dataset import write_dataset

from mhbench.metrics.bootstrap import mean_interval
from mhbench.reports import build_site
from mhbench.reports.curves import (
    draw_curves,
    find_sweeps,
    sweep_curves,
    write_curves_page,
    x_values,
)
from mhbench.reports.render import environment
from mhbench.reports.runs import load_runs
from mhbench.reports.site import _entries

POWERS = (100, 400, 1600)
SEEDS = (0, 1, 2)
TRACKERS = ("alpha", "beta")


def value_of(metric: str, tracker: int, x: int, seed: int) -> float:
    """The metric value the test gives each run (distinct per run, seed spread)."""
    base = {"MOTA": 0.9, "IDF1": 0.8, "HOTA": 0.7, "MODA": 0.95}[metric]
    return base - 0.1 * x - 0.05 * tracker + 0.013 * seed * (1 + x)


PATHS = {"MOTA": ("clear", "mota"), "IDF1": ("identity", "idf1"), "HOTA": ("hota", "hota")}
PATHS["MODA"] = ("mod", "moda")


def make_variant(root: Path, name: str, seed: int, body: str) -> Path:
    text = f"name: {json.dumps(name)}\nseed: {seed}\ncameras: 2\n{body}"
    write_dataset(root / name, scenario_text=text)
    return root / name


def set_metrics(run: Path, tracker: str, values: dict[str, float]) -> None:
    results = json.loads((run / "results.json").read_text(encoding="utf-8"))
    for metric, v in values.items():
        block, key = PATHS[metric]
        results[block][key] = v
    (run / "results.json").write_text(json.dumps(results), encoding="utf-8")
    info = json.loads((run / "run.json").read_text(encoding="utf-8"))
    info["tracker"] = tracker
    (run / "run.json").write_text(json.dumps(info), encoding="utf-8")


def make_sweep(
    root: Path, base: str, xs: list[object], label: str, field: str, floors: Sequence = (None,)
) -> Path:
    """Datasets ``<base>-<label><x>-seed<s>`` with ``field`` = x (every light's power_w when
    ``field`` is lights), 2 trackers each; returns the results folder. ``floors`` (with
    lights) sweeps ``floor.type`` too: ``<base>-power_w<x>-type<floor>-seed<s>``, the k-th
    floor's metrics 0.2 below :func:`value_of`."""
    results = root / "results"
    for i, x in enumerate(xs):
        for k, floor in enumerate(floors):
            for s in SEEDS:
                if field == "lights":
                    body = f"lights:\n- {{name: a, power_w: {x}}}\n- {{name: b, power_w: {x}}}\n"
                else:
                    body = f"floor: {{type: {json.dumps(x)}}}\n"
                tag = re.sub(r"[^A-Za-z0-9.]+", "_", str(x)).strip("_")  # as the loader labels
                name = f"{base}-{label}{tag}"
                if floor is not None:
                    body += f"floor: {{type: {floor}}}\n"
                    name += f"-type{floor}"
                ds = make_variant(root / "datasets", f"{name}-seed{s}", s, body)
                for t, tracker in enumerate(TRACKERS):
                    run = make_run(ds, results / f"{tracker}-{ds.name}")
                    values = {m: value_of(m, t, i, s) - 0.2 * k for m in PATHS}
                    set_metrics(run, tracker, values)
    return results


@pytest.fixture(scope="module")
def power_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_sweep(tmp_path_factory.mktemp("power"), "smoke", list(POWERS), "power_w", "lights")


def sweeps_of(results: Path, within) -> list:
    return find_sweeps(_entries(load_runs([results]), within))


def curves_pages(results: Path, root: Path) -> None:
    """The curves pages alone (build_site also draws every run page: 2 s a run here)."""
    with ExitStack() as within:
        for sweep in sweeps_of(results, within):
            write_curves_page(environment(), sweep, root)


def test_the_sweep_is_found_and_each_point_is_the_mean_over_seeds(power_sweep: Path) -> None:
    with ExitStack() as within:
        (sweep,) = sweeps_of(power_sweep, within)
        assert sweep.base == "smoke"
        assert sweep.variables == ["lights[*].power_w"]
        assert sorted(set(sweep.seeds)) == list(SEEDS)
        assert x_values(sweep) == [float(p) for p in POWERS]
        curves = sweep_curves(sweep)
        assert [c.tracker.split(" (")[0] for c in curves] == list(TRACKERS)
        assert list(curves[0].points) == ["MOTA", "IDF1", "HOTA", "MODA"]
        for t, c in enumerate(curves):
            for m in PATHS:
                for i, p in enumerate(c.points[m]):
                    values = [value_of(m, t, i, s) for s in SEEDS]
                    assert p.x == POWERS[i]
                    assert p.interval.n == 3
                    assert p.interval.mean == pytest.approx(np.mean(values), abs=1e-12)
                    expected = mean_interval(values)
                    assert (p.interval.low, p.interval.high) == (expected.low, expected.high)
                    assert p.interval.low < p.interval.mean < p.interval.high
        fig = Figure()
        draw_curves(fig, sweep, curves)
        titles = [ax.get_title() for ax in fig.axes]
        for ax, m in zip(fig.axes, titles, strict=True):
            for t, (line, band) in enumerate(zip(ax.lines, ax.collections, strict=True)):
                assert list(line.get_xdata()) == list(POWERS)
                means = [np.mean([value_of(m, t, i, s) for s in SEEDS]) for i in range(3)]
                np.testing.assert_allclose(line.get_ydata(), means, atol=1e-12)
                ys = band.get_paths()[0].vertices[:, 1]
                lows = [mean_interval([value_of(m, t, i, s) for s in SEEDS]).low for i in range(3)]
                assert min(ys) == pytest.approx(min(lows))


def test_report_builds_a_curves_page_linked_from_the_index(power_sweep: Path, tmp_path) -> None:
    alpha = sorted(power_sweep.glob("alpha-*"))  # one tracker: 9 run pages, no comparisons
    index = build_site(alpha, tmp_path / "site")
    page = tmp_path / "site" / "curves" / "smoke" / "index.html"
    assert 'href="curves/smoke/index.html"' in index.read_text(encoding="utf-8")
    html = page.read_text(encoding="utf-8")
    assert "Content-Security-Policy" in html and "default-src 'none'" in html
    assert (page.parent / "curves.svg").read_bytes().startswith(b"<?xml")
    assert "lights[*].power_w" in html and '<img src="curves.svg"' in html
    first = np.mean([value_of("MOTA", 0, 0, s) for s in SEEDS])
    assert f"{first:.3f}" in html
    svg = (page.parent / "curves.svg").read_bytes()
    curves_pages(power_sweep, tmp_path / "again")
    assert "beta" in (tmp_path / "again" / "curves" / "smoke" / "index.html").read_text("utf-8")
    curves_pages(power_sweep, tmp_path / "twice")
    again = (tmp_path / "again" / "curves" / "smoke" / "curves.svg").read_bytes()
    assert again == (tmp_path / "twice" / "curves" / "smoke" / "curves.svg").read_bytes()
    assert again != svg  # two lines here, one in the site


def test_a_non_numeric_swept_value_is_drawn_as_categories(tmp_path: Path) -> None:
    results = make_sweep(tmp_path, "cat", ["checker", "plain", "wood"], "type", "floor")
    with ExitStack() as within:
        (sweep,) = sweeps_of(results, within)
        assert sweep.variables == ["floor.type"]
        assert x_values(sweep) == ["checker", "plain", "wood"]
        fig = Figure()
        draw_curves(fig, sweep, sweep_curves(sweep))
        for ax in fig.axes:
            assert list(ax.get_xticks()) == [1, 2, 3]
            assert list(ax.lines[0].get_xdata()) == [1, 2, 3]
    curves_pages(results, tmp_path / "site")
    html = (tmp_path / "site" / "curves" / "cat" / "index.html").read_text(encoding="utf-8")
    assert "numbered as in the table" in html
    for i, name in enumerate(["checker", "plain", "wood"], 1):
        assert f'<td class="num">{i}</td><td>{name}</td>' in html


def test_a_second_swept_field_gives_a_line_per_tracker_and_value(tmp_path: Path) -> None:
    floors = ("checker", "wood")
    results = make_sweep(tmp_path, "grid", list(POWERS), "power_w", "lights", floors)
    lines = [(t, k) for t in range(len(TRACKERS)) for k in range(len(floors))]  # A..D

    def means(m: str, t: int, k: int) -> list[float]:
        return [np.mean([value_of(m, t, i, s) - 0.2 * k for s in SEEDS]) for i in range(3)]

    with ExitStack() as within:
        (sweep,) = sweeps_of(results, within)
        assert sweep.variables == ["lights[*].power_w", "floor.type"]  # the name's order
        assert x_values(sweep) == [float(p) for p in POWERS]
        curves = sweep_curves(sweep)
        assert [(c.letter, c.tracker, c.others) for c in curves] == [
            (letter, TRACKERS[t], (floors[k],))
            for letter, (t, k) in zip("ABCD", lines, strict=True)
        ]
        for c, (t, k) in zip(curves, lines, strict=True):
            for m in PATHS:
                assert [p.x for p in c.points[m]] == list(POWERS)
                assert [p.interval.n for p in c.points[m]] == [3, 3, 3]
                got = [p.interval.mean for p in c.points[m]]
                np.testing.assert_allclose(got, means(m, t, k), atol=1e-12)
                for p in c.points[m]:  # the seeds of this line's runs alone
                    assert sorted(e.run.tracker for e in p.runs) == [TRACKERS[t]] * 3
                    assert {e.scenario.split("-")[2] for e in p.runs} == {f"type{floors[k]}"}
        fig = Figure()
        draw_curves(fig, sweep, curves)
        assert [ax.get_title() for ax in fig.axes] == list(PATHS)
        for ax in fig.axes:
            m = ax.get_title()
            assert [line.get_label() for line in ax.lines] == list("ABCD")
            bands = ax.collections  # a band per line
            for line, band, c, (t, k) in zip(ax.lines, bands, curves, lines, strict=True):
                assert list(line.get_xdata()) == list(POWERS)
                np.testing.assert_allclose(line.get_ydata(), means(m, t, k), atol=1e-12)
                ys = band.get_paths()[0].vertices[:, 1]
                assert min(ys) == pytest.approx(min(p.interval.low for p in c.points[m]))
                assert max(ys) == pytest.approx(max(p.interval.high for p in c.points[m]))
    curves_pages(results, tmp_path / "site")
    html = (tmp_path / "site" / "curves" / "grid" / "index.html").read_text(encoding="utf-8")
    assert "<th><code>floor.type</code></th>" in html
    for letter, (t, k) in zip("ABCD", lines, strict=True):
        assert f'<th scope="row">{letter}</th><td>{TRACKERS[t]}</td><td>{floors[k]}</td>' in html
    assert len(re.findall(r'<tr><th scope="row">[A-D]</th><td>\d', html)) == 12  # 4 lines x 3


def test_a_sweep_of_one_value_gives_a_note_instead_of_a_curve(tmp_path: Path) -> None:
    results = make_sweep(tmp_path, "one", [400], "power_w", "lights")
    curves_pages(results, tmp_path / "site")
    page = tmp_path / "site" / "curves" / "one" / "index.html"
    html = page.read_text(encoding="utf-8")
    assert "Only the seed varies among these runs" in html
    assert not (page.parent / "curves.svg").exists()
    mean = np.mean([value_of("MOTA", 0, 0, s) for s in SEEDS])
    assert f"{mean:.3f}" in html


def test_unrelated_datasets_make_no_sweep(tmp_path: Path) -> None:
    results = tmp_path / "results"
    a = make_variant(tmp_path, "paper-occlusion", 1, "")
    b = make_variant(tmp_path, "paper-light", 2, "floor: {type: wood}\n")
    same = [make_variant(tmp_path, f"copy-{x}", 3, "") for x in ("x", "y")]  # names differ only
    for ds in (a, b, *same):
        make_run(ds, results / ds.name)
    build_site([results], tmp_path / "site")
    assert not (tmp_path / "site" / "curves").exists()


def test_strings_on_the_curves_page_are_escaped(tmp_path: Path) -> None:
    payload = '<script>alert("x")</script>'
    results = make_sweep(tmp_path, "esc", [payload, "<b>", "plain"], "type", "floor")
    for run in results.iterdir():
        info = json.loads((run / "run.json").read_text(encoding="utf-8"))
        info["tracker"] = f"{info['tracker']}<img src=x onerror=alert(1)>"
        (run / "run.json").write_text(json.dumps(info), encoding="utf-8")
    curves_pages(results, tmp_path / "site")
    page = tmp_path / "site" / "curves" / "esc" / "index.html"
    html = page.read_text(encoding="utf-8")
    assert "<script>alert" not in html and "<img src=x" not in html and "<b>" not in html
    assert "&lt;script&gt;alert(&#34;x&#34;)&lt;/script&gt;" in html
    assert "alpha&lt;img src=x onerror=alert(1)&gt;" in html
    svg = (page.parent / "curves.svg").read_text(encoding="utf-8")
    assert "alpha" not in svg and "script" not in svg


def test_two_sweeps_never_share_a_page_folder() -> None:
    from mhbench.reports.curves import Sweep

    def page(base: str) -> str:
        return Sweep(base, [], [], [], []).page

    assert page("crowd-sweep") == "crowd-sweep"  # a name that is its own slug stays
    folded = {page(b) for b in ("crowd-sweep", "Crowd_Sweep", "crowd_sweep", "CROWD.sweep")}
    assert len(folded) == 4 and all(re.fullmatch(r"[a-z0-9-]+", p) for p in folded)
