"""Lighting classifier (paper §4.1-4.2): V histograms, Crammer-Singer SVM, model file, CLI."""

from __future__ import annotations

import itertools
import json
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from tiny_dataset import make_cameras, write_dataset

from mhbench.cli import main
from mhbench.dataset import TABLES, DatasetWriter
from mhbench.errors import UserInputError
from mhbench.trackers.reference.lighting import (
    CLASSES,
    LightingClassifier,
    confusion_matrix,
    fit_lighting_classifier,
    lighting_images,
    load_lighting_sets,
    sample_lighting_images,
    save_lighting_sets,
    v_counts,
    v_histograms,
)

H, W = 24, 32
# Gains on a textured scene that give each class: dark, normal, over-exposed.
GAINS = {"insufficient": (0.04, 0.2), "good": (0.45, 1.0), "saturated": (2.5, 6.0)}


def _scene(rng: np.random.Generator, n: int, condition: str) -> np.ndarray:
    """(n, H, W, 3) uint8 BGR: a random reflectance pattern times a random light gain, plus noise."""
    reflectance = rng.uniform(0.1, 0.9, size=(n, H, W, 3))
    gain = rng.uniform(*GAINS[condition], size=(n, 1, 1, 1))
    noise = rng.normal(0.0, 3.0, size=reflectance.shape)
    return np.clip(255.0 * reflectance * gain + noise, 0, 255).round().astype(np.uint8)


def _labelled(seed: int, per_class: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    images = np.concatenate([_scene(rng, per_class, c) for c in CLASSES])
    return images, np.repeat(np.array(CLASSES), per_class)


# --- features ---------------------------------------------------------------


def test_histogram_of_known_v_values() -> None:
    # V = max(B, G, R): 0, 7 (bin 0), 8 (bin 1), 200 (bin 25), 255 (bin 31) at 32 bins of width 8.
    pixels = [
        (0, 0, 0),
        (7, 3, 1),
        (2, 8, 5),
        (10, 200, 30),
        (255, 0, 0),
        (1, 1, 255),
        (200, 0, 0),
        (7, 7, 7),
    ]
    image = np.array(pixels, dtype=np.uint8).reshape(2, 4, 3)
    h = v_histograms(image, bins=32)
    expected = np.zeros(32)
    expected[0], expected[1], expected[25], expected[31] = 3 / 8, 1 / 8, 2 / 8, 2 / 8
    assert h.shape == (1, 32)
    np.testing.assert_array_equal(h[0], expected)


def test_bins_that_do_not_divide_256() -> None:
    # bin = floor(v * 3 / 256): 85 -> 0, 86 -> 1, 170 -> 1, 171 -> 2.
    image = np.array([85, 86, 170, 171], dtype=np.uint8).reshape(1, 4, 1).repeat(3, axis=2)
    np.testing.assert_array_equal(v_histograms(image, bins=3)[0], [0.25, 0.5, 0.25])


def test_v_is_opencv_hsv_value() -> None:
    import cv2

    image = np.random.default_rng(3).integers(0, 256, size=(H, W, 3), dtype=np.uint8)
    v = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)[..., 2]
    counts, _ = np.histogram(v, bins=16, range=(0, 256))
    np.testing.assert_array_equal(v_histograms(image, bins=16)[0], counts / v.size)


def test_histograms_are_vectorised_over_images_and_masks() -> None:
    images, _ = _labelled(seed=4, per_class=2)
    stacked = v_histograms(images, bins=8)
    assert stacked.shape == (6, 8)
    for i, image in enumerate(images):
        np.testing.assert_array_equal(stacked[i], v_histograms(image, bins=8)[0])
    np.testing.assert_allclose(stacked.sum(axis=1), 1.0)
    masks = np.zeros(images.shape[:3], dtype=bool)
    masks[:, :5, :7] = True
    masked = v_histograms(images, bins=8, mask=masks)
    np.testing.assert_array_equal(masked, v_histograms(images[:, :5, :7], bins=8))
    np.testing.assert_array_equal(masked, v_histograms(images, bins=8, mask=masks[0]))


def test_feature_errors_are_clear() -> None:
    image = np.zeros((H, W, 3), np.uint8)
    with pytest.raises(UserInputError, match="uint8 BGR"):
        v_histograms(image.astype(np.float32))
    with pytest.raises(UserInputError, match=r"1\.\.256"):
        v_histograms(image, bins=0)
    with pytest.raises(UserInputError, match="mask selects no pixel"):
        v_histograms(image, mask=np.zeros((H, W), bool))
    with pytest.raises(UserInputError, match="mask must be bool"):
        v_histograms(image, mask=np.ones((H, W + 1), bool))


# --- training and the model -------------------------------------------------


def test_classifier_separates_synthetic_dark_normal_bright_images() -> None:
    train_x, train_y = _labelled(seed=10, per_class=60)
    test_x, test_y = _labelled(seed=11, per_class=60)
    model = fit_lighting_classifier(v_histograms(train_x), train_y, C=10.0)
    assert model.classes == CLASSES
    assert model.provenance["converged"]
    predicted = model.predict(test_x)
    assert np.mean(predicted == test_y) >= 0.98
    cm = confusion_matrix(test_y, predicted)
    assert cm.sum() == 180 and np.all(cm.sum(axis=1) == 60)


def _sklearn_svm(x: np.ndarray, y: np.ndarray, C: float, balanced: bool):
    from sklearn.svm import LinearSVC

    weight = "balanced" if balanced else None
    svm = LinearSVC(
        multi_class="crammer_singer", C=C, class_weight=weight, max_iter=100_000, random_state=0
    )
    return svm.fit(x, y)


@pytest.mark.parametrize(
    ("classes", "balanced"), [(CLASSES, False), (CLASSES, True), (("good", "saturated"), False)]
)
def test_model_json_round_trips_and_predicts_as_sklearn(
    tmp_path: Path, classes: tuple, balanced: bool
) -> None:
    x, y = _labelled(seed=20, per_class=40)
    keep = np.isin(y, classes) & ((y != "insufficient") | (np.arange(len(y)) % 4 == 0))
    features, labels = v_histograms(x[keep], bins=16), y[keep]
    model = fit_lighting_classifier(
        features, labels, C=5.0, balanced=balanced, provenance={"command": "test"}
    )
    model.save(tmp_path / "m.json")
    loaded = LightingClassifier.load(tmp_path / "m.json")
    np.testing.assert_array_equal(loaded.coef, model.coef)
    np.testing.assert_array_equal(loaded.intercept, model.intercept)
    assert (loaded.classes, loaded.bins) == (tuple(c for c in CLASSES if c in classes), 16)
    assert loaded.provenance["command"] == "test"
    assert loaded.provenance["class_weight"] == ("balanced" if balanced else None)
    probe = v_histograms(_labelled(seed=21, per_class=50)[0], bins=16)
    probe = np.vstack([probe, np.random.default_rng(5).dirichlet(np.ones(16), size=200)])
    svm = _sklearn_svm(features, labels, C=5.0, balanced=balanced)
    np.testing.assert_array_equal(loaded.predict_features(probe), svm.predict(probe))
    if len(classes) == 3:
        rows = [list(svm.classes_).index(c) for c in loaded.classes]
        np.testing.assert_allclose(
            loaded.decision_function(probe), svm.decision_function(probe)[:, rows], atol=1e-12
        )


def test_model_file_errors_name_the_field(tmp_path: Path) -> None:
    x, y = _labelled(seed=30, per_class=10)
    data = fit_lighting_classifier(v_histograms(x, bins=8), y).to_json()
    path = tmp_path / "m.json"
    for change, field in [
        ({"format": "other"}, "not a lighting model"),
        ({"coef": [[0.0] * 8] * 2}, "coef"),
        ({"intercept": [0.0, float("nan"), 0.0]}, "intercept"),
        ({"features": {**data["features"], "channel": "gray"}}, "features"),
        ({"classes": ["good", "good", "bad"]}, "classes"),
    ]:
        path.write_text(json.dumps({**data, **change}))
        with pytest.raises(UserInputError, match=field):
            LightingClassifier.load(path)
    path.write_text("{")
    with pytest.raises(UserInputError, match="not valid JSON"):
        LightingClassifier.load(path)


def test_shipped_model_classifies_obvious_images() -> None:
    model = LightingClassifier.default()
    assert model.classes == CLASSES
    prov = model.provenance
    assert prov["command"].startswith("mhbench train-lighting ")
    assert all(re.fullmatch("[0-9a-f]{64}", d["manifest_sha256"]) for d in prov["train_datasets"])
    assert prov["test_datasets"] and prov["test_score"]["images"] > 0
    # Its accuracy is recomputed from committed images in test_shipped_model_on_held_out_images.
    # A render-like room: reflectance x light gain, sRGB-encoded and clipped, an unlit strip.
    rng = np.random.default_rng(40)
    gains = np.geomspace(0.01, 20.0, 12)
    linear = rng.uniform(0.02, 0.9, size=(len(gains), 120, 160, 1)) * rng.uniform(0.8, 1.0, 3)
    linear[:, :12] = 0.0
    x = np.clip(linear * gains[:, None, None, None], 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
    images = np.clip(255 * srgb + rng.normal(0, 2, srgb.shape), 0, 255).round().astype(np.uint8)
    # The darkest image (gain 0.01, mean V about 9) is darker than every training image
    # (mean V >= 24.8, level >= 0.034); the shipped model still calls it insufficient.
    predicted = model.predict(images).tolist()
    assert predicted[0] == "insufficient" and predicted[-1] == "saturated"
    assert model.predict(images[gains.searchsorted(0.6)]).tolist() == ["good"]
    ranks = [CLASSES.index(c) for c in predicted]
    assert ranks == sorted(ranks), f"more light must never mean a darker class: {predicted}"


def test_a_black_image_is_insufficient() -> None:
    # Darker than every training image (the models before this one called it saturated).
    black = np.zeros((1, 120, 160, 3), dtype=np.uint8)
    assert LightingClassifier.default().predict(black).tolist() == ["insufficient"]


# --- the shipped model on committed held-out images -----------------------

#: The shipped model's accuracy on trackers/reference/data/lighting_heldout.json, as measured
#: and documented in docs/lighting-classifier.md ("Out of its training room"); the issue's bar
#: is 0.95. A new model or a regenerated set must update both.
HELD_OUT_ACCURACY = 0.9634
HELD_OUT_BAR = 0.95


def _held_out() -> tuple[np.ndarray, np.ndarray]:
    ref = resources.files("mhbench.trackers.reference") / "data" / "lighting_heldout.json"
    with resources.as_file(ref) as path:
        sets = load_lighting_sets(path)
    features = np.vstack([s.features for s in sets])
    return features, np.concatenate([s.labels for s in sets])


def _accuracy(model: LightingClassifier, features: np.ndarray, labels: np.ndarray) -> float:
    return float(np.mean(model.predict_features(features) == labels))


def test_shipped_model_on_held_out_images() -> None:
    features, labels = _held_out()
    assert {c: int(np.sum(labels == c)) >= 20 for c in CLASSES} == dict.fromkeys(CLASSES, True)
    model = LightingClassifier.default()
    accuracy = _accuracy(model, features, labels)  # recomputed, never read from the model file
    assert accuracy >= HELD_OUT_ACCURACY >= HELD_OUT_BAR


def test_a_broken_model_fails_the_held_out_images() -> None:
    features, labels = _held_out()
    model = LightingClassifier.default()
    k = len(model.classes)
    for perm in itertools.permutations(range(k)):  # class rows swapped
        if list(perm) == list(range(k)):
            continue
        p = list(perm)
        broken = LightingClassifier(model.coef[p], model.intercept[p], model.classes, model.bins)
        assert _accuracy(broken, features, labels) < HELD_OUT_BAR, perm
    rng = np.random.default_rng(0)
    bins = rng.permutation(model.bins)  # histogram bins shuffled
    broken = LightingClassifier(model.coef[:, bins], model.intercept, model.classes, model.bins)
    assert _accuracy(broken, features, labels) < HELD_OUT_BAR
    reversed_bins = LightingClassifier(  # brightness read backwards
        model.coef[:, ::-1], model.intercept, model.classes, model.bins
    )
    assert _accuracy(reversed_bins, features, labels) < HELD_OUT_BAR


def test_lighting_sets_round_trip_exactly(tmp_path: Path) -> None:
    _write_lighting_dataset(tmp_path / "d", seed=6)
    images = lighting_images(tmp_path / "d", bins=32, every_image=True)
    sample = sample_lighting_images(images, 3, np.random.default_rng(1))
    assert sorted(sample.labels.tolist()) == sorted(CLASSES * 3)
    save_lighting_sets([sample, images], tmp_path / "s.json", {"command": "test"})
    loaded = load_lighting_sets(tmp_path / "s.json")
    assert [s.name for s in loaded] == ["d", "d"]
    for a, b in zip(loaded, [sample, images], strict=True):
        np.testing.assert_array_equal(a.counts, b.counts)
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_array_equal(a.cameras, b.cameras)
        np.testing.assert_array_equal(a.frames, b.frames)
        np.testing.assert_array_equal(a.light_level, b.light_level)
        assert a.manifest_sha256 == b.manifest_sha256 and a.table == b.table
    from mhbench.dataset import Dataset

    ds = Dataset.open(tmp_path / "d")
    frames = np.stack(
        [ds.read_frame(c, int(f)) for c, f in zip(loaded[0].cameras, loaded[0].frames, strict=True)]
    )
    np.testing.assert_array_equal(loaded[0].counts, v_counts(frames, 32))
    np.testing.assert_array_equal(loaded[0].features, v_histograms(frames, 32))  # bit for bit


def test_lighting_sets_file_errors_name_the_field(tmp_path: Path) -> None:
    _write_lighting_dataset(tmp_path / "d", seed=6)
    images = lighting_images(tmp_path / "d", bins=8, every_image=True)
    path = tmp_path / "s.json"
    save_lighting_sets([images], path)
    data = json.loads(path.read_text())
    row = data["sets"][0]["images"][0]
    for change, field in [
        ({"format": "other"}, "not a lighting images file"),
        ({"bins": 0}, "bins"),
        ({"sets": []}, "sets"),
        ({"sets": [{**data["sets"][0], "images": [[*row[:2], "dim", *row[3:]]]}]}, r"images\[0\]"),
        ({"sets": [{**data["sets"][0], "images": [[*row[:5], row[5][:3]]]}]}, r"images\[0\]"),
    ]:
        path.write_text(json.dumps({**data, **change}))
        with pytest.raises(UserInputError, match=field):
            load_lighting_sets(path)
    path.write_text("[")
    with pytest.raises(UserInputError, match="not valid JSON"):
        load_lighting_sets(path)


# --- mhbench score-lighting -------------------------------------------------


def test_score_lighting_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write_lighting_dataset(tmp_path / "a", seed=1)
    _write_lighting_dataset(tmp_path / "held", seed=3, training_table=False)
    model = tmp_path / "m.json"
    assert main(["train-lighting", str(tmp_path / "a"), "-o", str(model), "--C", "10"]) == 0
    # Frame 0 of cam1 (insufficient) replaced below by its frame 2 (saturated): one error.
    frames = tmp_path / "held" / "frames" / "cam1"
    sets = [lighting_images(tmp_path / "held", every_image=True)]
    save_lighting_sets(sets, tmp_path / "sets.json")
    capsys.readouterr()
    args = ["score-lighting", str(tmp_path / "held"), str(tmp_path / "sets.json")]
    out_json = tmp_path / "scores.json"
    assert main([*args, "--model", str(model), "--json", str(out_json), "--errors"]) == 0
    text = capsys.readouterr().out
    assert re.search(r"held\s+24 images  accuracy 1\.0000  confusion \[\[8, 0, 0\]", text)
    assert "all: accuracy 1.0000 on 48 images" in text and "error:" not in text
    scores = json.loads(out_json.read_text())
    assert [s["images"] for s in scores["sets"]] == [24, 24] and scores["errors"] == []
    (frames / "000000.png").write_bytes((frames / "000002.png").read_bytes())
    assert main(["score-lighting", str(tmp_path / "held"), "--model", str(model), "--errors"]) == 0
    text = capsys.readouterr().out
    assert "all: accuracy 0.9583 on 24 images" in text
    assert (
        "error: held cam1 frame 0: insufficient called saturated (light_level 1.000, clipped -)"
        in text
    )
    assert main(["score-lighting", str(tmp_path / "nothing")]) == 2
    assert "no such dataset folder" in capsys.readouterr().err


# --- mhbench train-lighting ------------------------------------------------


def _write_lighting_dataset(root: Path, seed: int, *, training_table: bool = True) -> None:
    """A dataset of 2 cameras x 12 frames whose lighting class cycles through CLASSES."""
    rng = np.random.default_rng(seed)
    n_frames = 12
    conditions = [CLASSES[f % 3] for f in range(n_frames)]
    rows = []
    with DatasetWriter(root) as w:
        w.write_scenario_yaml("name: lit\nseed: 1\n")
        w.write_calibration(make_cameras())
        for cam in ("cam0", "cam1"):
            for f, cond in enumerate(conditions):
                image = _scene(rng, 1, cond)[0]
                w.write_frame(cam, f, image)
                rows.append(
                    {
                        "frame": f,
                        "camera": cam,
                        "condition": cond,
                        "light_level": 1.0,
                        "mean_v": float(image.max(axis=2).mean()),
                    }
                )
        lighting = w.write_table("lighting", pd.DataFrame(rows))
        for name in ("trajectories", "visibility", "events"):  # no targets
            w.write_table(name, pd.DataFrame({c.name: [] for c in TABLES[name].columns}))
        if training_table:
            table = lighting.assign(
                image=[
                    f"frames/{c}/{f:06d}.png"
                    for c, f in zip(lighting.camera, lighting.frame, strict=True)
                ]
            )
            w.write_extra("lighting_train.csv", table.to_csv(index=False).encode())
        w.finalize(seed=seed, fps=10.0, n_frames=n_frames)


def test_train_lighting_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _write_lighting_dataset(tmp_path / "a", seed=1)
    _write_lighting_dataset(tmp_path / "b", seed=2)
    _write_lighting_dataset(tmp_path / "held", seed=3, training_table=False)
    out = tmp_path / "model.json"
    args = ["train-lighting", str(tmp_path / "a"), str(tmp_path / "b"), "-o", str(out)]
    assert main([*args, "--bins", "16", "--C", "10", "--test", str(tmp_path / "held")]) == 0
    text = capsys.readouterr().out
    assert "trained on 48 images (insufficient 16, good 16, saturated 16)" in text
    assert re.search(r"held-out accuracy 1\.0000 on 24 images", text)
    model = LightingClassifier.load(out)
    assert model.bins == 16
    prov = model.provenance
    assert prov["command"] == (
        f"mhbench train-lighting {tmp_path / 'a'} {tmp_path / 'b'} -o {out} --bins 16 --C 10.0 "
        f"--test {tmp_path / 'held'}"
    )
    assert [d["images"] for d in prov["train_datasets"]] == [24, 24]
    assert prov["test_score"]["confusion"] == [[8, 0, 0], [0, 8, 0], [0, 0, 8]]


def test_train_lighting_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_dataset(tmp_path / "tiny")  # lighting.csv, but no training table
    out = tmp_path / "m.json"
    assert main(["train-lighting", str(tmp_path / "tiny"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "extras/lighting_train.csv: no lighting training table" in err and "--all-images" in err
    assert main(["train-lighting", str(tmp_path / "nothing"), "-o", str(out)]) == 2
    assert "no such dataset folder" in capsys.readouterr().err
    _write_lighting_dataset(tmp_path / "bad", seed=1)
    table = tmp_path / "bad" / "extras" / "lighting_train.csv"
    table.write_text(table.read_text().replace("saturated", "blinding"))
    assert main(["train-lighting", str(tmp_path / "bad"), "-o", str(out)]) == 2
    assert (
        "condition ['blinding']: expected one of insufficient, good, saturated"
        in capsys.readouterr().err
    )
    assert not out.exists()
