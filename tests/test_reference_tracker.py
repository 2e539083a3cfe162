"""Reference tracker end to end on a synthetic scene: a painted person walking past 3 cameras."""

from __future__ import annotations

from dataclasses import replace
from functools import partial

import cv2
import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.errors import UserInputError
from mhbench.testing import check_tracker
from mhbench.tracker import MultiViewFrame, SceneInfo
from mhbench.trackers.reference.association import (
    associate_tracks,
    detection_log_likelihood,
    duplicates,
)
from mhbench.trackers.reference.lighting import LightingClassifier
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


def walking_scene(
    n_frames: int = 24, dim_from: int | None = None, gain: float = 0.4
) -> tuple[SceneInfo, list[MultiViewFrame], np.ndarray]:
    """A person walking along x at 1 m/s; returns the scene, frames and true floor points.

    From frame ``dim_from`` on the light drops: every image is scaled by ``gain``
    (the scene's only plate stays the bright one).
    """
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
            if dim_from is not None and i >= dim_from:
                img = (img * gain).round().astype(np.uint8)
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


def make(**params) -> ReferenceTracker:
    """A tracker from parameters named as on the command line (``cues__flow``)."""
    return ReferenceTracker.from_params(**params)


def test_conformance_kit():
    check_tracker(lambda: ReferenceTracker(seed=3, particles=200))
    check_tracker(lambda: make(seed=3, particles=200, fg__chroma=0.1, tracks__keep_out=[]))


PARAMS = {
    "default": {},
    "no flow, no occlusion test, fixed weights": {
        "cues__flow": "none",
        "occlusion__region": "off",
        "fusion__rule_bank": False,
        "fusion__w_flow": 0.0,
    },
    "printed Eq. 6 and Eq. 9, one histogram": {
        "likelihood__form": "paper_log",
        "fusion__form": "sum",
        "cues__histogram_parts": 1,
        "filter__smoothing": 0.8,
    },
}


@pytest.mark.parametrize("label", list(PARAMS))
def test_detects_and_follows_a_walking_person(label):
    scene, frames, truth = walking_scene()
    tracker = make(seed=1, particles=300, cues__histogram_scale=0.5, **PARAMS[label])
    out = run(tracker, scene, frames)
    assert all(len(targets) <= 1 for targets in out), "a second (false) target appeared"
    first = next(i for i, t in enumerate(out) if t)
    assert first == tracker.tracks.n_init - 1  # seen n_init frames in a row, then born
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
    a = run(make(seed=4, particles=200, cues__histogram_scale=0.5), scene, frames)
    b = run(make(seed=4, particles=200, cues__histogram_scale=0.5), scene, frames)
    assert a == b


def test_nobody_is_born_in_a_keep_out_zone_but_a_target_may_walk_in():
    scene, frames, truth = walking_scene(24)  # x from -1.0 at 1 m/s
    zone = [[-3.0, -3.0], [-0.3, -3.0], [-0.3, 3.0], [-3.0, 3.0]]  # x < -0.3
    tracker = make(seed=1, particles=300, cues__histogram_scale=0.5, tracks__keep_out=[zone])
    out = run(tracker, scene, frames)
    first = next(i for i, t in enumerate(out) if t)
    outside = int(np.argmax(truth[:, 0] > -0.4))  # out by more than the scan's 0.1 m error
    assert first >= outside + tracker.tracks.n_init - 1  # seen n_init frames outside the zone
    assert all(t.x > -0.3 for t in out[first])
    # a target born outside keeps its track into the zone
    back = [MultiViewFrame(i, i / FPS, f.images) for i, f in enumerate(frames[::-1])]
    out = run(
        make(seed=1, particles=300, cues__histogram_scale=0.5, tracks__keep_out=[zone]),
        scene,
        back,
    )
    assert out[2] and all(len(t) == 1 for t in out[2:])
    assert out[-1][0].x < -0.5


def test_bad_parameters_are_reported():
    scene, _, _ = walking_scene(1)
    cases = [
        ({"occlusion__region": "maybe"}, "occlusion__region must be one of"),
        ({"occlusion__region": False}, "the string 'off', not False"),
        ({"tracks__n_init": 0}, "tracks__n_init must be an int"),
        ({"detection__min_cameras": 1.5}, "detection__min_cameras must be an int"),
        ({"box__height_m": -1}, "box__height_m must be a positive number"),
        ({"fusion__rules": {"good/good": [1.0, 0.0]}}, r"fusion__rules.*missing"),
        (
            {
                "fusion__rules": {
                    "good/good": [1, 0],
                    "good/bad": [1, 0],
                    "bad/good": [0, 1],
                    "bad/bad": [-1, 0],
                }
            },
            "fusion rules: bad/bad: weights must be",
        ),
        ({"fusion__rules": [[1, 0]] * 4}, "fusion__rules must be a mapping"),
        ({"background__plates": "every"}, "background__plates must be one of"),
        ({"background__max_foreground": 0}, r"background__max_foreground must be in \(0, 1\]"),
        ({"background__rebuild_max_s": -1}, "background__rebuild_max_s must be a number >= 0"),
        ({"lighting__confirm": 0}, "lighting__confirm must be an int"),
        ({"appearance__min_visible": 2}, r"appearance__min_visible must be in \[0, 1\]"),
        ({"cues__flow": "lucas"}, "flow method"),
        ({"tracks__keep_out": [[[0, 0], [1, 0]]]}, r"tracks__keep_out\[0\]: expected a polygon"),
        ({"detection__legs_threshold": "high"}, "detection__legs_threshold must be in"),
        ({"detection__legs_band_m": [0.9, 0.45]}, "detection__legs_band_m must be"),
        ({"detection__legs_band_m": [0.45, 2.0]}, r"<= box__height_m \(1.75\)"),
        ({"tracks__keep_out": "robot"}, "tracks__keep_out must be a list"),
        ({"tracks__detection_sigma_m": -1}, r"tracks__detection_sigma_m must be a number >= 0"),
        ({"tracks__reacquire_mps": -1}, r"tracks__reacquire_mps must be a number >= 0"),
        ({"preset": "best"}, "preset must be one of paper, extended"),
    ]
    for params, message in cases:
        with pytest.raises(UserInputError, match=message):
            make(**params).reset(scene)
    # the old flat names are refused with their new names
    with pytest.raises(ValueError, match=r"n_init \(now called tracks__n_init\)"):
        make(n_init=3)


def test_nested_keys_round_trip_through_get_set_and_the_registry():
    from mhbench.registry import load_tracker

    tracker = load_tracker("reference", fg__chroma=0.1, tracks__gate_m=0.8, preset="paper")
    params = tracker.get_params()
    assert params["fg__chroma"] == 0.1 and params["tracks__gate_m"] == 0.8
    assert params["tracks__detection_sigma_m"] is None  # a preset field, left to the preset
    assert list(params) == ReferenceTracker.param_names()
    assert set(ReferenceTracker.default_params()) == set(params)
    assert ReferenceTracker.from_params(**params).get_params() == params
    tracker.set_params(fg__chroma=0.2, seed=5)
    assert (tracker.fg.chroma, tracker.fg.dark_ratio, tracker.seed) == (0.2, 0.55, 5)
    with pytest.raises(UserInputError, match=r"gate_m \(now called tracks__gate_m\)"):
        load_tracker("reference", gate_m=0.8)
    # a preset field given explicitly wins over the preset
    tracker = make(preset="paper", tracks__detection_sigma_m=0.2)
    tracker.reset(walking_scene(1)[0])
    assert tracker.config_.tracks.detection_sigma_m == 0.2
    assert tracker.config_.occlusion.region == "obb"  # the paper's


def brightness_model(path) -> str:
    """A 4-bin lighting classifier: ``good`` where most pixels have V >= 64, else dark."""
    coef = np.array([[0.0, 1.0, 1.0, 1.0], [1.0, 0.0, 0.0, 0.0]])
    LightingClassifier(coef, np.zeros(2), ("good", "insufficient"), 4).save(path)
    return str(path)


def test_a_light_change_rebuilds_the_background_and_detection_resumes(tmp_path):
    scene, frames, truth = walking_scene(30, dim_from=12)
    model = brightness_model(tmp_path / "light.json")
    tracker = make(
        seed=1,
        particles=300,
        cues__histogram_scale=0.5,
        lighting__model=model,
        lighting__confirm=1,
    )
    tracker.reset(scene)
    out, active, modules = [], [], []
    for f in frames:
        out.append(tracker.step(f))
        active.append(any(r.active for r in tracker.light_.rebuilders))
        modules.append(set(tracker.module_seconds_))
    assert not any(active[:12]) and all(active[12:14])  # seen at the change's first frame
    assert "detection" in modules[11] and "detection" not in modules[12]  # suspended
    assert "background_update" in modules[12]
    resumed = next(i for i in range(12, len(frames)) if not active[i])
    assert resumed <= 12 + round(tracker.background.rebuild_max_s * FPS) + 1
    assert all("detection" in m for m in modules[resumed + 1 :])  # from the next frame
    # the installed reference is the dimmed empty scene: it has no foreground
    dim_plate = (scene.backgrounds["cam0"]["good"] * 0.4).round().astype(np.uint8)
    assert tracker.light_.backgrounds[0].apply(dim_plate).mean() < 0.01
    assert {t.target_id for targets in out for t in targets} == {0}
    assert all(len(targets) == 1 for targets in out[tracker.tracks.n_init :])
    last = out[-1][0]
    assert np.hypot(last.x - truth[-1, 0], last.y - truth[-1, 1]) < 0.2


def test_without_the_update_the_old_reference_no_longer_fits(tmp_path):
    scene, frames, _ = walking_scene(16, dim_from=12)
    model = brightness_model(tmp_path / "light.json")
    tracker = make(
        particles=200,
        cues__histogram_scale=0.5,
        lighting__model=model,
        background__update=False,
    )
    run(tracker, scene, frames)
    assert not any(r.active for r in tracker.light_.rebuilders)
    assert tracker.light_.backgrounds[0].apply(frames[-1].images["cam0"]).mean() > 0.9
    assert tracker.light_.light_classes == ["insufficient"] * 3


def test_rule_bank_round_trips_and_reaches_the_filter():
    rules = {"good/good": [3, 1], "good/bad": [1, 0], "bad/good": [0, 1], "bad/bad": [0, 0]}
    tracker = make(fusion__rules=rules)
    again = make(**tracker.get_params())
    assert again.get_params() == tracker.get_params()
    assert again.fusion.rules == rules  # stored as given: plain values
    scene, frames, _ = walking_scene(8)
    again.reset(scene)
    assert again.rules_.rules["good/good"] == (0.75, 0.25)
    for f in frames:
        again.step(f)
    assert set(again.module_seconds_) >= {"foreground", "flow", "likelihood", "detection"}
    assert all(v >= 0 for v in again.module_seconds_.values())
    # a bank that never weighs the flow cue: no optical flow is computed
    no_flow = {"good/good": [1, 0], "good/bad": [1, 0], "bad/good": [1, 0], "bad/bad": [1, 0]}
    tracker = make(fusion__rules=no_flow)
    tracker.reset(scene)
    assert tracker.pre_.flow.method == "none"


def test_a_target_with_both_cues_unusable_is_lost_and_redetected(tmp_path):
    """Dark light (colour bad) and a bank whose flow is never usable: the target is lost
    every frame and follows its detections under the same id."""
    scene, frames, truth = walking_scene(24, dim_from=0)
    for plates in scene.backgrounds.values():  # the empty scene in the dim light
        plates["good"] = (plates["good"] * 0.4).round().astype(np.uint8)
    model = brightness_model(tmp_path / "light.json")
    tracker = make(
        seed=2,
        particles=300,
        cues__histogram_scale=0.5,
        lighting__model=model,
        fusion__flow_min_speed=10.0,  # flow never usable
    )
    tracker.reset(scene)
    out, lost = [], []
    for f in frames:
        out.append(tracker.step(f))
        lost.append(tracker.tracks_.lost.tolist())
    assert all(v == [True] for v in lost[tracker.tracks.n_init :])
    assert {t.target_id for targets in out for t in targets} == {0}
    last = out[-1][0]
    assert np.hypot(last.x - truth[-1, 0], last.y - truth[-1, 1]) < 0.25


def _tracker_with_filters(positions, **params) -> ReferenceTracker:
    """A reset tracker whose bank holds one filter per floor position, ids 0, 1, ..."""
    scene, _, _ = walking_scene(1)
    tracker = make(particles=40 * len(positions), **params)
    tracker.reset(scene)
    for i, (x, y) in enumerate(positions):
        tracker.tracks_.add(i, (x, y, HEIGHT / 2), np.random.default_rng(i))
    return tracker


def test_a_matched_detection_weighs_particles_by_a_floor_gaussian():
    from mhbench.trackers.common.detection import FloorDetections

    tracker = _tracker_with_filters([(0.0, 0.0), (2.0, 0.0)])
    det = FloorDetections(np.array([[0.1, -0.1]]), np.array([0.9]), np.array([0]))
    states = tracker.tracks_.bank.states
    log = detection_log_likelihood(states, np.array([[0, 0]]), det, 0.2)
    d2 = (states[0, :, 0] - 0.1) ** 2 + (states[0, :, 1] + 0.1) ** 2
    np.testing.assert_allclose(log[0], -0.5 * d2 / 0.04)
    assert (log[1] == 0).all()  # the unmatched filter is left to its cues
    assert detection_log_likelihood(states, np.array([[0, 0]]), det, 0.0) == 0.0


def test_of_two_filters_on_one_person_the_one_without_a_detection_goes():
    tracker = _tracker_with_filters([(0.0, 0.0), (0.15, 0.0)])
    estimate = tracker.tracks_.bank.estimate()
    gap = tracker.tracks.duplicate_m
    assert np.hypot(*(estimate[0, :2] - estimate[1, :2])) < gap
    # the older filter (0) lost its detection: it goes, not the younger
    assert duplicates(estimate, np.array([[1, 0]]), gap).tolist() == [True, False]
    # neither has one: the younger goes
    assert duplicates(estimate, np.zeros((0, 2), int), gap).tolist() == [False, True]
    # both on detections: two people passing close, both stay
    assert duplicates(estimate, np.array([[0, 0], [1, 1]]), gap).tolist() == [False, False]
    # farther apart than duplicate_m: two people, whatever their detections
    apart = _tracker_with_filters([(0.0, 0.0), (0.6, 0.0)])
    assert not duplicates(apart.tracks_.bank.estimate(), np.zeros((0, 2), int), gap).any()


def test_newcomers_come_from_outside_the_tracked_targets():
    scene, frames, truth = walking_scene(1)
    tracker = make(particles=200)
    tracker.reset(scene)
    tracker.tracks_.add(0, (*truth[0], HEIGHT / 2), np.random.default_rng(0))
    images = [frames[0].images[c.name] for c in scene.cameras]
    masks = [bg.apply(img) for bg, img in zip(tracker.light_.backgrounds, images, strict=True)]
    usable = np.ones(len(images), dtype=bool)
    regions = partial(tracker._target_regions, images)
    # a detection no filter took, 0.6 m from the tracked person (beyond min_separation_m):
    # its pixels are the tracked person's, so the second scan finds nobody there
    ghost = np.array([[truth[0][0], truth[0][1] + 0.6]])
    assert len(tracker._newcomers(ghost, masks, usable, regions)) == 0
    # without the second scan it would be a candidate
    scan_on = tracker.config_
    tracker.config_ = replace(scan_on, tracks=replace(scan_on.tracks, birth_scan=False))
    assert len(tracker._newcomers(ghost, masks, usable, regions)) == 1
    # a second person 1.5 m away is a newcomer with the scan on
    tracker.config_ = scan_on
    second = [img.copy() for img in images]
    for cam, img in zip(scene.cameras, second, strict=True):
        paint(cam, img, (truth[0][0] + 1.5, truth[0][1] - 1.0))
    masks = [bg.apply(img) for bg, img in zip(tracker.light_.backgrounds, second, strict=True)]
    found = tracker._newcomers(ghost, masks, usable, partial(tracker._target_regions, second))
    assert len(found) == 1
    assert np.hypot(*(found[0] - (truth[0][0] + 1.5, truth[0][1] - 1.0))) < 0.2


def test_a_filter_that_drifted_while_the_scan_was_off_restarts_on_its_detection():
    from mhbench.trackers.common.detection import FloorDetections

    def associate(tracker, det):
        tracks = tracker.tracks_
        p = replace(tracker.tracks, reacquire_mps=tracker.config_.tracks.reacquire_mps)
        return associate_tracks(tracks, tracks.bank.estimate(), det, p, 1 / FPS, HEIGHT, rng)

    rng = np.random.default_rng(0)
    tracker = _tracker_with_filters([(0.0, 0.0), (-1.5, 1.5)], tracks__reacquire_mps=1.0)
    tracks = tracker.tracks_
    det = FloorDetections(np.array([[1.2, 0.0]]), np.array([0.9]), np.array([0]))
    # the scan ran and missed nobody near: 1.2 m is beyond gate_m, and no gate widens
    assert len(associate(tracker, det)[0]) == 0
    assert tracks.blind.tolist() == [0, 0]
    for _ in range(12):  # 0.8 s with the scan suspended: the gates grow to 0.6 + 0.8 m
        assert len(associate(tracker, None)[0]) == 0
    assert tracks.blind.tolist() == [12, 12]
    matches, restarted = associate(tracker, det)
    assert matches.tolist() == [[0, 0]] and restarted
    assert tracks.blind.tolist() == [0, 12]
    estimate = tracks.bank.estimate()
    assert np.hypot(estimate[0, 0] - 1.2, estimate[0, 1]) < 0.1  # restarted there
    assert np.hypot(estimate[1, 0] + 1.5, estimate[1, 1] - 1.5) < 0.2  # left alone
    fixed = _tracker_with_filters([(0.0, 0.0)], preset="paper")  # the paper's fixed gate
    for _ in range(12):
        associate(fixed, None)
    assert len(associate(fixed, det)[0]) == 0


def test_the_track_table_adds_and_removes_a_targets_rows_together():
    tracker = _tracker_with_filters([(0.0, 0.0), (1.0, 1.0), (-1.0, 1.0)])
    tracks = tracker.tracks_
    tracks.misses[:] = [1, 2, 3]
    tracks.valid[1] = True
    tracks.remove(1, np.random.default_rng(0))
    assert tracks.ids == [0, 2] and tracks.misses.tolist() == [1, 3]
    assert not tracks.valid.any()
    for name in ("reference", "valid", "misses", "blind", "score", "lost"):
        assert len(getattr(tracks, name)) == len(tracks) == 2, name
    tracks.add(7, (0.5, 0.5, HEIGHT / 2), np.random.default_rng(1))
    assert tracks.ids == [0, 2, 7] and tracks.misses.tolist() == [1, 3, 0]
    assert tracks.reference.shape == (3, len(tracker.cameras_), tracker.hist_.length)


def test_a_rebuild_drops_the_references_of_its_camera_only():
    for retake in (True, False):
        tracker = _tracker_with_filters(
            [(0.0, 0.0), (1.0, 1.0)], background__retake_appearance=retake
        )
        tracker.tracks_.valid[:] = True
        tracker._retake_appearance([1])
        expected = [[True, not retake, True]] * 2
        assert tracker.tracks_.valid.tolist() == expected
