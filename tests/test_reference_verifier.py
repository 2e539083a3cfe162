"""The person verifier: its features on painted boxes, its model file, and how the tracker consults it."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from test_reference_tracker import FPS, cameras, run, walking_scene

from mhbench.errors import UserInputError
from mhbench.tracker import MultiViewFrame
from mhbench.trackers.reference.occlusion import box_vertices
from mhbench.trackers.reference.tracker import ReferenceTracker
from mhbench.trackers.reference.verifier import FeatureSpec, PersonVerifier, box_masks, features
from mhbench.trackers.reference.verifier_train import fit_person_verifier, label_points


def painted(boxes: list[tuple[float, float, float, float, float]]) -> list[np.ndarray]:
    """Per camera a (H, W) uint8 mask of solid boxes (x, y, width, depth, height), metres."""
    out = []
    for cam in cameras():
        m = np.zeros((cam.height, cam.width), dtype=np.uint8)
        for x, y, w, d, h in boxes:
            v = box_vertices([[x, y, h / 2]], [w, d, h])[0]
            hull = cv2.convexHull(cam.project(v).astype(np.float32)).reshape(-1, 2)
            cv2.fillConvexPoly(m, np.round(hull).astype(np.int32), 1)
        out.append(m)
    return out


def shape(masks: list[np.ndarray], xy: tuple[float, float]) -> np.ndarray:
    """(3, slices) mean, least and largest slice shares (person-box width) at ``xy``."""
    spec = FeatureSpec(kind="shape")
    f = features(spec, cameras(), masks, [], np.array([xy]))[0]
    n = len(spec.slices_m) - 1
    return f.reshape(3, len(spec.widths_m), n)[:, 0]


def test_shape_features_follow_the_height_profile():
    person = shape(painted([(0.3, 0.2, 0.45, 0.45, 1.75)]), (0.3, 0.2))
    base = shape(painted([(0.3, 0.2, 0.5, 0.5, 0.6)]), (0.3, 0.2))
    mean = 0
    # slices 0-0.25 ... 2.0-2.25 m: a person fills them to the head and nothing above
    assert (person[mean, :6] > 0.6).all(), person[mean].round(2)
    assert person[mean, 8] < 0.05, person[mean].round(2)
    # a robot's base of 0.6 m fills only the lowest slices
    assert (base[mean, :2] > 0.6).all(), base[mean].round(2)
    assert (base[mean, 4:] < 0.1).all(), base[mean].round(2)
    empty = shape(painted([]), (0.3, 0.2))
    assert not empty.any()


def test_no_points_no_features_and_every_kind_has_its_size():
    masks = painted([(0.0, 0.0, 0.45, 0.45, 1.75)])
    images = [np.dstack([m * 200] * 3).astype(np.uint8) for m in masks]
    for kind in ("shape", "hog", "silhouette", "shape+hog"):
        spec = FeatureSpec(kind=kind)
        assert features(spec, cameras(), masks, images, np.zeros((0, 2))).shape == (0, spec.size)
        f = features(spec, cameras(), masks, images, np.array([[0.0, 0.0], [3.5, 3.5]]))
        assert f.shape == (2, spec.size) and np.isfinite(f).all()
        assert f[0].any()


def test_box_masks_cover_the_points_boxes():
    cams = cameras()
    masks = box_masks(cams, np.array([[0.0, 0.0]]), (0.4, 0.4, 1.75))
    for cam, m in zip(cams, masks, strict=True):
        u, v = cam.project(np.array([[0.0, 0.0, 0.9]]))[0]
        assert m.shape == (cam.height, cam.width) and m[int(v), int(u)]
        assert 0 < m.mean() < 0.5


def _model(intercept: float, kind: str = "shape") -> PersonVerifier:
    n = FeatureSpec(kind=kind).size
    return PersonVerifier(FeatureSpec(kind=kind), np.zeros(n), np.ones(n), np.zeros(n), intercept)


def test_the_model_file_round_trips_and_bad_files_are_named(tmp_path):
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(0, 1, (40, 54)), rng.normal(2, 1, (40, 54))])
    y = np.repeat([False, True], 40)
    model = fit_person_verifier(X, y, FeatureSpec(), provenance={"command": "test"})
    assert (model.decision(X[40:]) > 0).mean() > 0.9 and (model.decision(X[:40]) < 0).mean() > 0.9
    path = tmp_path / "v.json"
    model.save(path)
    back = PersonVerifier.load(path)
    assert np.array_equal(back.decision(X), model.decision(X))
    assert back.provenance["command"] == "test" and back.provenance["n_persons"] == 40
    data = json.loads(path.read_text())
    for change, words in (
        ({"format": "other"}, "not a person verifier"),
        ({"coef": data["coef"][:-1]}, "mean: expected 53"),
        ({"scale": [0.0] * 54}, "scale: expected positive"),
        ({"features": {**data["features"], "kind": "colour"}}, "kind must be one of"),
        ({"features": {**data["features"], "widths_m": [0.45]}}, "the features give 27"),
    ):
        path.write_text(json.dumps({**data, **change}))
        with pytest.raises(UserInputError, match=words):
            PersonVerifier.load(path)
    path.write_text("{")
    with pytest.raises(UserInputError, match=r"v.json:1:2: not valid JSON"):
        PersonVerifier.load(path)
    with pytest.raises(UserInputError, match="no such person verifier"):
        PersonVerifier.load(tmp_path / "missing.json")
    with pytest.raises(UserInputError, match="persons and non-persons"):
        fit_person_verifier(X, np.ones(80, dtype=bool), FeatureSpec())


def _with(model: PersonVerifier | None, tmp_path, **params) -> ReferenceTracker:
    if model is None:
        return ReferenceTracker.from_params(
            seed=1, particles=300, cues__histogram_scale=0.5, verifier__model="off", **params
        )
    path = tmp_path / "m.json"
    model.save(path)
    return ReferenceTracker.from_params(
        seed=1, particles=300, cues__histogram_scale=0.5, verifier__model=str(path), **params
    )


def test_births_consult_the_verifier(tmp_path):
    scene, frames, _ = walking_scene(12)
    off = run(_with(None, tmp_path), scene, frames)
    assert any(off)
    assert run(_with(_model(+1.0), tmp_path), scene, frames) == off  # a person everywhere
    rejecting = _with(_model(-1.0), tmp_path)
    assert not any(run(rejecting, scene, frames))  # nobody is born
    assert not len(rejecting.not_persons_)  # verifier__memory_s is 0: nothing is remembered


def test_a_point_rejected_n_init_frames_in_a_row_is_explained_in_the_scans(tmp_path):
    scene, frames, _ = walking_scene(12)
    tracker = _with(_model(-1.0), tmp_path, verifier__memory_s=1.0)
    tracker.reset(scene)
    for f in frames[:2]:
        tracker.step(f)
    assert not len(tracker.not_persons_)  # rejected twice: not yet confirmed
    tracker.step(frames[2])
    assert len(tracker.not_persons_) == 1  # the third time it is remembered
    boxes = tracker._not_person_boxes()
    assert boxes is not None and all(b.any() for b in boxes)
    for f in frames[3:]:
        tracker.step(f)
    assert len(tracker.not_persons_) >= 1


def test_a_target_found_not_a_person_goes_after_min_looks(tmp_path):
    scene, frames, _ = walking_scene(20)
    tracker = _with(_model(+1.0), tmp_path, verifier__min_looks=4)
    tracker.reset(scene)
    out = [tracker.step(f) for f in frames[:8]]
    assert out[-1]
    tracker.verifier_ = _model(-1.0)
    later = [tracker.step(f) for f in frames[8:]]
    assert later[2] and not later[3]  # three more looks bring the mean down, the fourth drops it
    assert not any(later[4:])  # and what stands there is not born again


def test_the_paper_preset_has_no_verifier():
    tracker = ReferenceTracker.from_params(preset="paper")
    scene, _, _ = walking_scene(1)
    tracker.reset(scene)
    assert tracker.verifier_ is None
    with pytest.raises(UserInputError, match="verifier__track_rate must be in"):
        ReferenceTracker.from_params(verifier__track_rate=0.0)


def test_points_are_labelled_by_what_stands_there():
    from mhbench.scenario import builtin_path, load_scenario

    scenario = load_scenario(builtin_path("verifier-train")).scenario
    people = np.array([[0.0, 0.0]])
    xy = np.array([[0.1, 0.0], [0.45, 0.0], [-1.0, -0.9], [-1.6, 1.4], [0.0, 2.45], [-0.6, 0.5]])
    kinds = label_points(scenario, people, 0.0, xy).tolist()
    assert kinds == ["person", "", "robot", "moving box", "furniture", "ghost"]
    # the cart moves: at 6 s it is at (0.4, -0.2)
    assert label_points(scenario, np.zeros((0, 2)), 6.0, np.array([[0.4, -0.2]])).tolist() == [
        "moving box"
    ]


def test_a_verifier_frame_step_is_the_same_for_the_same_seed(tmp_path):
    scene, frames, _ = walking_scene(10)
    frames = [MultiViewFrame(i, i / FPS, f.images) for i, f in enumerate(frames)]
    a = run(_with(_model(+0.5), tmp_path), scene, frames)
    b = run(_with(_model(+0.5), tmp_path), scene, frames)
    assert a == b


def test_hog_puts_an_edge_in_its_orientation_bin():
    from mhbench.trackers.reference.verifier import hog

    window = np.zeros((64, 32), dtype=np.uint8)
    window[:, 16:] = 200  # a vertical edge: horizontal gradients, 0 degrees
    d = hog(window[None])[0].reshape(7, 3, 4, 9)
    assert d.shape == (7, 3, 4, 9) and np.isfinite(d).all()
    energy = d.sum(axis=(0, 1, 2))
    assert energy.argmax() == 0 and energy[1:].sum() < 1e-6 * energy[0]
    # L2-Hys: every block has unit norm (or is empty), no entry above the clip once renormed
    norms = np.linalg.norm(d.reshape(21, 36), axis=1)
    assert np.all((np.abs(norms - 1) < 1e-3) | (norms == 0))
    flat = np.zeros((64, 32), dtype=np.uint8)
    flat[32:] = 200  # a horizontal edge: vertical gradients, 90 degrees
    turned = hog(flat[None])[0].reshape(7, 3, 4, 9).sum(axis=(0, 1, 2))
    assert turned.argmax() == 4 and turned.sum() - turned[4] < 1e-6 * turned[4]


def test_a_camera_where_another_persons_box_covers_the_point_does_not_judge():
    from mhbench.trackers.reference.verifier import usable_cameras

    spec, cams = FeatureSpec(), cameras()
    alone = usable_cameras(spec, cams, np.array([[0.0, 0.0]]))
    assert alone.all()
    # someone 1.1 m nearer camera 0 (at (-3, -3)) covers the point's box there and in
    # camera 2 (at (3, 3)), behind on the same diagonal, not in camera 1
    crowded = usable_cameras(spec, cams, np.array([[0.0, 0.0]]), np.array([[-0.8, -0.8]]))
    assert crowded.tolist() == [[False, True, False]]
    # a point never hides itself: others within self_m are the same person
    assert usable_cameras(spec, cams, np.array([[0.0, 0.0]]), np.array([[0.1, 0.0]])).all()


def test_train_verifier_refuses_a_missing_dataset_and_a_bad_kind(tmp_path, capsys):
    from mhbench.cli import main

    model = tmp_path / "m.json"
    assert main(["train-verifier", str(tmp_path / "nope"), "-o", str(model)]) == 2
    err = capsys.readouterr().err
    assert "nope" in err and "Traceback" not in err
    args = ["train-verifier", str(tmp_path), "-o", str(model), "--features", "colour"]
    assert main(args) == 2
    assert "kind must be one of" in capsys.readouterr().err
    assert not model.exists()
