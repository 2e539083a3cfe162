"""End to end: both presets of the reference tracker on a tiny real render.

`smoke`'s two people crossing, two seconds, seen by the lab's four corner cameras
at 160x120 (30 frames), rendered with Cycles, then `mhbench eval` with each preset.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_occupancy_kalman import E2E_SCENARIO

pytestmark = pytest.mark.e2e

SCENARIO = E2E_SCENARIO.replace("name: okal-e2e", "name: ref-e2e\nduration_s: 2.0")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("bpy")
    from mhbench.cli import main

    folder = tmp_path_factory.mktemp("ref-e2e")
    (folder / "ref-e2e.yaml").write_text(SCENARIO, encoding="utf-8")
    assert main(["generate", str(folder / "ref-e2e.yaml"), "-o", str(folder / "data")]) == 0
    return folder / "data" / "ref-e2e"


def _eval(dataset: Path, out: Path, *params: str) -> tuple[dict, pd.DataFrame]:
    from mhbench.cli import main

    args = [a for p in params for a in ("--param", p)]
    assert (
        main(["eval", str(dataset), "--tracker", "reference", *args, "--no-report", "-o", str(out)])
        == 0
    )
    run = out / dataset.name
    return json.loads((run / "run.json").read_text()), pd.read_csv(run / "summary.csv")


def _birth_errors(dataset: Path, run: Path) -> list[float]:
    """Floor distance, m, of each first prediction of an id to the nearest person then."""
    truth = pd.read_csv(dataset / "ground_truth" / "trajectories.csv")
    pred = pd.read_csv(run / "predictions.csv")
    out = []
    for _, first in pred.groupby("target_id").head(1).iterrows():
        now = truth[truth["frame"] == first["frame"]]
        out.append(float(np.hypot(now["x"] - first["x"], now["y"] - first["y"]).min()))
    return out


@pytest.mark.parametrize(
    ("preset", "min_mota"),
    # measured 0.633 (the filters leave their people once they stand still; new ids
    # are born on them) and 0.900 (0.933 without the person verifier: at 160x120 one
    # person is born two frames later)
    [("paper", 0.5), ("extended", 0.85)],
)
def test_both_presets_track_the_two_people(dataset: Path, tmp_path: Path, preset, min_mota) -> None:
    facts, summary = _eval(dataset, tmp_path, f"preset={preset}")
    assert facts["params"]["preset"] == preset
    assert float(summary["MOTA"][0]) >= min_mota
    errors = _birth_errors(dataset, tmp_path / dataset.name)
    assert errors and max(errors) < 0.25, errors  # every id is born on a person


def test_the_paper_preset_is_the_paper_filter(dataset: Path, tmp_path: Path) -> None:
    """The paper's filter has no detection term: switching it on changes the tracks, and
    the paper preset with it equals neither preset (explicit parameters win)."""
    runs = {}
    for name, params in {
        "paper": ["preset=paper"],
        "paper+detection": ["preset=paper", "tracks__detection_sigma_m=0.2"],
        "extended": [],
    }.items():
        _eval(dataset, tmp_path / name, *params)
        runs[name] = (tmp_path / name / dataset.name / "predictions.csv").read_bytes()
    assert len(set(runs.values())) == 3
