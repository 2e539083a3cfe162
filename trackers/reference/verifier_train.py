"""Training data and fitting for the person verifier (`verifier`), from generated datasets.

`collect_samples` runs the reference tracker without a verifier over a
dataset and, in every frame the detection scan runs, takes the floor points
a verifier would be asked about: the scan's detections and the targets'
positions, with the true floor points of the people, the robot arms' bases
and the moving boxes then (`object_points`; source ``truth``), each judged in the cameras where no target's box overlaps its own
(`verifier.usable_cameras`, as the tracker judges; a point no camera can
judge is left out). Each is labelled from the ground truth by what stands there
(`label_points`): ``person`` within ``PERSON_M`` of a ground-truth human,
``robot`` near a robot arm's base or under its reach, ``moving box`` near a
moving box, ``furniture`` near a static box or a piece of furniture, else
``ghost`` (where lines of sight of different objects cross). Points between
``PERSON_M`` and ``NEAR_M`` of a person are ambiguous (a detection beside a
person, half on them) and are dropped. The features of every candidate
`FeatureSpec` are taken in the same pass, so candidates are compared on the
same points.

`fit_person_verifier` fits scikit-learn's linear SVM (``LinearSVC``, classes
balanced) on standardised features; `train_verifier` is ``mhbench
train-verifier``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mhbench.errors import UserInputError

from .verifier import FeatureSpec, PersonVerifier, features, usable_cameras

__all__ = [
    "KINDS",
    "Samples",
    "collect_samples",
    "fit_person_verifier",
    "format_score",
    "label_points",
    "score_verifier",
    "train_verifier",
]

KINDS = ("person", "robot", "moving box", "furniture", "ghost")
PERSON_M = 0.3
"""A point within this of a ground-truth human's floor position is a person, metres."""
NEAR_M = 0.6
"""Points between `PERSON_M` and this of a human are ambiguous and dropped, metres."""
_OBJECT_MARGIN_M = 0.3


@dataclass(frozen=True)
class Samples:
    """Labelled floor points of one or more datasets.

    ``features``: per `FeatureSpec` kind, (n, F) float64; ``kind``: (n,) object
    names (:data:`KINDS`); ``frame``: (n,) int64; ``source``: (n,) ``"detection"``
    , ``"track"`` or ``"truth"``; ``dataset``: (n,) dataset names.
    """

    features: dict[str, np.ndarray]
    kind: np.ndarray
    frame: np.ndarray
    source: np.ndarray
    dataset: np.ndarray

    def __len__(self) -> int:
        return len(self.kind)

    @property
    def is_person(self) -> np.ndarray:
        return self.kind == "person"

    def subset(self, keep: np.ndarray) -> Samples:
        return Samples(
            {k: v[keep] for k, v in self.features.items()},
            self.kind[keep],
            self.frame[keep],
            self.source[keep],
            self.dataset[keep],
        )

    @classmethod
    def concat(cls, parts: Sequence[Samples]) -> Samples:
        keys = parts[0].features.keys()
        return cls(
            {k: np.concatenate([p.features[k] for p in parts]) for k in keys},
            *(np.concatenate([getattr(p, a) for p in parts]) for a in ("kind", "frame")),
            *(np.concatenate([getattr(p, a) for p in parts]) for a in ("source", "dataset")),
        )


def _interp_xy(keys: Sequence[Any], t: float) -> np.ndarray:
    """A moving box's floor position (2,) at ``t`` seconds (linear, held at the ends)."""
    times = [k.time_s for k in keys]
    return np.array([np.interp(t, times, [k.position[i] for k in keys]) for i in (0, 1)])


def object_points(scenario: Any, t: float) -> np.ndarray:
    """(n, 2) floor points of the robot arms' bases and the moving boxes at ``t`` seconds."""
    out = [
        np.asarray(o.position[:2], np.float64) for o in scenario.occluders if o.type == "robot_arm"
    ]
    out += [_interp_xy(o.path, t) for o in scenario.occluders if o.type == "moving_box"]
    return np.array(out).reshape(-1, 2)


def label_points(scenario: Any, people: np.ndarray, t: float, xy: np.ndarray) -> np.ndarray:
    """(k,) kind of what stands at each floor point ``xy`` (k, 2) at ``t`` seconds: see the
    module docstring; ``people`` (m, 2): the ground-truth humans' floor positions then.
    Ambiguous points are ``""``."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = np.full(len(xy), "ghost", dtype=object)
    objects: list[tuple[str, np.ndarray, float]] = []
    for o in scenario.occluders:
        if o.type == "robot_arm":
            reach = max(float(np.hypot(*o.base_size[:2])) / 2.0, o.reach_m * 0.8)
            objects.append(("robot", np.asarray(o.position, dtype=np.float64), reach))
        elif o.type == "moving_box":
            objects.append(("moving box", _interp_xy(o.path, t), float(np.hypot(*o.size[:2])) / 2))
        else:
            objects.append(("furniture", np.asarray(o.position[:2], dtype=np.float64), 0.5))
    for f in scenario.room.furniture:
        objects.append(("furniture", np.asarray(f.position, dtype=np.float64), 0.6))
    best = np.full(len(xy), np.inf)
    for name, centre, radius in objects:
        d = np.hypot(*(xy - centre).T) - radius
        hit = (d <= _OBJECT_MARGIN_M) & (d < best)
        out[hit], best[hit] = name, d[hit]
    if len(people):
        d = np.hypot(*(xy[:, None, :] - people[None, :, :]).transpose(2, 0, 1)).min(axis=1)
        out[d < NEAR_M] = ""
        out[d <= PERSON_M] = "person"
    return out


class _ScanTap:
    """Wraps the tracker's detection scan: keeps the masks and detections of the first
    (main) scan of each frame."""

    def __init__(self, scan: Any) -> None:
        self.scan = scan
        self.taken: tuple[Any, Any] | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.scan, name)

    def __call__(self, masks: Any, excluded: Any = None) -> Any:
        det = self.scan(masks, excluded)
        if self.taken is None:
            self.taken = ([np.asarray(m).copy() for m in masks], det.xy.copy())
        return det


def collect_samples(
    root: str | os.PathLike[str],
    specs: Sequence[FeatureSpec],
    *,
    every: int = 1,
    params: dict[str, Any] | None = None,
) -> Samples:
    """The labelled points of the dataset at ``root``, every ``every``-th frame, with the
    features of each of ``specs`` (see the module docstring). The tracker is the
    reference tracker with ``params`` (default: the extended preset), its verifier off,
    under the ``initial`` protocol."""
    from mhbench.dataset import Dataset
    from mhbench.scenario.loader import load_scenario
    from mhbench.tracker import SceneInfo

    from .tracker import ReferenceTracker

    ds = Dataset.open(root)
    scenario = load_scenario(Path(ds.root) / "scenario.yaml").scenario
    truth = ds.trajectories()
    frames = truth["frame"].to_numpy(dtype=np.int64)
    feet = truth[["foot_x", "foot_y"]].to_numpy(dtype=np.float64)
    by_frame = {int(f): feet[frames == f] for f in np.unique(frames)}
    tracker = ReferenceTracker.from_params(**{**(params or {}), "verifier__model": "off"})
    scene = SceneInfo.from_dataset(ds.root)
    tracker.reset(scene)
    tap = _ScanTap(tracker.scan_)
    tracker.scan_ = tap
    rows: dict[str, list[Any]] = {"kind": [], "frame": [], "source": []}
    feats: dict[str, list[np.ndarray]] = {s.kind: [] for s in specs}
    for frame in ds.multiview_frames():
        tap.taken = None
        tracker.step(frame)
        if tap.taken is None or frame.index % every:
            continue
        masks, det_xy = tap.taken
        track_xy = (
            tracker.tracks_.bank.estimate()[:, :2] if len(tracker.tracks_) else np.zeros((0, 2))
        )
        people = by_frame.get(frame.index, np.zeros((0, 2)))
        things = object_points(scenario, frame.time)
        xy = np.concatenate([det_xy, track_xy, people, things])
        source = ["detection"] * len(det_xy) + ["track"] * len(track_xy)
        source += ["truth"] * (len(people) + len(things))
        kind = label_points(scenario, people, frame.time, xy)
        # judged as the tracker judges: in the cameras no target is in the way of, where some
        usable = [usable_cameras(s, tracker.cameras_, xy, track_xy) for s in specs]
        keep = (kind != "") & np.all([u.any(axis=1) for u in usable], axis=0)
        if not keep.any():
            continue
        images = [frame.images[n] for n in tracker.camera_names_]
        for s, u in zip(specs, usable, strict=True):
            feats[s.kind].append(features(s, tracker.cameras_, masks, images, xy[keep], u[keep]))
        rows["kind"] += kind[keep].tolist()
        rows["frame"] += [frame.index] * int(keep.sum())
        rows["source"] += [src for src, k in zip(source, keep, strict=True) if k]
    n = len(rows["kind"])
    return Samples(
        {s.kind: np.concatenate(feats[s.kind]) if n else np.zeros((0, s.size)) for s in specs},
        np.asarray(rows["kind"], dtype=object),
        np.asarray(rows["frame"], dtype=np.int64),
        np.asarray(rows["source"], dtype=object),
        np.full(n, Path(ds.root).name, dtype=object),
    )


def fit_person_verifier(
    feats: np.ndarray,
    is_person: np.ndarray,
    spec: FeatureSpec,
    *,
    C: float = 1.0,
    provenance: dict[str, Any] | None = None,
) -> PersonVerifier:
    """A `PersonVerifier` fitted on (n, F) ``feats`` and (n,) bool ``is_person``: features
    standardised (constant ones get scale 1), then ``sklearn.svm.LinearSVC`` with both
    classes weighed equally (``class_weight="balanced"``), seeded."""
    from sklearn.svm import LinearSVC

    X = np.asarray(feats, dtype=np.float64)
    y = np.asarray(is_person, dtype=bool)
    if len(np.unique(y)) < 2:
        raise UserInputError(
            "train-verifier: the training points must include persons and non-persons "
            f"(got {int(y.sum())} persons of {len(y)})"
        )
    mean = X.mean(axis=0)
    scale = X.std(axis=0)
    scale = np.where(scale > 1e-12, scale, 1.0)
    svm = LinearSVC(C=C, class_weight="balanced", random_state=0, max_iter=20000)
    svm.fit((X - mean) / scale, y)
    info = {**(provenance or {}), "C": C, "n_samples": len(y), "n_persons": int(y.sum())}
    return PersonVerifier(spec, mean, scale, svm.coef_[0].copy(), float(svm.intercept_[0]), info)


def score_verifier(model: PersonVerifier, samples: Samples) -> dict[str, Any]:
    """Accuracy of ``model`` on ``samples``: per kind, how many points and how many were
    taken for persons; overall accuracy and balanced accuracy (mean of the person and
    non-person recalls)."""
    said = model.decision(samples.features[model.spec.kind]) > 0
    by_kind = {
        k: {"n": int((samples.kind == k).sum()), "person": int(said[samples.kind == k].sum())}
        for k in KINDS
        if (samples.kind == k).any()
    }
    truth = samples.is_person
    recall = [float(np.mean(said[truth] == truth[truth])) if truth.any() else float("nan")]
    recall.append(float(np.mean(~said[~truth])) if (~truth).any() else float("nan"))
    return {
        "n": len(samples),
        "accuracy": float(np.mean(said == truth)) if len(samples) else float("nan"),
        "balanced_accuracy": float(np.nanmean(recall)),
        "by_kind": by_kind,
    }


def format_score(score: dict[str, Any]) -> str:
    """`score_verifier`'s result as a small table: per kind, points and taken for persons."""
    lines = ["| kind | points | taken for a person | share |", "|---|---|---|---|"]
    for kind, row in score["by_kind"].items():
        share = row["person"] / row["n"] if row["n"] else float("nan")
        lines.append(f"| {kind} | {row['n']} | {row['person']} | {share:.3f} |")
    lines.append(
        f"accuracy {score['accuracy']:.4f}, balanced accuracy {score['balanced_accuracy']:.4f}"
    )
    return "\n".join(lines)


def _sources(datasets: Sequence[str | os.PathLike[str]]) -> list[dict[str, str]]:
    """Each dataset's path and manifest sha256, for a model's provenance."""
    from mhbench.dataset.truth import manifest_sha256

    return [{"path": str(d), "manifest_sha256": manifest_sha256(d)} for d in datasets]


def train_verifier(
    datasets: Sequence[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    *,
    spec: FeatureSpec,
    C: float = 1.0,
    test: Sequence[str | os.PathLike[str]] = (),
    every: int = 1,
    command: str = "",
) -> tuple[PersonVerifier, dict[str, Any], dict[str, Any] | None]:
    """``mhbench train-verifier``: collect the points of ``datasets``, fit, score on the
    ``test`` datasets, write the model JSON; returns the model and the training and
    held-out scores (`score_verifier`)."""
    if not datasets:
        raise UserInputError("train-verifier: give at least one training dataset")
    train = Samples.concat([collect_samples(d, [spec], every=every) for d in datasets])
    sources = _sources(datasets)
    counts = {k: int((train.kind == k).sum()) for k in KINDS}
    model = fit_person_verifier(
        train.features[spec.kind],
        train.is_person,
        spec,
        C=C,
        provenance={"command": command, "train_datasets": sources, "kind_counts": counts},
    )
    train_score = score_verifier(model, train)
    test_score = None
    info = {**model.provenance, "train_score": train_score}
    if test:
        held = Samples.concat([collect_samples(d, [spec], every=every) for d in test])
        test_score = score_verifier(model, held)
        info["test_datasets"] = _sources(test)
        info["test_score"] = test_score
    model = PersonVerifier(model.spec, model.mean, model.scale, model.coef, model.intercept, info)
    model.save(output)
    return model, train_score, test_score
