"""Scenario families: every draw validates, the same seed gives the same bytes."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
import yaml

from mhbench.cli import main
from mhbench.errors import UserInputError
from mhbench.scenario import load_scenario
from mhbench.scenario.family import (
    _plausible_lens,
    draw_family,
    family_spread,
    family_yaml,
    spread_table,
)
from mhbench.suite import DEV_SEEDS, TEST_SEEDS

# The YAML of two draws, pinned: a change to the family (or to numpy's generator streams)
# changes every suite's scenarios and must be a deliberate, documented one.
PINNED = {
    0: "3786dfac426b7289d269d69a54d5c3c207d93150779b3786d3bbb862a342a841",
    1000: "6727a125c8642d6d4ba3335091158cc818149fd71c19a59fe3294a04df2e3c01",
}


def test_a_hundred_seeds_validate_across_both_ranges() -> None:
    seeds = [*range(0, 50), *range(1000, 1050)]
    humans, cameras = set(), set()
    for seed in seeds:
        text = family_yaml("lab", seed)
        loaded = load_scenario(Path(f"lab-s{seed}.yaml"), text=text).scenario
        assert loaded.name == f"lab-s{seed}"
        assert 3 <= len(loaded.cameras) <= 6 and 2 <= len(loaded.humans) <= 8
        humans.add(len(loaded.humans))
        cameras.add(len(loaded.cameras))
    assert humans == set(range(2, 9)) and cameras == {3, 4, 5, 6}  # the whole range is drawn


@pytest.mark.parametrize("seed", sorted(PINNED))
def test_same_seed_same_bytes(seed: int) -> None:
    first, second = family_yaml("lab", seed), family_yaml("lab", seed)
    assert first == second
    assert hashlib.sha256(first.encode()).hexdigest() == PINNED[seed]


def test_seeds_differ_and_draws_are_calibrated_looking() -> None:
    a, b = draw_family("lab", 1), draw_family("lab", 2)
    assert a != b
    for cam in a["cameras"] + b["cameras"]:
        k = cam["intrinsics"]
        assert k["fx"] != k["fy"]
        assert (k["cx"], k["cy"]) != ((640 - 1) / 2, (480 - 1) / 2)


def test_implausible_lens_is_refused() -> None:
    # the barrel lens that made Blender render a 2886x2166 pinhole for a 320x240 camera
    assert not _plausible_lens(-0.2303, 0.0149, (400 / 358.1))
    assert _plausible_lens(-0.1, 0.02, 1.0)


def test_unknown_family_and_bad_seed() -> None:
    with pytest.raises(UserInputError, match="no scenario family named 'nope'; families: lab"):
        draw_family("nope", 1)
    with pytest.raises(UserInputError, match="expected an int >= 0"):
        draw_family("lab", -1)


def test_suites_use_disjoint_seed_ranges() -> None:
    assert set(DEV_SEEDS).isdisjoint(TEST_SEEDS)
    assert max(DEV_SEEDS) < 1000 <= min(TEST_SEEDS)


def test_spread_table_counts_what_was_drawn() -> None:
    rows = family_spread("lab", range(0, 5))
    assert [r["seed"] for r in rows] == list(range(5))
    assert sum(r["humans"] for r in rows) == sum(
        len(draw_family("lab", s)["humans"]) for s in range(5)
    )
    table = spread_table(rows)
    assert table.startswith("| over 5 seeds (0-4) |") and "| cameras |" in table


def test_cli_prints_the_yaml_that_validates(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios", "family", "lab", "--seed", "7"]) == 0
    out = capsys.readouterr().out
    assert out == family_yaml("lab", 7)
    assert yaml.safe_load(out)["name"] == "lab-s7"
    assert main(["scenarios", "family", "nope"]) == 2
    assert "no scenario family named 'nope'" in capsys.readouterr().err
