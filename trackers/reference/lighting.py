"""Lighting classifier of the reference tracker (paper §4.1-4.2).

Each camera image is reduced to an N-bin normalised histogram of its HSV
value channel V (§4.1 steps 1-2); a multi-class linear SVM (Crammer and
Singer, 2001, as in §4.1) maps it to one of three lighting classes,
``insufficient``, ``good`` or ``saturated`` (§4.2). The model is plain arrays
(weights, intercepts, class names, bin count) in a JSON file, so prediction
needs numpy only; scikit-learn is imported by :func:`fit_lighting_classifier`
alone. The shipped model is ``data/lighting_svm.json``
(:meth:`LightingClassifier.default`); ``mhbench train-lighting`` makes one
(:func:`train_lighting`) and ``mhbench score-lighting`` scores one
(:func:`evaluate_lighting`), see ``docs/lighting-classifier.md``.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mhbench.dataset.tables import CONDITIONS
from mhbench.errors import UserInputError
from mhbench.trackers.common.scratch import scratch

__all__ = [
    "CLASSES",
    "DEFAULT_BINS",
    "DEFAULT_C",
    "IMAGES_FORMAT",
    "MODEL_FORMAT",
    "LightingClassifier",
    "LightingEvaluation",
    "LightingImages",
    "LightingScore",
    "TrainReport",
    "confusion_matrix",
    "evaluate_lighting",
    "fit_lighting_classifier",
    "format_confusion",
    "lighting_images",
    "load_lighting_sets",
    "read_lighting_sources",
    "sample_lighting_images",
    "save_lighting_sets",
    "score_lighting",
    "stratified_sample",
    "train_lighting",
    "v_counts",
    "v_histograms",
]

#: The lighting classes of §4.1, in this order in confusion matrices.
CLASSES: tuple[str, ...] = CONDITIONS
#: Histogram bins N when none is given (the paper does not state its N).
DEFAULT_BINS = 32
#: SVM regularisation C when none is given (leave-one-seed-out choice, docs/lighting-classifier.md).
DEFAULT_C = 100.0
#: ``format`` field of a model file; ``version`` is :data:`_VERSION`.
MODEL_FORMAT = "mhbench-lighting-svm"
_VERSION = 1
#: The feature settings this module implements; a model file must state the same.
_FEATURES = {"channel": "hsv_v", "value_range": [0, 256], "normalisation": "sum_to_one"}
_TRAIN_TABLE = "extras/lighting_train.csv"


def v_counts(
    images: np.ndarray, bins: int = DEFAULT_BINS, mask: np.ndarray | None = None
) -> np.ndarray:
    """Pixel counts of the V-channel histograms, before normalisation (see :func:`v_histograms`).

    Returns (n, bins) int64: how many counted pixels of each image fall in each bin.
    """
    if not isinstance(bins, int | np.integer) or not 1 <= bins <= 256:
        raise UserInputError(f"histogram bins: expected an integer in 1..256, got {bins!r}")
    arr = np.asarray(images)
    if arr.dtype != np.uint8 or arr.ndim not in (3, 4) or arr.shape[-1] != 3:
        raise UserInputError(
            "lighting features: expected (n, H, W, 3) or (H, W, 3) uint8 BGR images, "
            f"got shape {arr.shape} and dtype {arr.dtype}"
        )
    if arr.ndim == 3:
        arr = arr[None]
    import cv2

    masks = None
    if mask is not None:
        m = np.asarray(mask)
        if m.dtype != bool or m.shape not in (arr.shape[1:3], arr.shape[:3]):
            raise UserInputError(
                f"lighting features: mask must be bool of shape {arr.shape[1:3]} or "
                f"{arr.shape[:3]}, got shape {m.shape} and dtype {m.dtype}"
            )
        masks = np.broadcast_to(m, arr.shape[:3]).astype(np.uint8)
    group = (np.arange(256) * int(bins)) >> 8  # value -> bin
    counts = np.zeros((arr.shape[0], bins), dtype=np.int64)
    planes = [scratch(f"v_counts {i}", arr.shape[1:3], np.uint8) for i in range(4)]
    # OpenCV passes: 8x less CPU than numpy's max + bincount; into scratch planes, as the
    # tracker's lighting module then took 2.0 against 2.4 ms a frame of 4 cameras
    for k, image in enumerate(arr):
        b, g, r = cv2.split(np.ascontiguousarray(image), planes[:3])
        v = cv2.max(cv2.max(b, g, dst=planes[3]), r, dst=planes[3])  # HSV value (8-bit)
        hist = cv2.calcHist([v], [0], None if masks is None else masks[k], [256], [0, 256])
        counts[k] = np.bincount(group, weights=hist.ravel(), minlength=bins).round()
    return counts


def _normalise(counts: np.ndarray) -> np.ndarray:
    totals = counts.sum(axis=1, keepdims=True)
    if np.any(totals == 0):
        empty = np.flatnonzero(totals[:, 0] == 0).tolist()
        raise UserInputError(f"lighting features: the mask selects no pixel of image(s) {empty}")
    return counts / totals


def v_histograms(
    images: np.ndarray, bins: int = DEFAULT_BINS, mask: np.ndarray | None = None
) -> np.ndarray:
    """N-bin normalised histograms of the V channel (§4.1 steps 1-2), one per image.

    ``images``: (n, H, W, 3) or (H, W, 3) uint8 BGR. V is OpenCV's HSV value
    for 8-bit images, ``max(B, G, R)`` in 0..255; bin ``k`` holds the values
    ``v`` with ``floor(v * bins / 256) == k`` (equal widths of ``256 / bins``
    when ``bins`` divides 256). ``mask``: optional (H, W) or (n, H, W) bool,
    the pixels that count (e.g. a region around the targets, §4.3).
    Returns (n, bins) float64, each row summing to 1 over the counted pixels
    (:func:`v_counts` divided by each image's total).
    """
    return _normalise(v_counts(images, bins, mask))


@dataclass(frozen=True)
class LightingClassifier:
    """A linear multi-class SVM over V histograms: class ``argmax_k(coef[k] . h + intercept[k])``.

    Attributes:
        coef: (K, bins) float64, one weight row per class.
        intercept: (K,) float64.
        classes: the K class names, in the order of the rows.
        bins: histogram bins N of the features.
        provenance: how the model was made (command line, datasets and their
            manifest sha256, training settings and accuracy); free-form JSON.
    """

    coef: np.ndarray
    intercept: np.ndarray
    classes: tuple[str, ...]
    bins: int
    provenance: Mapping[str, Any] = field(default_factory=dict)

    def features(self, images: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """(n, bins) V histograms of ``images`` with this model's bins (:func:`v_histograms`)."""
        return v_histograms(images, self.bins, mask)

    def decision_function(self, features: np.ndarray) -> np.ndarray:
        """(n, K) class scores of (n, bins) histograms (the SVM's ``decision_function``)."""
        h = np.asarray(features, dtype=np.float64)
        if h.ndim != 2 or h.shape[1] != self.bins:
            raise UserInputError(
                f"lighting classifier: expected (n, {self.bins}) histograms, got shape {h.shape}"
            )
        return h @ self.coef.T + self.intercept

    def predict_features(self, features: np.ndarray) -> np.ndarray:
        """(n,) class names of (n, bins) histograms."""
        return np.asarray(self.classes)[np.argmax(self.decision_function(features), axis=1)]

    def predict(self, images: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """(n,) class names of (n, H, W, 3) uint8 BGR images (or one (H, W, 3) image: shape (1,))."""
        return self.predict_features(self.features(images, mask))

    def to_json(self) -> dict[str, Any]:
        """The model as plain JSON data (floats written exactly; read with :meth:`from_json`)."""
        return {
            "format": MODEL_FORMAT,
            "version": _VERSION,
            "features": {**_FEATURES, "bins": self.bins},
            "classes": list(self.classes),
            "coef": self.coef.tolist(),
            "intercept": self.intercept.tolist(),
            "provenance": dict(self.provenance),
        }

    @classmethod
    def from_json(cls, data: Any, source: str = "model") -> LightingClassifier:
        """Parse :meth:`to_json` data; :class:`UserInputError` names ``source`` and the field."""
        if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
            raise UserInputError(
                f"{source}: not a lighting model (expected format {MODEL_FORMAT!r})"
            )
        if data.get("version") != _VERSION:
            raise UserInputError(
                f"{source}: version: expected {_VERSION}, got {data.get('version')!r}"
            )
        feats = data.get("features")
        if not isinstance(feats, dict) or {k: feats.get(k) for k in _FEATURES} != _FEATURES:
            raise UserInputError(
                f"{source}: features: expected {_FEATURES} plus bins, got {feats!r}"
            )
        bins = feats.get("bins")
        if not isinstance(bins, int) or isinstance(bins, bool) or not 1 <= bins <= 256:
            raise UserInputError(
                f"{source}: features.bins: expected an integer in 1..256, got {bins!r}"
            )
        classes = data.get("classes")
        if (
            not isinstance(classes, list)
            or len(classes) < 2
            or not all(isinstance(c, str) and c for c in classes)
            or len(set(classes)) != len(classes)
        ):
            raise UserInputError(
                f"{source}: classes: expected 2 or more distinct names, got {classes!r}"
            )
        k = len(classes)
        coef = _float_array(data.get("coef"), (k, bins), f"{source}: coef")
        intercept = _float_array(data.get("intercept"), (k,), f"{source}: intercept")
        provenance = data.get("provenance", {})
        if not isinstance(provenance, dict):
            raise UserInputError(f"{source}: provenance: expected a mapping")
        return cls(coef, intercept, tuple(classes), bins, provenance)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model JSON to ``path`` atomically."""
        from mhbench.files import write_json_file

        write_json_file(path, self.to_json())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> LightingClassifier:
        """Read a model JSON file written by :meth:`save`."""
        from mhbench.files import read_json_file

        return cls.from_json(read_json_file(path, "lighting model"), str(Path(path)))

    @classmethod
    def default(cls) -> LightingClassifier:
        """The model shipped with mhbench (``data/lighting_svm.json``, see docs/lighting-classifier.md)."""
        ref = (
            resources.files(__package__ or "mhbench.trackers.reference")
            / "data"
            / "lighting_svm.json"
        )
        with resources.as_file(ref) as p:
            return cls.load(p)


def _float_array(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise UserInputError(f"{what}: expected numbers of shape {shape}") from None
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise UserInputError(
            f"{what}: expected finite numbers of shape {shape}, got shape {arr.shape}"
        )
    return arr


def fit_lighting_classifier(
    features: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    *,
    C: float = DEFAULT_C,
    balanced: bool = False,
    provenance: Mapping[str, Any] | None = None,
) -> LightingClassifier:
    """Train the Crammer-Singer multi-class linear SVM (§4.1) on (n, bins) histograms.

    scikit-learn's ``LinearSVC(multi_class="crammer_singer", random_state=0)``;
    every image weighs the same, or with ``balanced`` every class (weights
    inversely proportional to class frequency). Rows of the model follow
    :data:`CLASSES` order (then any other label, sorted). ``provenance`` is
    stored with the model, completed with ``C``, the class weighting, the
    scikit-learn version and whether the solver converged.
    """
    import sklearn
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.svm import LinearSVC

    X = np.asarray(features, dtype=np.float64)
    y = np.asarray(labels, dtype=str)
    if X.ndim != 2 or len(X) != len(y) or len(X) == 0:
        raise UserInputError(
            f"lighting training: expected (n, bins) features and n labels, got {X.shape} and {y.shape}"
        )
    if not (math.isfinite(C) and C > 0):
        raise UserInputError(f"lighting training: C must be a positive number, got {C}")
    found = set(y.tolist())
    if len(found) < 2:
        raise UserInputError(
            f"lighting training: need images of 2 or more classes, got only {sorted(found)}"
        )
    svm = LinearSVC(
        multi_class="crammer_singer",
        C=C,
        class_weight="balanced" if balanced else None,
        max_iter=100_000,
        random_state=0,
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        svm.fit(X, y)
    converged = not any(issubclass(w.category, ConvergenceWarning) for w in caught)
    learned = [str(c) for c in svm.classes_]
    coef, intercept = np.asarray(svm.coef_, np.float64), np.asarray(svm.intercept_, np.float64)
    if len(learned) == 2:  # sklearn keeps one row w for two classes: class 1 iff w.h + b > 0
        coef, intercept = np.vstack([-coef[0], coef[0]]), np.array([-intercept[0], intercept[0]])
    order = sorted(range(len(learned)), key=lambda i: _class_rank(learned[i]))
    info = {
        **(provenance or {}),
        "C": C,
        "class_weight": "balanced" if balanced else None,
        "solver": "sklearn.svm.LinearSVC(multi_class='crammer_singer', random_state=0)",
        "sklearn_version": sklearn.__version__,
        "converged": converged,
    }
    return LightingClassifier(
        coef[order], intercept[order], tuple(learned[i] for i in order), X.shape[1], info
    )


def _class_rank(name: str) -> tuple[int, str]:
    return (CLASSES.index(name) if name in CLASSES else len(CLASSES), name)


def confusion_matrix(
    truth: Sequence[str] | np.ndarray,
    predicted: Sequence[str] | np.ndarray,
    classes: Sequence[str] = CLASSES,
) -> np.ndarray:
    """(K, K) int counts: row = true class, column = predicted class, in ``classes`` order."""
    index = {c: i for i, c in enumerate(classes)}
    t, p = np.asarray(truth, dtype=str), np.asarray(predicted, dtype=str)
    unknown = sorted((set(t.tolist()) | set(p.tolist())) - set(index))
    if unknown:
        raise UserInputError(f"confusion matrix: classes {unknown} are not in {list(classes)}")
    out = np.zeros((len(classes), len(classes)), dtype=np.int64)
    np.add.at(out, ([index[c] for c in t], [index[c] for c in p]), 1)
    return out


def format_confusion(matrix: np.ndarray, classes: Sequence[str] = CLASSES) -> str:
    """A plain-text table of a confusion matrix (rows true, columns predicted) with recall per row."""
    width = max(len(c) for c in (*classes, "true \\ predicted")) + 2
    lines = [
        "true \\ predicted".ljust(width)
        + "".join(c.rjust(width) for c in classes)
        + "recall".rjust(9)
    ]
    for c, row in zip(classes, matrix, strict=True):
        recall = f"{row[classes.index(c)] / row.sum():.3f}" if row.sum() else "-"
        lines.append(c.ljust(width) + "".join(str(v).rjust(width) for v in row) + recall.rjust(9))
    return "\n".join(lines)


@dataclass(frozen=True)
class LightingImages:
    """Labelled V histograms read from one dataset (or from a held-out set file).

    Attributes:
        name: the dataset folder's name.
        manifest_sha256: sha256 of its ``manifest.json`` (identifies every file).
        table: the table the labels came from, dataset-relative.
        counts: (n, bins) int64 V-histogram pixel counts (:func:`v_counts`).
        labels: (n,) str lighting classes.
        light_level: (n,) float64 the ground truth's relative light power of each image.
        cameras: (n,) str camera of each image.
        frames: (n,) int64 frame of each image.
        clipped: (n,) float64 the ground truth's clipped share of the empty view
            (nan where the table has none, e.g. Workbench renders).
    """

    name: str
    manifest_sha256: str
    table: str
    counts: np.ndarray
    labels: np.ndarray
    light_level: np.ndarray
    cameras: np.ndarray
    frames: np.ndarray
    clipped: np.ndarray

    @property
    def features(self) -> np.ndarray:
        """(n, bins) float64 normalised V histograms (:func:`v_histograms` of the images)."""
        return _normalise(self.counts)

    def subset(self, index: np.ndarray) -> LightingImages:
        """The images at ``index`` (an int or bool index array), same dataset."""
        return LightingImages(
            self.name,
            self.manifest_sha256,
            self.table,
            self.counts[index],
            self.labels[index],
            self.light_level[index],
            self.cameras[index],
            self.frames[index],
            self.clipped[index],
        )


def lighting_images(
    dataset: str | os.PathLike[str], bins: int = DEFAULT_BINS, *, every_image: bool = False
) -> LightingImages:
    """Histograms and labels of a dataset's training images (``extras/lighting_train.csv``),
    or of every image of ``ground_truth/lighting.csv`` with ``every_image``.

    Raises :class:`UserInputError` when the dataset has no such table, or a
    row names a class other than :data:`CLASSES` or an image that is missing.
    """
    import pandas as pd

    from mhbench.dataset import Dataset
    from mhbench.dataset.manifest import sha256_file

    ds = Dataset.open(dataset)
    if every_image:
        table = "ground_truth/lighting.csv"
        if not (ds.root / table).is_file():
            raise UserInputError(
                f"{ds.root / table}: no lighting labels in this dataset "
                "(generate it with outputs.lighting: true)"
            )
        rows = ds.lighting()
    else:
        table = _TRAIN_TABLE
        path = ds.root / table
        if not path.is_file():
            raise UserInputError(
                f"{path}: no lighting training table in this dataset (scenarios with "
                "outputs.lighting_train_per_class write it, e.g. lighting-train); "
                "pass --all-images to use every image of ground_truth/lighting.csv"
            )
        rows = pd.read_csv(path, dtype={"camera": str, "condition": str})
        missing = {"camera", "frame", "condition", "light_level"} - set(rows.columns)
        if missing:
            raise UserInputError(f"{path}: missing column(s) {sorted(missing)}")
    bad = sorted(set(rows["condition"].astype(str)) - set(CLASSES))
    if bad:
        raise UserInputError(
            f"{ds.root / table}: condition {bad}: expected one of {', '.join(CLASSES)}"
        )
    if len(rows) == 0:
        raise UserInputError(f"{ds.root / table}: no rows")
    counts = np.empty((len(rows), bins), dtype=np.int64)
    for i, (camera, frame) in enumerate(zip(rows["camera"], rows["frame"], strict=True)):
        counts[i] = v_counts(ds.read_frame(str(camera), int(frame)), bins)[0]
    clipped = rows["clipped"] if "clipped" in rows.columns else np.full(len(rows), np.nan)
    return LightingImages(
        name=ds.root.resolve().name,
        manifest_sha256=sha256_file(ds.root / "manifest.json"),
        table=table,
        counts=counts,
        labels=rows["condition"].to_numpy(dtype=str),
        light_level=rows["light_level"].to_numpy(dtype=np.float64),
        cameras=rows["camera"].to_numpy(dtype=str),
        frames=rows["frame"].to_numpy(dtype=np.int64),
        clipped=np.asarray(clipped, dtype=np.float64),
    )


@dataclass(frozen=True)
class LightingScore:
    """Accuracy of a model on labelled images: ``confusion`` (K, K) rows true, in ``classes`` order."""

    n_images: int
    accuracy: float
    confusion: np.ndarray
    classes: tuple[str, ...]

    @property
    def recall(self) -> dict[str, float]:
        """Per class: the share of its images classified as it (nan for a class with none)."""
        rows = self.confusion.sum(axis=1)
        return {
            c: float(self.confusion[i, i] / rows[i]) if rows[i] else math.nan
            for i, c in enumerate(self.classes)
        }

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data: images, accuracy, recall per class, confusion matrix."""
        return {
            "images": self.n_images,
            "accuracy": self.accuracy,
            "recall": {k: (None if math.isnan(v) else v) for k, v in self.recall.items()},
            "confusion": self.confusion.tolist(),
            "confusion_classes": list(self.classes),
        }


def score_lighting(model: LightingClassifier, sets: Sequence[LightingImages]) -> LightingScore:
    """Accuracy and confusion matrix of ``model`` over every image of ``sets``."""
    truth = np.concatenate([s.labels for s in sets])
    predicted = model.predict_features(np.vstack([s.features for s in sets]))
    classes = tuple(
        sorted(set(CLASSES) | set(model.classes) | set(truth.tolist()), key=_class_rank)
    )
    return LightingScore(
        n_images=len(truth),
        accuracy=float(np.mean(truth == predicted)),
        confusion=confusion_matrix(truth, predicted, classes),
        classes=classes,
    )


#: ``format`` field of a file of labelled histograms (:func:`save_lighting_sets`).
IMAGES_FORMAT = "mhbench-lighting-images"
_IMAGES_VERSION = 1
_ROW = ("camera", "frame", "condition", "light_level", "clipped", "counts")


def stratified_sample(labels: np.ndarray, per_class: int, rng: np.random.Generator) -> np.ndarray:
    """(m,) int64 sorted positions of at most ``per_class`` images of each class of
    ``labels`` (n,), drawn without replacement by ``rng`` (all of a class that has fewer)."""
    if per_class < 0:
        raise UserInputError(f"lighting sample: per_class must be >= 0, got {per_class}")
    keep: list[int] = []
    for c in sorted(set(labels.tolist()), key=_class_rank):
        where = np.flatnonzero(labels == c)
        keep += rng.choice(where, size=min(per_class, len(where)), replace=False).tolist()
    return np.sort(np.asarray(keep, dtype=np.int64))


def sample_lighting_images(
    images: LightingImages, per_class: int, rng: np.random.Generator
) -> LightingImages:
    """At most ``per_class`` images of each class of ``images`` (:func:`stratified_sample`),
    in their original order."""
    return images.subset(stratified_sample(images.labels, per_class, rng))


def save_lighting_sets(
    sets: Sequence[LightingImages],
    path: str | os.PathLike[str],
    provenance: Mapping[str, Any] | None = None,
) -> None:
    """Write labelled histograms (e.g. a held-out set) to a JSON file, one line per image.

    The file keeps each set's dataset name, manifest sha256 and label table,
    and per image its camera, frame, condition, light level, clipped share
    (null where unknown) and V-histogram pixel counts, so the features are
    exactly those of the images. :func:`load_lighting_sets` reads it.
    """
    from mhbench.dataset.atomic import atomic_write_bytes

    if not sets:
        raise UserInputError("lighting sets: nothing to write")
    bins = {s.counts.shape[1] for s in sets}
    if len(bins) != 1:
        raise UserInputError(
            f"lighting sets: every set must have the same bins, got {sorted(bins)}"
        )
    head = {
        "format": IMAGES_FORMAT,
        "version": _IMAGES_VERSION,
        "bins": bins.pop(),
        "row": list(_ROW),
        "provenance": dict(provenance or {}),
    }
    parts = [json.dumps(head, indent=1, allow_nan=False)[:-2] + ',\n "sets": [']
    for i, s in enumerate(sets):
        meta = {"name": s.name, "manifest_sha256": s.manifest_sha256, "table": s.table}
        rows = [
            json.dumps(
                [str(cam), int(f), str(c), float(lv), None if math.isnan(cl) else float(cl), h],
                separators=(",", ":"),
                allow_nan=False,
            )
            for cam, f, c, lv, cl, h in zip(
                s.cameras,
                s.frames,
                s.labels,
                s.light_level,
                s.clipped,
                s.counts.tolist(),
                strict=True,
            )
        ]
        body = ",\n   ".join(rows)
        tail = "," if i < len(sets) - 1 else ""
        parts.append(f'  {json.dumps(meta)[:-1]}, "images": [\n   {body}\n  ]}}{tail}')
    parts.append(" ]\n}\n")
    atomic_write_bytes(Path(path), "\n".join(parts).encode("utf-8"))


def load_lighting_sets(path: str | os.PathLike[str]) -> list[LightingImages]:
    """Read a file written by :func:`save_lighting_sets`: one :class:`LightingImages` per set."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserInputError(f"{p}: no such lighting images file") from None
    except json.JSONDecodeError as e:
        raise UserInputError(f"{p}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from None
    if not isinstance(data, dict) or data.get("format") != IMAGES_FORMAT:
        raise UserInputError(f"{p}: not a lighting images file (expected format {IMAGES_FORMAT!r})")
    if data.get("version") != _IMAGES_VERSION or data.get("row") != list(_ROW):
        raise UserInputError(
            f"{p}: version/row: expected {_IMAGES_VERSION} and {list(_ROW)}, "
            f"got {data.get('version')!r} and {data.get('row')!r}"
        )
    bins = data.get("bins")
    if not isinstance(bins, int) or isinstance(bins, bool) or not 1 <= bins <= 256:
        raise UserInputError(f"{p}: bins: expected an integer in 1..256, got {bins!r}")
    sets = data.get("sets")
    if not isinstance(sets, list) or not sets:
        raise UserInputError(f"{p}: sets: expected a non-empty list")
    out = []
    for i, entry in enumerate(sets):
        where = f"{p}: sets[{i}]"
        if not isinstance(entry, dict) or not all(
            isinstance(entry.get(k), str) for k in ("name", "manifest_sha256", "table")
        ):
            raise UserInputError(f"{where}: expected name, manifest_sha256 and table strings")
        rows = entry.get("images")
        if not isinstance(rows, list) or not rows:
            raise UserInputError(f"{where}.images: expected a non-empty list of rows")
        for j, r in enumerate(rows):
            if (
                not isinstance(r, list)
                or len(r) != len(_ROW)
                or not isinstance(r[0], str)
                or r[2] not in CLASSES
                or not isinstance(r[5], list)
                or len(r[5]) != bins
            ):
                raise UserInputError(
                    f"{where}.images[{j}]: expected [camera, frame, condition in "
                    f"{list(CLASSES)}, light_level, clipped, {bins} counts], got {r!r}"[:300]
                )
        try:
            counts = np.array([r[5] for r in rows], dtype=np.int64)
            frames = np.array([r[1] for r in rows], dtype=np.int64)
            level = np.array([r[3] for r in rows], dtype=np.float64)
            clipped = np.array([math.nan if r[4] is None else r[4] for r in rows], np.float64)
        except (TypeError, ValueError):
            raise UserInputError(
                f"{where}.images: frame, levels and counts must be numbers"
            ) from None
        if np.any(counts < 0) or np.any(counts.sum(axis=1) == 0):
            raise UserInputError(f"{where}.images: counts must be >= 0 and not all zero")
        out.append(
            LightingImages(
                name=entry["name"],
                manifest_sha256=entry["manifest_sha256"],
                table=entry["table"],
                counts=counts,
                labels=np.array([r[2] for r in rows], dtype=str),
                light_level=level,
                cameras=np.array([r[0] for r in rows], dtype=str),
                frames=frames,
                clipped=clipped,
            )
        )
    return out


def read_lighting_sources(
    sources: Sequence[str | os.PathLike[str]], bins: int = DEFAULT_BINS
) -> list[LightingImages]:
    """Every image of each source: a dataset folder (its ``ground_truth/lighting.csv``)
    or a file of :func:`save_lighting_sets` (each of its sets)."""
    out: list[LightingImages] = []
    for src in sources:
        if Path(src).is_file():
            sets = load_lighting_sets(src)
            if sets[0].counts.shape[1] != bins:
                raise UserInputError(
                    f"{src}: bins: the file has {sets[0].counts.shape[1]}, the model {bins}"
                )
            out += sets
        else:
            out.append(lighting_images(src, bins, every_image=True))
    return out


@dataclass(frozen=True)
class LightingEvaluation:
    """A model scored on image sets: ``scores[i]`` of ``sets[i]``, ``total`` over all of them.

    ``predicted[i]``: (n_i,) the model's class of each image of ``sets[i]``.
    """

    sets: tuple[LightingImages, ...]
    predicted: tuple[np.ndarray, ...]
    scores: tuple[LightingScore, ...]
    total: LightingScore

    def errors(self) -> list[dict[str, Any]]:
        """One record per misclassified image: dataset, camera, frame, truth, predicted,
        light level and clipped share (None where unknown)."""
        out = []
        for s, pred in zip(self.sets, self.predicted, strict=True):
            for i in np.flatnonzero(s.labels != pred):
                out.append(
                    {
                        "dataset": s.name,
                        "camera": str(s.cameras[i]),
                        "frame": int(s.frames[i]),
                        "truth": str(s.labels[i]),
                        "predicted": str(pred[i]),
                        "light_level": float(s.light_level[i]),
                        "clipped": None if math.isnan(s.clipped[i]) else float(s.clipped[i]),
                    }
                )
        return out

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data: the total score, each set's name, sha256 and score, every error."""
        return {
            "total": self.total.to_json(),
            "sets": [
                {"name": s.name, "manifest_sha256": s.manifest_sha256, **sc.to_json()}
                for s, sc in zip(self.sets, self.scores, strict=True)
            ],
            "errors": self.errors(),
        }


def evaluate_lighting(
    model: LightingClassifier, sets: Sequence[LightingImages]
) -> LightingEvaluation:
    """``mhbench score-lighting``: ``model``'s accuracy and confusion matrix on each set and on all."""
    if not sets:
        raise UserInputError("score-lighting: give at least one dataset")
    predicted = tuple(model.predict_features(s.features) for s in sets)
    scores = tuple(score_lighting(model, [s]) for s in sets)
    total = score_lighting(model, sets)
    scores = tuple(_on_classes(sc, total.classes) for sc in scores)  # one class order
    return LightingEvaluation(tuple(sets), predicted, scores, total)


def _on_classes(score: LightingScore, classes: tuple[str, ...]) -> LightingScore:
    if score.classes == classes:
        return score
    out = np.zeros((len(classes), len(classes)), dtype=np.int64)
    idx = [classes.index(c) for c in score.classes]
    out[np.ix_(idx, idx)] = score.confusion
    return LightingScore(score.n_images, score.accuracy, out, classes)


@dataclass(frozen=True)
class TrainReport:
    """What :func:`train_lighting` made: the model, its training and held-out scores."""

    model: LightingClassifier
    train: LightingScore
    test: LightingScore | None


def _sources(sets: Sequence[LightingImages], paths: Sequence[str | os.PathLike[str]]) -> list[dict]:
    return [
        {
            "path": str(p),
            "name": s.name,
            "manifest_sha256": s.manifest_sha256,
            "table": s.table,
            "images": len(s.labels),
        }
        for s, p in zip(sets, paths, strict=True)
    ]


def train_lighting(
    datasets: Sequence[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    *,
    bins: int = DEFAULT_BINS,
    C: float = DEFAULT_C,
    balanced: bool = False,
    test: Sequence[str | os.PathLike[str]] = (),
    every_image: bool = False,
    command: str = "",
) -> TrainReport:
    """``mhbench train-lighting``: train on ``datasets``, score on ``test``, write the model JSON.

    Training images: each dataset's ``extras/lighting_train.csv`` (every
    image of ``ground_truth/lighting.csv`` with ``every_image``); held-out
    images: every image of each ``test`` dataset. ``bins``, ``C`` and
    ``balanced`` as in :func:`v_histograms` and :func:`fit_lighting_classifier`. ``command`` (the command
    line that made the model) and both scores go into the model's provenance.
    """
    if not datasets:
        raise UserInputError("train-lighting: give at least one training dataset")
    train_sets = [lighting_images(d, bins, every_image=every_image) for d in datasets]
    test_sets = [lighting_images(d, bins, every_image=True) for d in test]
    labels = np.concatenate([s.labels for s in train_sets])
    counts = {c: int(np.sum(labels == c)) for c in sorted(set(labels.tolist()), key=_class_rank)}
    provenance = {
        "command": command,
        "train_datasets": _sources(train_sets, datasets),
        "class_counts": counts,
    }
    model = fit_lighting_classifier(
        np.vstack([s.features for s in train_sets]),
        labels,
        C=C,
        balanced=balanced,
        provenance=provenance,
    )
    train = score_lighting(model, train_sets)
    scored = score_lighting(model, test_sets) if test_sets else None
    info = {**model.provenance, "train_score": train.to_json()}
    if scored is not None:
        info.update(test_datasets=_sources(test_sets, test), test_score=scored.to_json())
    model = LightingClassifier(model.coef, model.intercept, model.classes, model.bins, info)
    model.save(output)
    return TrainReport(model, train, scored)
