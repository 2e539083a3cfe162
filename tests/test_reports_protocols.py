"""The report never ranks runs of different protocols together, and says each run's protocol."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
from test_reports import edit_json, make_dataset, make_run

from mhbench.reports import build_site, load_run, load_runs
from mhbench.reports.leaderboard import NOT_RECORDED, leaderboard_rows, protocol_groups


@pytest.fixture
def mixed(tmp_path: Path) -> Path:
    """Four oracle runs on one dataset, relabelled as made under four protocols (one none)."""
    ds = make_dataset(tmp_path / "ds")
    labels = {"a": "oracle", "b": "initial", "c": "all-plates", "d": None}
    for name, protocol in labels.items():
        out = make_run(ds, tmp_path / "results" / name, noise_m=0.1 * (ord(name) - 96), seed=1)
        for file in ("results.json", "run.json"):
            edit_json(out / file, protocol=protocol, suite="dev" if name == "b" else None)
        (out / "summary.csv").unlink()  # else its protocol column would still say oracle
    return tmp_path / "results"


def test_runs_read_protocol_and_suite_from_their_files(mixed: Path) -> None:
    b = load_run(mixed / "b")
    assert (b.protocol, b.suite) == ("initial", "dev")
    d = load_run(mixed / "d")
    assert (d.protocol, d.suite) == (None, None)
    edit_json(mixed / "d" / "run.json", protocol="all-plates")  # results.json names none
    assert load_run(mixed / "d").protocol == "all-plates"


def test_groups_follow_the_registry_and_keep_unknown_names_apart(mixed: Path) -> None:
    runs = load_runs([mixed])
    rows = leaderboard_rows([(r, "tiny", f"{r.folder.name}.html") for r in runs])
    groups = protocol_groups(rows)
    assert [g.name for g in groups] == ["initial", "all-plates", "oracle", NOT_RECORDED]
    assert [[r.href for r in g.rows] for g in groups] == [
        ["b.html"],
        ["c.html"],
        ["a.html"],
        ["d.html"],
    ]
    assert [g.prior_knowledge for g in groups] == [False, True, True, None]
    assert [g.anchor for g in groups] == [
        "protocol-initial",
        "protocol-all-plates",
        "protocol-oracle",
        "protocol-not-recorded",
    ]
    future = dataclasses.replace(rows[0], protocol="with-a-map", href="e.html")
    names = [g.name for g in protocol_groups([*rows, future])]
    assert names[-2:] == ["with-a-map", NOT_RECORDED]  # unknown names apart, before none


def test_the_index_has_one_table_per_protocol(mixed: Path, tmp_path: Path) -> None:
    html = build_site([mixed], tmp_path / "site").read_text(encoding="utf-8")
    tables = re.findall(r'<table id="leaderboard-(protocol-[a-z-]+)".*?</table>', html, re.S)
    assert tables == [
        "protocol-initial",
        "protocol-all-plates",
        "protocol-oracle",
        "protocol-not-recorded",
    ]
    for body, protocol in zip(
        re.findall(r'<table id="leaderboard-.*?</table>', html, re.S),
        ["initial", "all-plates", "oracle", NOT_RECORDED],
        strict=True,
    ):
        assert body.count("<tr data-scenario") == 1  # never two protocols in one ranking
        assert f'<td data-sort="{protocol}"><a href=' in body  # the protocol beside the scores
    assert html.count('<span class="badge">prior knowledge</span>') == 2


def test_run_and_compare_pages_say_protocol_and_suite(mixed: Path, tmp_path: Path) -> None:
    site = build_site([mixed], tmp_path / "site").parent
    pages = {p.parent.name: p.read_text(encoding="utf-8") for p in site.glob("runs/*/index.html")}
    initial = next(html for html in pages.values() if 'protocol-name">initial<' in html)
    assert 'suite <span class="suite-name">dev</span>' in initial
    assert '<th scope="row">protocol</th><td>initial: frames, calibration' in initial
    assert '<th scope="row">suite</th><td>dev</td>' in initial
    unknown = next(html for html in pages.values() if 'protocol-name">not recorded<' in html)
    assert "not recorded (a run made before protocols" in unknown
    assert 'suite <span class="suite-name">none (a single evaluation)</span>' in unknown
    index = (site / "index.html").read_text(encoding="utf-8")
    assert '<td data-sort="dev"><a href=' in index  # the suite beside every score
    compares = [p.read_text(encoding="utf-8") for p in site.glob("compare/*/index.html")]
    assert compares and all("it is not a ranking" in html for html in compares)
