"""Reference tracker end to end on a synthetic scene: a painted person walking past 3 cameras."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.errors import UserInputError
from mhbench.testing import check_tracker
from mhbench.tracker import MultiViewFrame, SceneInfo
from mhbench.trackers.reference.occlusion import box_vertices
from mhbench.trackers.reference.tracker import ReferenceTracker

W, H, FPS = 160, 120, 15.0
HEIGHT = 1.75


def cameras() -> tuple[Camera, ...]:
    K = np.array([[110.0, 0.0, (W - 1) / 2], [0.0, 110.0, (H - 1) / 2], [0.0, 0.0, 1.0]])
    spots = ((-3.0, -3.0, 2.5), (3.0, -3.0, 2.5), (3.0, 3.0, 2.5))
    return tuple(
        Camera.look_at(p, (0.0, 0.0, 0.9), K=K, width=W, height=H, name=f"cam{i}")
        for i, p in enumerate(spots)
    )


def paint(cam: Camera, img: np.ndarray, floor_xy: tuple[float, float]) -> None:
    """A person as two stacked boxes: blue trousers below, red shirt above (BGR)."""
    x, y = floor_xy
    for z0, z1, colour in ((0.0, 0.875, (180, 60, 20)), (0.875, HEIGHT, (30, 30, 210))):
        v = box_vertices([[x, y, (z0 + z1) / 2]], [0.4, 0.3, z1 - z0])[0]
        hull = cv2.convexHull(cam.project(v).astype(np.float32)).reshape(-1, 2)
        cv2.fillConvexPoly(img, np.round(hull).astype(np.int32), colour)


def walking_scene(n_frames: int = 24) -> tuple[SceneInfo, list[MultiViewFrame], np.ndarray]:
    """A person walking along x at 1 m/s; returns the scene, frames and true floor points."""
    cams = cameras()
    rng = np.random.default_rng(7)
    plate = np.full((H, W, 3), 120, dtype=np.uint8)
    truth = np.stack([-1.0 + np.arange(n_frames) / FPS, np.full(n_frames, 0.3)], axis=1)
    frames = []
    for i, xy in enumerate(truth):
        images = {}
        for cam in cams:
            img = plate.copy()
            paint(cam, img, tuple(xy))
            noise = rng.integers(-3, 4, img.shape)
            images[cam.name] = np.clip(img.astype(np.int16) + noise, 0, 255).astype(np.uint8)
        frames.append(MultiViewFrame(i, i / FPS, images))
    scene = SceneInfo(
        cameras=cams,
        fps=FPS,
        tracking_area=((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)),
        backgrounds={c.name: {"good": plate} for c in cams},
    )
    return scene, frames, truth


def run(tracker: ReferenceTracker, scene: SceneInfo, frames: list[MultiViewFrame]) -> list:
    tracker.reset(scene)
    return [tracker.step(f) for f in frames]


def test_conformance_kit():
    check_tracker(lambda: ReferenceTracker(seed=3, particles=200))


PARAMS = {
    "default": {},
    "no flow, no occlusion test, fixed weights": {
        "flow": "none",
        "occlusion": "off",
        "fusion_rules": False,
        "w_flow": 0.0,
    },
    "printed Eq. 6 and Eq. 9, one histogram": {
        "likelihood_form": "paper_log",
        "fusion": "sum",
        "histogram_parts": 1,
        "smoothing": 0.8,
    },
}


@pytest.mark.parametrize("label", list(PARAMS))
def test_detects_and_follows_a_walking_person(label):
    scene, frames, truth = walking_scene()
    tracker = ReferenceTracker(seed=1, particles=300, histogram_scale=0.5, **PARAMS[label])
    out = run(tracker, scene, frames)
    assert all(len(targets) <= 1 for targets in out), "a second (false) target appeared"
    first = next(i for i, t in enumerate(out) if t)
    assert first == tracker.n_init - 1  # seen n_init frames in a row, then born
    ids = {t.target_id for targets in out for t in targets}
    assert ids == {0}
    errors = [
        np.hypot(targets[0].x - truth[i, 0], targets[0].y - truth[i, 1])
        for i, targets in enumerate(out)
        if targets and i >= first + 3
    ]
    assert len(errors) == len(frames) - first - 3  # tracked to the end
    assert max(errors) < 0.2, f"{label}: errors {np.round(errors, 3).tolist()}"
    assert np.mean(errors) < 0.12, f"{label}: errors {np.round(errors, 3).tolist()}"
    assert all(t.z == pytest.approx(HEIGHT / 2) for targets in out for t in targets)


def test_same_seed_same_tracks():
    scene, frames, _ = walking_scene(12)
    a = run(ReferenceTracker(seed=4, particles=200, histogram_scale=0.5), scene, frames)
    b = run(ReferenceTracker(seed=4, particles=200, histogram_scale=0.5), scene, frames)
    assert a == b


def test_bad_parameters_are_reported():
    scene, _, _ = walking_scene(1)
    with pytest.raises(UserInputError, match="occlusion must be one of"):
        ReferenceTracker(occlusion="maybe").reset(scene)
    with pytest.raises(UserInputError, match="n_init must be an int"):
        ReferenceTracker(n_init=0).reset(scene)
    with pytest.raises(UserInputError, match="fusion_weights"):
        ReferenceTracker(fusion_weights=((1.0, 0.0),)).reset(scene)
    with pytest.raises(UserInputError, match="flow method"):
        ReferenceTracker(flow="lucas").reset(scene)
