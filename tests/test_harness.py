"""The harness: every frame in order, each step timed, predictions and run facts written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from slow_trackers import Dying, Hanging, Profiled, Raising, Traced
from tiny_dataset import N_FRAMES, write_dataset

from mhbench.dataset import Dataset, read_predictions
from mhbench.harness import RunResult, TrackerFailed, run_tracker, run_tracker_isolated
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker
from mhbench.trackers.oracle import OracleTracker


class _Recorder(Tracker):
    name = "recorder"

    def __init__(self, fail_at: int = -1) -> None:
        self.fail_at = fail_at

    def reset(self, scene: SceneInfo) -> None:
        self.seen_: list[tuple[int, tuple[str, ...]]] = []

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        if frame.index == self.fail_at:
            raise RuntimeError("tracker exploded")
        self.seen_.append((frame.index, frame.camera_names))
        return [TrackedTarget(3, 0.5, 0.25, 0.9, confidence=0.7)]


def test_oracle_run_reproduces_the_ground_truth(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    result = run_tracker(OracleTracker(), tmp_path / "ds", tmp_path / "run", protocol="oracle")
    pred = read_predictions(tmp_path / "run" / "predictions.csv")
    traj = Dataset.open(tmp_path / "ds").trajectories()
    assert pred[["frame", "target_id", "x", "y", "z"]].equals(
        traj[["frame", "target_id", "x", "y", "z"]]
    )
    assert "confidence" not in pred.columns
    assert result.n_frames == N_FRAMES and len(result.step_seconds) == N_FRAMES
    facts = json.loads((tmp_path / "run" / "run.json").read_text())
    assert facts["tracker"] == "oracle" and facts["params"]["noise_m"] == 0.0
    assert facts["protocol"] == "oracle" and facts["suite"] is None
    assert len(facts["manifest_sha256"]) == 64 and facts["frames_per_second"] > 0
    assert facts["real_time_factor"] == pytest.approx(facts["frames_per_second"] / 10.0)


def test_every_frame_in_order_with_every_camera(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    tracker = _Recorder()
    run_tracker(tracker, tmp_path / "ds", tmp_path / "run")
    assert tracker.seen_ == [(i, ("cam0", "cam1")) for i in range(N_FRAMES)]
    pred = read_predictions(tmp_path / "run" / "predictions.csv")
    assert pred["confidence"].tolist() == [0.7] * N_FRAMES


def test_a_failing_tracker_leaves_no_predictions(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    with pytest.raises(TrackerFailed, match=r"RuntimeError: tracker exploded \(at frame 1\)"):
        run_tracker(_Recorder(fail_at=1), tmp_path / "ds", tmp_path / "run")
    assert not (tmp_path / "run" / "predictions.csv").exists()


def test_isolated_run_equals_the_in_process_run(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    here = run_tracker(
        OracleTracker(noise_m=0.1, seed=3), tmp_path / "ds", tmp_path / "a", protocol="oracle"
    )
    there = run_tracker_isolated(
        OracleTracker(noise_m=0.1, seed=3),
        tmp_path / "ds",
        tmp_path / "b",
        timeout_s=120,
        protocol="oracle",
        suite="dev",
    )
    assert there.protocol == "oracle" and there.suite == "dev"
    assert there.n_frames == here.n_frames and there.params == here.params
    a = (tmp_path / "a" / "predictions.csv").read_bytes()
    assert a == (tmp_path / "b" / "predictions.csv").read_bytes()


def test_a_hanging_tracker_is_killed_at_its_timeout(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "predictions.csv").write_text("stale")
    with pytest.raises(TrackerFailed, match=r"'hanging' timed out after 3 s"):
        run_tracker_isolated(Hanging(), tmp_path / "ds", tmp_path / "run", timeout_s=3)
    assert not (tmp_path / "run" / "predictions.csv").exists()


def test_a_killed_tracker_process_is_reported(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    with pytest.raises(TrackerFailed, match="'dying' process was killed by SIGKILL"):
        run_tracker_isolated(Dying(), tmp_path / "ds", tmp_path / "run", timeout_s=120)


def test_a_raising_tracker_in_a_child_names_the_frame(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    with pytest.raises(TrackerFailed, match=r"ValueError: bad frame \(at frame 1\)"):
        run_tracker_isolated(Raising(), tmp_path / "ds", tmp_path / "run", timeout_s=120)
    assert not (tmp_path / "run" / "predictions.csv").exists()


def test_module_seconds_are_collected_per_frame(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    result = run_tracker(Profiled(), tmp_path / "ds", tmp_path / "run")
    assert result.module_seconds["detect"] == (0.5, 1.5, 2.5)
    nan, fuse = result.module_seconds["fuse"][0], result.module_seconds["fuse"][1:]
    assert nan != nan and fuse == (0.25, 0.25)
    again = RunResult.from_json(tmp_path / "run" / "run.json")
    assert again.module_seconds["detect"] == (0.5, 1.5, 2.5)
    assert again.step_seconds == result.step_seconds


TRACED_LINES = [
    '{"frame":0,"trace":null}',
    '{"frame":1,"trace":{"rebuilding":[true,false],"scan":false,'
    '"targets":[{"colour_distance":0.5,"id":4,"log_flow":null}]}}',
    '{"frame":2,"trace":{"rebuilding":[true,false],"scan":true,'
    '"targets":[{"colour_distance":0.5,"id":4,"log_flow":null}]}}',
]


def test_frame_traces_are_written_a_line_per_frame(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    run_tracker(Traced(), tmp_path / "ds", tmp_path / "run")
    text = (tmp_path / "run" / "trace.jsonl").read_text()
    assert text.splitlines() == TRACED_LINES and text.endswith("}\n")
    assert [json.loads(line)["frame"] for line in text.splitlines()] == [0, 1, 2]


def test_frame_traces_come_back_from_the_child_process(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    run_tracker(Traced(), tmp_path / "ds", tmp_path / "a")
    run_tracker_isolated(Traced(), tmp_path / "ds", tmp_path / "b", timeout_s=120)
    a = (tmp_path / "a" / "trace.jsonl").read_bytes()
    assert a == (tmp_path / "b" / "trace.jsonl").read_bytes()


def test_a_run_without_traces_writes_none_and_removes_an_old_one(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    run_tracker(Traced(), tmp_path / "ds", tmp_path / "run")
    run_tracker(_Recorder(), tmp_path / "ds", tmp_path / "run")
    assert not (tmp_path / "run" / "trace.jsonl").exists()
    assert (tmp_path / "run" / "predictions.csv").is_file()


def test_a_trace_that_is_not_a_dict_fails_the_run(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    with pytest.raises(TrackerFailed, match=r"frame_trace_ to a list.*\(at frame 1\)"):
        run_tracker(Traced(bad=True), tmp_path / "ds", tmp_path / "run")
    assert not (tmp_path / "run" / "trace.jsonl").exists()
