"""Suites: what they hold, and a leaderboard that ranks only what may be compared."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mhbench.errors import UserInputError
from mhbench.suite import (
    SUITES,
    configuration_label,
    get_suite,
    leaderboard_tables,
    write_leaderboard,
)

SCENARIOS = [f"lab-s{1000 + i}" for i in range(8)]


def _suite_json(
    out: Path, label: str, mota: list[float], protocol: str = "initial", failed: int = 0
) -> None:
    rows = [
        {"scenario": s, "status": "ok", "MOTA": m, "IDF1": m, "HOTA": m, "IDSW": 1.0, "fps": 20.0}
        for s, m in zip(SCENARIOS, mota, strict=True)
    ]
    for r in rows[len(rows) - failed :]:
        r.update(status="failed", error="boom")
    facts = {
        "suite": "test",
        "label": label,
        "tracker": label.split("[")[0],
        "params": {},
        "protocol": protocol,
        "quick": True,
        "rows": rows,
        "failed": [f"{r['scenario']}: boom" for r in rows if r["status"] == "failed"],
    }
    folder = out / "runs" / label
    folder.mkdir(parents=True)
    (folder / "suite.json").write_text(json.dumps(facts))


BASE = [0.90, 0.72, 0.85, 0.60, 0.95, 0.80, 0.70, 0.88]


def test_suites() -> None:
    assert list(SUITES) == ["dev", "test", "robots"]
    dev, test, robots = get_suite("dev"), get_suite("test"), get_suite("robots")
    assert {s.name for s in dev.scenarios}.isdisjoint(s.name for s in test.scenarios)
    assert {s.name for s in dev.scenarios}.isdisjoint(s.name for s in robots.scenarios)
    assert "paper-five-targets" in {s.name for s in dev.scenarios}
    assert all(s.family == "lab" and s.seed >= 1000 for s in test.scenarios)
    with pytest.raises(UserInputError, match="no suite named 'tst'; suites: dev, test, robots"):
        get_suite("tst")


def test_each_scenario_names_its_dataset_like_itself() -> None:
    """run_suite writes a scenario's run into runs/<configuration>/<dataset name>, and a
    dataset is named by its scenario file: the two names must agree."""
    import yaml

    families: set[str] = set()
    for sc in (s for suite in SUITES.values() for s in suite.scenarios):
        if sc.family in families:
            continue  # every built-in, one draw per family (a draw takes 0.2 s)
        if sc.family is not None:
            families.add(sc.family)
        assert yaml.safe_load(sc.text())["name"] == sc.name


def test_configuration_label() -> None:
    assert configuration_label("reference", {}) == "reference"
    label = configuration_label(
        "reference", {"occlusion__region": "off", "tracks__detection_sigma_m": 0}
    )
    assert label == "reference[occlusion__region=off,tracks__detection_sigma_m=0]"


def test_leaderboard_ranks_with_intervals_and_marks_ties(tmp_path: Path) -> None:
    _suite_json(tmp_path, "good", [m + 0.05 for m in BASE])  # better on every scenario
    _suite_json(tmp_path, "base", BASE)
    noise = [0.02, -0.03, 0.01, -0.01, 0.03, -0.02, 0.0, -0.01]
    _suite_json(tmp_path, "noisy", [m + n for m, n in zip(BASE, noise, strict=True)])
    [(key, table)] = leaderboard_tables(tmp_path)
    assert key == ("test", "initial", True)
    assert table["configuration"].tolist() == ["good", "base", "noisy"]  # noisy: 0.00125 lower
    assert table["rank"].tolist() == [1, 2, 2]  # base and noisy cannot be told apart
    assert table["tie_with_next"].tolist() == [False, True, False]
    good = table.iloc[0]
    assert good["MOTA"] == pytest.approx(sum(BASE) / 8 + 0.05)
    assert good["MOTA_low"] < good["MOTA"] < good["MOTA_high"]
    assert good["vs_next"] == pytest.approx(0.05)
    md = write_leaderboard(tmp_path).read_text()
    assert "## suite test, protocol initial, quick renders" in md
    assert "| 2 | `noisy` | 8 |" in md and "| 2 | `base` | 8 |" in md and " tie |" in md
    assert (tmp_path / "leaderboard.csv").is_file() and (tmp_path / "leaderboard.json").is_file()


def test_protocols_are_never_ranked_together(tmp_path: Path) -> None:
    _suite_json(tmp_path, "base", BASE)
    _suite_json(tmp_path, "plates", [m + 0.1 for m in BASE], protocol="all-plates")
    tables = leaderboard_tables(tmp_path)
    assert [k for k, _ in tables] == [("test", "all-plates", True), ("test", "initial", True)]
    assert [t["configuration"].tolist() for _, t in tables] == [["plates"], ["base"]]
    md = write_leaderboard(tmp_path).read_text()
    assert md.index("protocol all-plates") < md.index("protocol initial")


def test_failed_scenarios_are_counted_and_left_out(tmp_path: Path) -> None:
    _suite_json(tmp_path, "base", BASE, failed=2)
    [(_, table)] = leaderboard_tables(tmp_path)
    assert table.iloc[0]["scenarios"] == 6 and table.iloc[0]["failed"] == 2
    assert table.iloc[0]["MOTA"] == pytest.approx(sum(BASE[:6]) / 6)
    assert "| 6 (2 failed) |" in write_leaderboard(tmp_path).read_text()


def test_rank_by_must_be_a_leaderboard_metric(tmp_path: Path) -> None:
    _suite_json(tmp_path, "base", BASE)
    with pytest.raises(UserInputError, match="--rank-by 'MOTP'"):
        leaderboard_tables(tmp_path, "MOTP")
    [(_, table)] = leaderboard_tables(tmp_path, "IDSW")
    assert table.iloc[0]["IDSW"] == 1.0


def test_bad_configuration_is_refused_before_any_rendering(tmp_path: Path) -> None:
    from mhbench.suite import run_suite

    suite = get_suite("test")
    with pytest.raises(UserInputError, match="no tracker named 'nope'"):
        run_suite(suite, tmp_path, tracker="nope")
    with pytest.raises(UserInputError, match="unknown parameter"):
        run_suite(suite, tmp_path, tracker="reference", params={"sigma": 1})
    with pytest.raises(UserInputError, match="only the built-in oracle"):
        run_suite(suite, tmp_path, tracker="reference", protocol="oracle")
    with pytest.raises(UserInputError, match="exactly one"):
        run_suite(suite, tmp_path)
    assert not any(tmp_path.iterdir())  # nothing rendered, nothing written
