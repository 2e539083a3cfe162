"""The robustness-curve page from real renders: a sweep of the built-in smoke scenario
(160x120, 3 frames, Workbench) over 3 light powers x 3 seeds, evaluated through the CLI
(two runs at once); every point of the page is the mean of the runs' results.json.

About 35 s on a two-core machine: 12 s to render the 9 variants, the rest to evaluate them
and to report (9 run pages). Several trackers' lines: tests/test_reports_curves.py.
"""

from __future__ import annotations

import json
from contextlib import ExitStack
from pathlib import Path

import numpy as np
import pytest

from mhbench.cli import main
from mhbench.metrics.bootstrap import mean_interval
from mhbench.reports.curves import find_sweeps, sweep_curves
from mhbench.reports.runs import load_runs
from mhbench.reports.site import _entries

pytestmark = pytest.mark.e2e
pytest.importorskip("bpy")

SWEEP = """extends: smoke
name: lightsweep
duration_s: 0.2
sweep:
  grid:
    "lights[*].power_w": [2, 20, 200]
  seeds: [0, 1, 2]
"""


def test_a_rendered_sweep_gets_its_curves_page(tmp_path: Path) -> None:
    (tmp_path / "sweep.yaml").write_text(SWEEP, encoding="utf-8")
    ds = tmp_path / "ds"
    assert (
        main(["generate", str(tmp_path / "sweep.yaml"), "-o", str(ds), "--engine", "workbench"])
        == 0
    )
    variants = sorted(ds.iterdir())
    assert len(variants) == 9
    out = tmp_path / "occupancy-kalman"
    args = ["eval", *map(str, variants), "-o", str(out), "--tracker", "occupancy-kalman"]
    assert main([*args, "--workers", "2", "--no-report"]) == 0
    site = tmp_path / "site"
    assert main(["report", str(out), "-o", str(site)]) == 0
    page = site / "curves" / "lightsweep" / "index.html"
    assert 'href="curves/lightsweep/index.html"' in (site / "index.html").read_text("utf-8")
    assert (page.parent / "curves.svg").is_file()
    html = page.read_text(encoding="utf-8")
    with ExitStack() as within:
        (sweep,) = find_sweeps(_entries(load_runs([out]), within))
        assert sweep.variables == ["lights[*].power_w"]
        curves = sweep_curves(sweep)
        assert [c.tracker for c in curves] == ["occupancy-kalman"]
        for c in curves:
            assert [p.x for p in c.points["MOTA"]] == [2.0, 20.0, 200.0]
            for p in c.points["MOTA"]:
                assert len(p.runs) == 3
                values = []
                for e in p.runs:
                    results = json.loads((e.run.folder / "results.json").read_text("utf-8"))
                    values.append(results["clear"]["mota"])
                assert p.interval.mean == pytest.approx(np.mean(values), abs=1e-12)
                assert p.interval.low == mean_interval(values).low
                assert f"{p.interval.mean:.3f}" in html
