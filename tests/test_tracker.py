"""Tracker interface, plug-in registry and the conformance kit."""

from __future__ import annotations

import random
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest
from tiny_dataset import write_dataset

import mhbench.registry as registry
from mhbench.cli import main
from mhbench.errors import UserInputError
from mhbench.testing import check_tracker, empty_scene
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker


class BrightBlobTracker(Tracker):
    """Test double: one target where bright pixels of the first camera look at the floor."""

    name = "bright-blob"

    def __init__(self, threshold: int = 128, height_m: float = 1.7) -> None:
        self.threshold = threshold
        self.height_m = height_m

    def reset(self, scene: SceneInfo) -> None:
        self.camera_ = scene.cameras[0]

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        image = frame.images[self.camera_.name]
        ys, xs = np.nonzero(image.max(axis=2) >= self.threshold)
        if len(xs) == 0:
            return []
        cam = self.camera_
        ray = np.linalg.inv(cam.K) @ np.array([xs.mean(), ys.mean(), 1.0])
        direction = cam.R.T @ ray
        s = -cam.center[2] / direction[2]  # where the ray meets the floor
        foot = cam.center + s * direction
        return [TrackedTarget(0, float(foot[0]), float(foot[1]), self.height_m / 2)]


def _frames_with_a_blob() -> tuple[SceneInfo, list[MultiViewFrame]]:
    scene, frames = empty_scene()
    out = []
    for f in frames:
        images = {k: v.copy() for k, v in f.images.items()}
        images["cam0"][20:26, 10 + 3 * f.index : 16 + 3 * f.index] = 255
        out.append(MultiViewFrame(f.index, f.time, images))
    return scene, out


def test_a_well_behaved_tracker_passes_the_kit() -> None:
    scene, frames = _frames_with_a_blob()
    check_tracker(lambda: BrightBlobTracker(threshold=200), scene, frames)
    tracker = BrightBlobTracker()
    tracker.reset(scene)
    (target,) = tracker.step(frames[0])
    assert abs(target.z - 0.85) < 1e-12


def test_params_round_trip_and_are_checked() -> None:
    t = BrightBlobTracker(threshold=50)
    assert t.get_params() == {"threshold": 50, "height_m": 1.7}
    assert BrightBlobTracker.default_params() == {"threshold": 128, "height_m": 1.7}
    assert t.set_params(height_m=1.9).get_params()["height_m"] == 1.9
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['speed'\]"):
        t.set_params(speed=2)


class _SeesGhosts(BrightBlobTracker):
    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        return [TrackedTarget(1, 0.0, 0.0, 0.9)]


class _Unseeded(BrightBlobTracker):
    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        out = super().step(frame)
        return [TrackedTarget(t.target_id, t.x + random.random(), t.y, t.z) for t in out]


_instances = [0]


class _GlobalCounter(BrightBlobTracker):
    """Ids from a counter shared by all instances: each tracker numbers differently."""

    def reset(self, scene: SceneInfo) -> None:
        super().reset(scene)
        if not hasattr(self, "base_"):
            _instances[0] += 1
            self.base_ = _instances[0]

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        return [TrackedTarget(self.base_, t.x, t.y, t.z) for t in super().step(frame)]


class _ForgetsParams(BrightBlobTracker):
    def __init__(self, threshold: int = 128, height_m: float = 1.7) -> None:
        super().__init__(threshold * 2, height_m)


class _FloatIds(BrightBlobTracker):
    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        return [TrackedTarget(0.0, t.x, t.y, t.z) for t in super().step(frame)]  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (_SeesGhosts, "empty frames must give []"),
        (_Unseeded, "a second reset() did not reproduce the first run"),
        (_GlobalCounter, "two trackers with the same parameters gave different outputs"),
        (_ForgetsParams, "get_params() does not round-trip"),
        (_FloatIds, "is not an int"),
    ],
)
def test_the_kit_catches_broken_trackers(cls: type[Tracker], message: str) -> None:
    scene, frames = _frames_with_a_blob()
    with pytest.raises(AssertionError) as info:
        check_tracker(lambda: cls(threshold=100), scene, frames)
    assert message in str(info.value) and cls.__name__ in str(info.value)


def _fake_entry_points(monkeypatch: pytest.MonkeyPatch) -> None:
    eps = [
        EntryPoint("bright-blob", "test_tracker:BrightBlobTracker", registry.ENTRY_POINT_GROUP),
        EntryPoint("broken", "no_such_module_anywhere:Tracker", registry.ENTRY_POINT_GROUP),
        EntryPoint("not-a-tracker", "json:loads", registry.ENTRY_POINT_GROUP),
    ]
    monkeypatch.setattr(
        registry, "entry_points", lambda group: [e for e in eps if e.group == group]
    )


def test_registry_isolates_broken_plugins(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake_entry_points(monkeypatch)
    entries = registry.tracker_entries()
    assert list(entries) == ["bright-blob", "broken", "not-a-tracker"]
    assert entries["bright-blob"].cls is BrightBlobTracker
    assert "cannot import: ModuleNotFoundError" in entries["broken"].error
    assert "not a subclass" in entries["not-a-tracker"].error
    tracker = registry.load_tracker("bright-blob", threshold=9)
    assert tracker.get_params() == {"threshold": 9, "height_m": 1.7}
    with pytest.raises(
        UserInputError, match="no tracker named 'nope'; registered trackers: bright-blob"
    ):
        registry.load_tracker("nope")
    with pytest.raises(
        UserInputError, match=r"tracker 'broken' \(no_such_module_anywhere:Tracker\) cannot import"
    ):
        registry.load_tracker("broken")
    with pytest.raises(UserInputError, match="unknown parameter"):
        registry.load_tracker("bright-blob", speed=1)


def test_trackers_command_lists_plugins(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_entry_points(monkeypatch)
    assert main(["trackers"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "bright-blob  test_tracker:BrightBlobTracker  (threshold=128, height_m=1.7)"
    assert out[1].startswith("broken  BROKEN (no_such_module_anywhere:Tracker): cannot import")
    assert out[2].startswith("not-a-tracker  BROKEN (json:loads): is not a subclass")


def test_scene_info_from_a_dataset(tmp_path: Path) -> None:
    write_dataset(tmp_path / "ds")
    scene = SceneInfo.from_dataset(tmp_path / "ds")
    assert [c.name for c in scene.cameras] == ["cam0", "cam1"]
    assert scene.fps == 10.0 and scene.protocol == "initial"
    assert sorted(scene.backgrounds["cam0"]) == ["on"]  # frame 0's light only
    every = SceneInfo.from_dataset(tmp_path / "ds", "all-plates")
    assert sorted(every.backgrounds["cam0"]) == ["off", "on"]
    assert every.backgrounds["cam1"]["off"].shape == (24, 32, 3)
    assert every.protocol == "all-plates" and every.trajectories is None
