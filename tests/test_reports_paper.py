"""The paper's Fig. 12, 13 and 14 (mhbench.reports.plot_paper) and the traces they read.

Fixtures: the tiny dataset (tests/tiny_dataset.py: 3 frames, 2 cameras, target 2
occluded in cam1 at frame 1, a light change at frame 2) with a noisy oracle run,
and a hand-written trace.jsonl whose values the figures must carry.
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from test_reports import make_dataset, make_run

from mhbench.cli import main
from mhbench.errors import UserInputError
from mhbench.reports import build_site, load_run
from mhbench.reports import plot_paper as pp
from mhbench.reports.scene import load_scene
from mhbench.reports.traces import load_traces
from mhbench.reports.tracks import analyse_run


def _target(tid: int, cd: float, fd: float, fused: float, fixed: float, **kw: object) -> dict:
    return {
        "id": tid,
        "colour_distance": cd,
        "flow_distance": fd,
        "log_colour": None,
        "log_flow": None,
        "log_fused": fused,
        "log_fixed": fixed,
        "w_colour": kw.get("w_colour", 0.8),
        "w_flow": kw.get("w_flow", 0.2),
        "lost": kw.get("lost", False),
    }


TRACES = [
    {
        "light_classes": ["good", "good"],
        "rebuilding": [False, False],
        "scan": True,
        "targets": [_target(1, 0.1, 0.05, -1.0, -1.5), _target(2, 0.2, 0.06, -2.0, -2.5)],
    },
    {
        "light_classes": ["good", "insufficient"],
        "rebuilding": [False, True],
        "scan": False,
        "targets": [
            _target(1, 0.5, 0.07, -1.2, -4.0, w_colour=0.3, w_flow=0.7),
            _target(2, 0.9, 0.08, -3.0, -9.0, lost=True),
        ],
    },
    {
        "light_classes": ["insufficient", "insufficient"],
        "rebuilding": [True, True],
        "scan": True,
        "targets": [_target(1, 0.7, None, -1.4, -6.0, w_colour=0.3, w_flow=0.7)],
    },
]


def write_trace(run: Path, traces: list[dict | None] = TRACES) -> None:
    lines = [json.dumps({"frame": i, "trace": t}) for i, t in enumerate(traces)]
    (run / "trace.jsonl").write_text("\n".join(lines) + "\n", encoding="utf-8")


@pytest.fixture
def traced_run(tmp_path: Path) -> Path:
    """A noisy oracle run on the tiny dataset with the hand-written trace."""
    ds = make_dataset(tmp_path / "ds")
    run = make_run(ds, tmp_path / "results" / "traced", noise_m=0.1, seed=2)
    write_trace(run)
    return run


@pytest.fixture
def drawn(monkeypatch: pytest.MonkeyPatch) -> list:
    """The figures plot_paper draws, kept instead of written (one Figure each)."""
    from matplotlib.figure import Figure

    figures: list[Figure] = []

    @contextlib.contextmanager
    def keep(path: Path, width_in: float, height_in: float, margins: object = None) -> Iterator:
        fig = Figure(figsize=(width_in, height_in))
        yield fig
        figures.append(fig)

    monkeypatch.setattr(pp, "svg_figure", keep)
    return figures


def _lines(ax) -> list[tuple[str, str, list[float]]]:
    """(colour, line style, y values without NaN) of each data line of ``ax``."""
    from matplotlib.colors import to_hex

    out = []
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=np.float64)
        if len(y) > 1 or line.get_marker() in ("None", "", None):
            out.append((to_hex(line.get_color()), line.get_linestyle(), y[np.isfinite(y)].tolist()))
    return out


def test_traces_are_read_into_tables(traced_run: Path) -> None:
    tr = load_traces(load_run(traced_run), 3)
    assert tr is not None and tr.n_frames == 3
    assert tr.light_classes.tolist() == [
        ["good", "good"],
        ["good", "insufficient"],
        ["insufficient", "insufficient"],
    ]
    assert tr.bad_light_share().tolist() == [0.0, 0.5, 1.0]
    assert tr.rebuilding.tolist() == [[False, False], [False, True], [True, True]]
    assert tr.scan.tolist() == [1.0, 0.0, 1.0]
    t = tr.targets
    assert t[["frame", "id"]].values.tolist() == [[0, 1], [0, 2], [1, 1], [1, 2], [2, 1]]
    assert t["colour_distance"].tolist() == [0.1, 0.2, 0.5, 0.9, 0.7]
    assert math.isnan(t["flow_distance"].iloc[4]) and t["lost"].tolist()[3]


def test_a_run_without_a_trace_file_has_no_traces(traced_run: Path) -> None:
    (traced_run / "trace.jsonl").unlink()
    assert load_traces(load_run(traced_run)) is None


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("{oops", r"line 2: not valid JSON"),
        ('{"frame": -1, "trace": null}', r"line 2: field frame"),
        ('{"frame": 1, "trace": {"scan": 1}}', r"line 2: field scan"),
        ('{"frame": 1, "trace": {"rebuilding": [1, 0]}}', r"line 2: field rebuilding"),
        (
            '{"frame": 1, "trace": {"targets": [{"id": 1, "flow_distance": "x"}]}}',
            r"line 2: field targets\[0\]\.flow_distance",
        ),
    ],
)
def test_malformed_traces_are_named(traced_run: Path, line: str, message: str) -> None:
    good = json.dumps({"frame": 0, "trace": None})
    (traced_run / "trace.jsonl").write_text(f"{good}\n{line}\n", encoding="utf-8")
    with pytest.raises(UserInputError, match=rf"trace\.jsonl: {message}"):
        load_traces(load_run(traced_run))


def test_value_runs_and_occlusion_share_by_hand(traced_run: Path) -> None:
    assert pp.value_runs(np.array([0, 0.5, 0.5, np.nan, 1, 0, 1])) == [
        (1, 2, 0.5),
        (4, 1, 1.0),
        (6, 1, 1.0),
    ]
    scene = load_scene(load_run(traced_run).dataset)
    assert pp.occluded_share(scene, 2).tolist() == [0.0, 0.5, 0.0]  # cam1 of 2 at frame 1
    assert pp.occluded_share(scene, 1).tolist() == [0.0, 0.0, 0.0]
    assert pp.dataset_bad_share(scene).tolist() == [0.0, 0.0, 1.0]


def test_fusion_means_split_good_and_bad_light(traced_run: Path) -> None:
    tr = load_traces(load_run(traced_run), 3)
    means = pp.fusion_means(tr, tr.bad_light_share())
    # good: frame 0 (targets 1, 2); bad: frames 1 and 2 (target 2 is lost at frame 1)
    assert means["colour_distance"] == pytest.approx((0.15, 0.6))
    assert means["flow_distance"] == pytest.approx((0.055, 0.07))
    assert means["log_fused"] == pytest.approx((-1.5, -1.3))
    assert means["log_fixed"] == pytest.approx((-2.0, -5.0))
    assert pp.fusion_means(tr, None) == {}


def test_fig13_draws_the_trace_series(traced_run: Path, drawn: list) -> None:
    run = load_run(traced_run)
    scene = load_scene(run.dataset)
    tracks = analyse_run(run, scene)
    tr = load_traces(run, 3)
    pp.fusion_figure(tr, scene.fps, scene.target_ids, tracks.owner, tr.bad_light_share(), Path("x"))
    colour, flow, likelihood, weights = drawn[0].axes[:4]
    blue, orange = "#1f77b4", "#ff7f0e"  # targets 1 and 2, which the oracle keeps as ids 1, 2
    assert (blue, "-", [0.1, 0.5, 0.7]) in _lines(colour)
    assert (orange, "-", [0.2]) in _lines(colour)  # lost at frame 1, gone at frame 2
    assert (blue, "-", [0.05, 0.07]) in _lines(flow)
    assert (blue, "-", [-1.0, -1.2, -1.4]) in _lines(likelihood)
    assert (blue, "--", [-1.5, -4.0, -6.0]) in _lines(likelihood)
    assert (blue, "-", [0.8, 0.3, 0.3]) in _lines(weights)
    assert (blue, "--", [0.2, 0.7, 0.7]) in _lines(weights)
    shaded = [p for p in colour.patches if p.get_alpha()]
    assert len(shaded) == 2  # frame 1 (half the cameras) and frame 2 (all), darker
    assert shaded[0].get_alpha() < shaded[1].get_alpha()


def test_fig12_draws_the_errors_and_the_occlusion(traced_run: Path, drawn: list) -> None:
    run = load_run(traced_run)
    scene = load_scene(run.dataset)
    tracks = analyse_run(run, scene)
    pp.error_figure(scene, tracks, None, Path("x"))
    ax1, ax2 = drawn[0].axes[:2]
    p = tracks.paired[tracks.paired["target_id"] == 2]
    ex = (p["px"] - p["x"]).tolist()
    assert any(c == "#c0392b" and y == pytest.approx(ex) for c, _, y in _lines(ax2))
    occluded = [p for p in ax2.patches if p.get_alpha()]
    assert len(occluded) == 1 and not [p for p in ax1.patches if p.get_alpha()]
    assert ax2.get_title(loc="left").startswith("target 2: mean |e| ")


def test_fig14_marks_the_rebuilds_and_the_light_change(traced_run: Path, drawn: list) -> None:
    run = load_run(traced_run)
    scene = load_scene(run.dataset)
    tracks = analyse_run(run, scene)
    pp.light_change_figure(scene, tracks, load_traces(run, 3), Path("x"))
    lanes, x_ax = drawn[0].axes[:2]
    labels = [t.get_text() for t in lanes.get_yticklabels()]
    assert labels == ["cam0", "cam1", "scan"]
    rebuild = [p for p in x_ax.patches if p.get_alpha()]  # any camera rebuilding: frames 1-2
    assert len(rebuild) == 1
    assert rebuild[0].get_x() == pytest.approx(0.1) and rebuild[0].get_width() == pytest.approx(0.2)
    assert [ln.get_xdata()[0] for ln in x_ax.get_lines()[:1]] == [pytest.approx(0.2)]


def test_run_page_carries_the_figures_and_is_deterministic(
    traced_run: Path, tmp_path: Path
) -> None:
    index = build_site([traced_run.parent], tmp_path / "site")
    page = next((index.parent / "runs").iterdir())
    html = (page / "index.html").read_text(encoding="utf-8")
    for n in (12, 13, 14):
        assert (page / f"fig{n}.svg").is_file() and f'id="fig{n}"' in html
    assert (
        "Means over tracked targets, good light / bad light: colour distance (Eq. 5) 0.15 / 0.6"
        in html
    )
    again = build_site([traced_run.parent], tmp_path / "again")
    for n in (12, 13, 14):
        a = (page / f"fig{n}.svg").read_bytes()
        assert a == (again.parent / "runs" / page.name / f"fig{n}.svg").read_bytes()


def test_a_run_without_traces_still_reports(traced_run: Path, tmp_path: Path) -> None:
    (traced_run / "trace.jsonl").unlink()
    index = build_site([traced_run.parent], tmp_path / "site")
    page = next((index.parent / "runs").iterdir())
    html = (page / "index.html").read_text(encoding="utf-8")
    assert "Fig. 13 is left out: the run has no trace.jsonl" in html
    assert "Fig. 14 has no background rebuilds marked" in html
    assert (page / "fig12.svg").is_file() and (page / "fig14.svg").is_file()
    assert not (page / "fig13.svg").exists()


def test_paper_figures_command(
    traced_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["paper-figures", str(traced_run), "-o", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out.split()
    assert out == [str(tmp_path / "a" / f"fig{n}.svg") for n in (12, 13, 14)]
    assert main(["paper-figures", str(traced_run), "-o", str(tmp_path / "b")]) == 0
    for n in (12, 13, 14):
        name = f"fig{n}.svg"
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    (traced_run / "results.json").unlink()
    assert main(["paper-figures", str(traced_run), "-o", str(tmp_path / "c")]) == 2
    assert "no results.json" in capsys.readouterr().err
