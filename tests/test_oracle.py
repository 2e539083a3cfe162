"""The ``oracle`` baseline: ground truth with controlled errors, through the real registry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from tiny_dataset import write_dataset

from mhbench.dataset import Dataset
from mhbench.registry import load_tracker, tracker_entries
from mhbench.testing import check_tracker
from mhbench.tracker import SceneInfo
from mhbench.trackers.oracle import OracleTracker


@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    write_dataset(tmp_path / "ds")
    return tmp_path / "ds"


def _run(tracker: OracleTracker, root: Path) -> list[list]:
    ds = Dataset.open(root)
    tracker.reset(SceneInfo.from_dataset(root, "oracle"))
    return [tracker.step(f) for f in ds.multiview_frames()]


def test_oracle_is_registered_like_any_plugin() -> None:
    entry = tracker_entries()["oracle"]
    assert entry.cls is OracleTracker and entry.error is None
    assert load_tracker("oracle", noise_m=0.1).get_params()["noise_m"] == 0.1


def test_oracle_passes_the_conformance_kit(dataset: Path) -> None:
    ds = Dataset.open(dataset)
    scene = SceneInfo.from_dataset(dataset, "oracle")
    frames = list(ds.multiview_frames())
    check_tracker(
        lambda: OracleTracker(noise_m=0.05, dropout=0.2, swap_rate=0.3, seed=4), scene, frames
    )


def test_without_errors_it_is_the_ground_truth(dataset: Path) -> None:
    traj = Dataset.open(dataset).trajectories()
    out = _run(OracleTracker(), dataset)
    got = sorted((f, t.target_id, t.x, t.y, t.z) for f, frame in enumerate(out) for t in frame)
    want = sorted(map(tuple, traj[["frame", "target_id", "x", "y", "z"]].itertuples(index=False)))
    assert got == want


def test_each_error_kind_does_what_it_says(dataset: Path) -> None:
    traj = Dataset.open(dataset).trajectories()
    truth = {(r.frame, r.target_id): (r.x, r.y, r.z) for r in traj.itertuples()}
    noisy = _run(OracleTracker(noise_m=0.1, seed=1), dataset)
    errors = [
        np.subtract((t.x, t.y, t.z), truth[(f, t.target_id)])
        for f, fr in enumerate(noisy)
        for t in fr
    ]
    assert len(errors) == len(truth) and 0 < np.abs(errors).max() < 0.6
    gone = _run(OracleTracker(dropout=1.0), dataset)
    assert all(frame == [] for frame in gone)
    swapped = _run(OracleTracker(swap_rate=1.0, seed=2), dataset)
    first = {t.target_id: (t.x, t.y) for t in swapped[0]}
    assert first[1] == truth[(0, 2)][:2] and first[2] == truth[(0, 1)][:2]  # ids exchanged
    with pytest.raises(ValueError, match="dropout, swap_rate in"):
        OracleTracker(dropout=1.5).reset(SceneInfo.from_dataset(dataset, "oracle"))
