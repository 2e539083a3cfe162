"""Person verification: is what the detection scan found at a floor point a person?

Not in the paper: its conclusion names the remedy for machines in view as
future work, "a classification engine such as in pedestrian detection
systems to confirm the presence of a human". The scan (§3.1.2) records a
target wherever a person-sized box is mostly foreground in two cameras; a
robot's base and column, or a trolley, pass that test as well as a person
(docs/reference-tracker.md, "Person verification").

A verifier scores floor points from the frame's evidence: the foreground
masks the scan used and the camera images. Three feature kinds
(`FeatureSpec.kind`), each a linear SVM over standardised features
(`PersonVerifier`, fitted by `fit_person_verifier` in ``verifier_train``):

- ``shape``: the 3D occupancy's height profile. The box above the point is
  cut into horizontal slices (``slices_m``), in two widths (``widths_m``: the
  person's box and a wider one, for how far the object spreads), and each
  slice's foreground share is taken in every camera that sees the box; the
  features are the mean, least and largest share over those cameras. A person
  fills every slice up to the head and nothing above; a robot's base fills the
  lowest ones, its arm a thin part of the upper ones; a trolley stops at its
  handle height.
- ``hog``: the image's gradients (HOG, Dalal and Triggs 2005, `hog`)
  of the grey crop of the box in each camera, averaged over the cameras that
  see it.
- ``silhouette``: the same HOG of the foreground mask's crop (the outline,
  whatever the colours).
- ``shape+hog``: both ``shape`` and ``hog`` features side by side.

A positive decision means a person. Everything is plain numpy and OpenCV;
the model is a JSON file of arrays (no pickle).
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mhbench.camera import Camera
from mhbench.errors import UserInputError

__all__ = [
    "FEATURE_KINDS",
    "FeatureSpec",
    "PersonVerifier",
    "box_masks",
    "features",
    "hog",
    "usable_cameras",
]

FEATURE_KINDS = ("shape", "hog", "silhouette", "shape+hog")
MODEL_FORMAT = "mhbench-person-verifier"
_VERSION = 1


@dataclass(frozen=True)
class FeatureSpec:
    """What the verifier measures at a floor point.

    ``kind``: one of :data:`FEATURE_KINDS`; ``slices_m``: the slice edges from
    the floor up, metres (``shape``); ``widths_m``: the square footprints the
    slices are taken in, metres; ``crop_m``: (width, height) of the box whose
    image crop HOG describes, metres; ``crop_px``: (width, height) the crop is
    resized to (multiples of 8); ``min_in_view``: the share of the point's box
    rectangle (the narrowest width, ``slices_m`` high; `usable_cameras`) that must
    be in a camera's image for the camera to count.
    """

    kind: str = "shape"
    slices_m: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25)
    widths_m: tuple[float, ...] = (0.45, 1.0)
    crop_m: tuple[float, float] = (0.7, 2.1)
    crop_px: tuple[int, int] = (32, 64)
    min_in_view: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in FEATURE_KINDS:
            raise UserInputError(
                f"person verifier: kind must be one of {FEATURE_KINDS}, got {self.kind!r}"
            )
        edges = np.asarray(self.slices_m, dtype=np.float64)
        if len(edges) < 2 or edges[0] < 0 or not (np.diff(edges) > 0).all():
            raise UserInputError(
                f"person verifier: slices_m must be >= 2 increasing heights >= 0, "
                f"got {list(self.slices_m)}"
            )
        if not self.widths_m or min(self.widths_m) <= 0:
            raise UserInputError(f"person verifier: widths_m must be > 0, got {self.widths_m}")
        w, h = self.crop_px
        if w < 16 or h < 16 or w % 8 or h % 8:
            raise UserInputError(
                f"person verifier: crop_px must be multiples of 8, at least 16, got {self.crop_px}"
            )

    @property
    def uses_shape(self) -> bool:
        return self.kind in ("shape", "shape+hog")

    @property
    def size(self) -> int:
        """The number of features F."""
        n = 3 * len(self.widths_m) * (len(self.slices_m) - 1) if self.uses_shape else 0
        return n + (_hog_size(self.crop_px) if self.hog_source else 0)

    @property
    def hog_source(self) -> str | None:
        """``"image"``, ``"mask"`` or None: what the HOG features describe."""
        return {"hog": "image", "shape+hog": "image", "silhouette": "mask"}.get(self.kind)

    def to_json(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, data: Any, source: str) -> FeatureSpec:
        if not isinstance(data, dict):
            raise UserInputError(f"{source}: features: expected a mapping, got {data!r}")
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise UserInputError(f"{source}: features: unknown field(s) {unknown}")
        values: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in data.items()
        }
        try:
            return cls(**values)
        except TypeError as e:
            raise UserInputError(f"{source}: features: {e}") from None


def _hog_size(size: tuple[int, int]) -> int:
    """Length of `hog`'s descriptor of a (w, h) window."""
    w, h = size
    return (w // 8 - 1) * (h // 8 - 1) * 4 * 9


def hog(windows: np.ndarray, cell: int = 8, bins: int = 9) -> np.ndarray:
    """(n, D) HOG descriptors of Dalal and Triggs of (n, h, w) grey windows: centred
    gradients, ``bins`` unsigned orientations over 0-180 degrees weighed by the gradient
    magnitude (each pixel to its nearest bin and cell, without their trilinear
    interpolation), ``cell`` px cells, 2 x 2 cell blocks at a one-cell stride, L2-Hys
    normalised (clipped at 0.2), concatenated.

    Hand-written because OpenCV 5 has no ``HOGDescriptor``, and scikit-image's ``hog``
    (a new dependency) took 0.8 ms a 32 x 64 window here; this one is numpy over every
    window of a frame at once.
    """
    import cv2

    g = np.asarray(windows, dtype=np.float32)
    n, h, w = g.shape
    flat = g.reshape(n * h, w)  # the windows one above the other: one OpenCV call each
    gx = cv2.Sobel(flat, cv2.CV_32F, 1, 0, ksize=1, borderType=cv2.BORDER_CONSTANT)
    gy = cv2.Sobel(flat, cv2.CV_32F, 0, 1, ksize=1, borderType=cv2.BORDER_CONSTANT)
    gx, gy = gx.reshape(n, h, w), gy.reshape(n, h, w)
    gx[:, :, [0, -1]] = 0.0  # no gradient across a window's border
    gy[:, [0, -1], :] = 0.0
    magnitude, angle = cv2.cartToPolar(
        gx.reshape(n * h, w), gy.reshape(n * h, w), angleInDegrees=True
    )
    b = (angle * (bins / 180.0)).astype(np.int32) % bins  # 0-360 degrees: unsigned bins
    cy, cx = h // cell, w // cell
    rows = np.minimum(np.arange(h) // cell, cy - 1)[:, None]
    cols = np.minimum(np.arange(w) // cell, cx - 1)[None, :]
    first = (rows * cx + cols) * bins  # (h, w) each pixel's cell's first bin
    index = (first[None] + np.arange(n, dtype=np.int32)[:, None, None] * (cy * cx * bins)).ravel()
    index += b.ravel()
    flat_cells = np.bincount(index, weights=magnitude.ravel(), minlength=n * cy * cx * bins)
    cells = flat_cells.reshape(n, cy, cx, bins)
    blocks = np.concatenate(
        [cells[:, i : cy - 1 + i, j : cx - 1 + j] for i in (0, 1) for j in (0, 1)], axis=-1
    )  # (n, cy - 1, cx - 1, 4 * bins)
    eps = 1e-3
    blocks = blocks / np.sqrt((blocks**2).sum(axis=-1, keepdims=True) + eps**2)
    blocks = np.minimum(blocks, 0.2)
    blocks = blocks / np.sqrt((blocks**2).sum(axis=-1, keepdims=True) + eps**2)
    return blocks.reshape(n, -1)


def _project(box_m: tuple[float, ...], xy: np.ndarray, cameras: Sequence[Camera]) -> Any:
    """`floor_grid.project_boxes` of boxes (width, depth, height), metres, standing at the
    floor points ``xy`` (k, 2)."""
    from mhbench.trackers.common import BoxModel
    from mhbench.trackers.common.floor_grid import project_boxes

    return project_boxes(BoxModel(*box_m).vertices(xy), cameras, 0.0)


def box_masks(
    cameras: Sequence[Camera], xy: np.ndarray, size_m: tuple[float, float, float]
) -> list[np.ndarray]:
    """Per camera the (H, W) bool union of the bounding rectangles of boxes ``size_m``
    (width, depth, height), metres, standing at the floor points ``xy`` (k, 2)."""
    proj = _project(size_m, xy, cameras)
    out = []
    for c, cam in enumerate(cameras):
        m = np.zeros((cam.height, cam.width), dtype=bool)
        for x0, y0, x1, y1 in proj.rects[:, c].tolist():
            m[y0:y1, x0:x1] = True
        out.append(m)
    return out


def usable_cameras(
    spec: FeatureSpec,
    cameras: Sequence[Camera],
    xy: np.ndarray,
    others: np.ndarray | None = None,
    self_m: float = 0.5,
    max_overlap: float = 0.1,
) -> np.ndarray:
    """(k, C) bool: the cameras that judge each floor point ``xy`` (k, 2): those that see
    its box (the narrowest of ``widths_m``, ``slices_m`` high: at least ``min_in_view``
    of its rectangle in the image) and in which no more than ``max_overlap`` of that
    rectangle is covered by the box of one of the people at ``others`` (m, 2), floor
    points farther than ``self_m`` from the point, metres: where two people's boxes
    overlap, each one's slices hold the other's pixels too. A point no camera sees so
    clear is judged in its least covered camera(s), if at most half covered."""
    from mhbench.trackers.common import BoxModel
    from mhbench.trackers.common.floor_grid import project_boxes

    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    others = np.zeros((0, 2)) if others is None else np.asarray(others, np.float64).reshape(-1, 2)
    w = min(spec.widths_m)
    box = BoxModel(w, w, spec.slices_m[-1])
    proj = project_boxes(box.vertices(np.concatenate([xy, others])), cameras, 0.0)
    usable = proj.in_view[: len(xy)] >= spec.min_in_view
    if len(others) and len(xy):
        r = proj.rects.astype(np.int64)
        a, b = r[: len(xy), None], r[None, len(xy) :]  # (k, 1, C, 4), (1, m, C, 4)
        iw = np.clip(np.minimum(a[..., 2], b[..., 2]) - np.maximum(a[..., 0], b[..., 0]), 0, None)
        ih = np.clip(np.minimum(a[..., 3], b[..., 3]) - np.maximum(a[..., 1], b[..., 1]), 0, None)
        area = np.maximum((a[..., 2] - a[..., 0]) * (a[..., 3] - a[..., 1]), 1)
        apart = np.hypot(*(xy[:, None, :] - others[None, :, :]).transpose(2, 0, 1)) > self_m
        share = np.where(apart[..., None], iw * ih / area, 0.0).max(axis=1)  # (k, C)
        share = np.where(usable, share, np.inf)
        # the cameras covered at most max_overlap; where none is, the least covered one(s)
        # if no more than half: people who walk together are judged too
        least = share.min(axis=1, keepdims=True)
        usable &= share <= np.where(least <= 0.5, np.maximum(least, max_overlap), max_overlap)
    return usable


def _shape_features(
    spec: FeatureSpec,
    cameras: Sequence[Camera],
    masks: Sequence[np.ndarray],
    xy: np.ndarray,
    seen: np.ndarray,
) -> np.ndarray:
    """(k, 3 * widths * slices): mean, least and largest foreground share of each slice
    over the cameras ``seen`` (k, C) bool (0 where none is)."""
    import cv2

    from mhbench.trackers.common import BoxModel
    from mhbench.trackers.common.floor_grid import project_boxes

    edges = spec.slices_m
    k, C = len(xy), len(cameras)
    if not k:
        return np.zeros((0, 3 * len(spec.widths_m) * (len(edges) - 1)))
    boxes = [
        BoxModel(w, w, hi - lo, lift_m=lo)
        for w in spec.widths_m
        for lo, hi in itertools.pairwise(edges)
    ]
    verts = np.concatenate([b.vertices(xy) for b in boxes])  # one projection for all
    proj = project_boxes(verts, cameras, 0.0)
    r = proj.rects.astype(np.int64).reshape(-1, k, C, 4)  # (F0, k, C, 4)
    shares = np.zeros(r.shape[:3])
    for c, m in enumerate(masks):
        S = cv2.integral((np.asarray(m) != 0).astype(np.uint8))
        x0, y0, x1, y1 = np.moveaxis(r[:, :, c], -1, 0)
        fg = S[y1, x1] - S[y0, x1] - S[y1, x0] + S[y0, x0]
        area = (x1 - x0) * (y1 - y0)
        shares[:, :, c] = np.divide(fg, area, out=np.zeros(fg.shape), where=area > 0)
    n = seen.sum(axis=1)
    mean = np.divide(
        np.where(seen, shares, 0.0).sum(axis=2), n, out=np.zeros(shares.shape[:2]), where=n > 0
    )
    least = np.where(n > 0, np.where(seen, shares, np.inf).min(axis=2), 0.0)
    most = np.where(n > 0, np.where(seen, shares, -np.inf).max(axis=2), 0.0)
    return np.concatenate([mean, least, most]).T


def _hog_features(
    spec: FeatureSpec,
    cameras: Sequence[Camera],
    planes: Sequence[np.ndarray],
    xy: np.ndarray,
    seen: np.ndarray,
) -> np.ndarray:
    """(k, D): the HOG of each point's box crop of ``planes`` (per camera a BGR image, made
    grey crop by crop, or a mask, made 0/255), averaged over the cameras ``seen`` (k, C)
    bool (0 where none is). Only the crops are converted: both are per-pixel, so the
    crops are those of the whole converted planes."""
    import cv2

    w_m, h_m = spec.crop_m
    proj = _project((w_m, w_m, h_m), xy, cameras)
    out = np.zeros((len(xy), _hog_size(spec.crop_px)), dtype=np.float64)
    crops, owner = [], []
    for p, c in zip(*np.nonzero(seen), strict=True):
        x0, y0, x1, y1 = proj.rects[p, c].tolist()
        if x1 - x0 >= 4 and y1 - y0 >= 4:
            crop = np.asarray(planes[c])[y0:y1, x0:x1]
            if crop.ndim == 3:
                crop = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
            else:
                crop = ((crop != 0) * 255).astype(np.uint8)
            crops.append(cv2.resize(crop, spec.crop_px, interpolation=cv2.INTER_AREA))
            owner.append(p)
    if crops:
        descs = hog(np.stack(crops))
        counts = np.bincount(owner, minlength=len(xy))
        np.add.at(out, owner, descs)
        out /= np.maximum(counts, 1)[:, None]
    return out


def features(
    spec: FeatureSpec,
    cameras: Sequence[Camera],
    masks: Sequence[np.ndarray],
    images: Sequence[np.ndarray],
    xy: np.ndarray,
    usable: np.ndarray | None = None,
) -> np.ndarray:
    """(k, F) float64 features of the floor points ``xy`` (k, 2), metres, from one frame's
    foreground ``masks`` and BGR ``images`` (one (H, W) / (H, W, 3) per camera), over the
    cameras ``usable`` (k, C) bool (default: `usable_cameras` with nobody else)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    seen = usable_cameras(spec, cameras, xy) if usable is None else np.asarray(usable, bool)
    parts = []
    if spec.uses_shape:
        parts.append(_shape_features(spec, cameras, masks, xy, seen))
    if spec.hog_source is not None:
        planes = images if spec.hog_source == "image" else masks
        parts.append(_hog_features(spec, cameras, planes, xy, seen))
    return np.concatenate(parts, axis=1)


@dataclass(frozen=True)
class PersonVerifier:
    """A linear SVM over standardised features: a person iff
    ``coef . (f - mean) / scale + intercept > threshold``.

    ``spec``: the features (`FeatureSpec`); ``mean``, ``scale``, ``coef``:
    (F,) float64; ``intercept``: float; ``provenance``: how the model was made
    (command line, datasets with their manifest sha256, sample counts, scores);
    free-form JSON.
    """

    spec: FeatureSpec
    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    intercept: float
    provenance: Mapping[str, Any] = field(default_factory=dict)

    def decision(self, feats: np.ndarray) -> np.ndarray:
        """(k,) signed distances of (k, F) features (positive: a person)."""
        f = np.asarray(feats, dtype=np.float64)
        if f.ndim != 2 or f.shape[1] != len(self.coef):
            raise UserInputError(
                f"person verifier: expected (k, {len(self.coef)}) features, got shape {f.shape}"
            )
        return ((f - self.mean) / self.scale) @ self.coef + self.intercept

    def __call__(
        self,
        cameras: Sequence[Camera],
        masks: Sequence[np.ndarray],
        images: Sequence[np.ndarray],
        xy: np.ndarray,
        others: np.ndarray | None = None,
    ) -> np.ndarray:
        """(k,) decisions at the floor points ``xy`` (k, 2) of one frame, with the people
        at ``others`` (m, 2) in the way (`usable_cameras`, `features`); NaN where no
        camera can judge."""
        if not len(xy):
            return np.zeros(0)
        usable = usable_cameras(self.spec, cameras, xy, others)
        said = self.decision(features(self.spec, cameras, masks, images, xy, usable))
        return np.where(usable.any(axis=1), said, np.nan)

    def to_json(self) -> dict[str, Any]:
        """The model as plain JSON data (floats exact; read with :meth:`from_json`)."""
        return {
            "format": MODEL_FORMAT,
            "version": _VERSION,
            "features": self.spec.to_json(),
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
            "coef": self.coef.tolist(),
            "intercept": float(self.intercept),
            "provenance": dict(self.provenance),
        }

    @classmethod
    def from_json(cls, data: Any, source: str = "model") -> PersonVerifier:
        """Parse :meth:`to_json` data; :class:`UserInputError` names ``source`` and the field."""
        if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
            raise UserInputError(f"{source}: not a person verifier (format {MODEL_FORMAT!r})")
        if data.get("version") != _VERSION:
            raise UserInputError(
                f"{source}: version: expected {_VERSION}, got {data.get('version')!r}"
            )
        spec = FeatureSpec.from_json(data.get("features"), source)
        n = len(data["coef"]) if isinstance(data.get("coef"), list) else -1
        arrays = {}
        for name in ("mean", "scale", "coef"):
            value = data.get(name)
            try:
                a = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                a = np.zeros(0)
            if a.shape != (n,) or n < 1 or not np.isfinite(a).all():
                raise UserInputError(f"{source}: {name}: expected {n} finite numbers")
            arrays[name] = a
        if (arrays["scale"] <= 0).any():
            raise UserInputError(f"{source}: scale: expected positive numbers")
        intercept = data.get("intercept")
        if not isinstance(intercept, (int, float)) or isinstance(intercept, bool):
            raise UserInputError(f"{source}: intercept: expected a number, got {intercept!r}")
        provenance = data.get("provenance", {})
        if not isinstance(provenance, dict):
            raise UserInputError(f"{source}: provenance: expected a mapping")
        if n != spec.size:
            raise UserInputError(f"{source}: coef: {n} weights, but the features give {spec.size}")
        return cls(
            spec, arrays["mean"], arrays["scale"], arrays["coef"], float(intercept), provenance
        )

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the model JSON to ``path`` atomically."""
        from mhbench.files import write_json_file

        write_json_file(path, self.to_json())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> PersonVerifier:
        """Read a model JSON file written by :meth:`save`."""
        from mhbench.files import read_json_file

        return cls.from_json(read_json_file(path, "person verifier"), str(Path(path)))

    @classmethod
    def default(cls) -> PersonVerifier:
        """The model shipped with mhbench (``data/person_verifier.json``,
        docs/reference-tracker.md "Person verification")."""
        ref = (
            resources.files(__package__ or "mhbench.trackers.reference")
            / "data"
            / "person_verifier.json"
        )
        with resources.as_file(ref) as p:
            return cls.load(p)
