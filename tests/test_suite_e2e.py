"""End to end: a one-scenario suite rendered for real, run twice from its cache."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from mhbench.suite import Suite, SuiteScenario, leaderboard_tables, run_suite

pytestmark = pytest.mark.e2e
pytest.importorskip("bpy")


def test_suite_generates_once_runs_and_ranks(tmp_path: Path) -> None:
    suite = Suite("tiny", "for tests", (SuiteScenario("smoke", builtin="smoke"),))
    lines: list[str] = []
    first = run_suite(suite, tmp_path, tracker="occupancy-kalman", echo=lines.append)
    assert first.generate_s > 0 and not first.failed
    assert lines[0] == "[1/1] smoke" and lines[1].startswith("  smoke: MOTA ")
    run = tmp_path / "runs" / "occupancy-kalman" / "smoke"
    results = json.loads((run / "results.json").read_text())
    assert (results["protocol"], results["suite"]) == ("initial", "tiny")
    row = pd.read_csv(run / "summary.csv").iloc[0]
    assert (row["protocol"], row["suite"]) == ("initial", "tiny")
    facts = json.loads((tmp_path / "runs" / "occupancy-kalman" / "suite.json").read_text())
    assert facts["means"]["MOTA"]["n"] == 1 and facts["rows"][0]["scenario"] == "smoke"

    second = run_suite(suite, tmp_path, tracker="oracle", protocol="oracle", echo=lines.append)
    assert second.generate_s == 0.0  # the cached, verified dataset is used as it is
    assert second.means()["MOTA"]["mean"] == 1.0  # the oracle without noise is the truth
    tables = leaderboard_tables(tmp_path)
    assert [k[1] for k, _ in tables] == ["initial", "oracle"]  # one table per protocol
    md = (tmp_path / "leaderboard.md").read_text()
    assert "## suite tiny, protocol oracle, full renders" in md

    from mhbench.reports import write_suite_report

    index = write_suite_report(tmp_path)
    [page] = (index.parent / "suite").glob("*/index.html")
    html = page.read_text()
    assert "Suite tiny, protocol oracle, full renders" in html and "protocol initial" in html
    assert html.count('href="../../runs/') == 2  # each heat-map cell opens its run's page
    assert "suite/" in index.read_text()
