"""Occlusion test (paper §3.1.3, Eq. 1-3): which part of each target every camera sees.

Each target is a 3D box (Eq. 1: its 8 vertices ``V_n``) projected into every
camera (Eq. 2: ``r_j = K [R | T] v_j``, here through `mhbench.camera.Camera`,
lens distortion included); the projected vertices span the target's image
region ``l_n`` (Eq. 3). The targets are then painted into a label map per
camera from the farthest to the nearest (Euclidean distance from the camera
centre to the box centre, as §3.1.3 says), and a target's visible fraction
in a camera is the share of its region's pixels that still carry its label.

The region (``OcclusionConfig.region``):

- ``hull``: the convex hull of the 8 projected vertices, which is exactly the
  silhouette of a box under a pinhole camera (the default: it is the area the
  box covers, neither more nor less);
- ``obb``: the paper's oriented bounding box of the projected vertices (the
  minimum-area rectangle, ``cv2.minAreaRect``), which also covers the empty
  corners around a tilted box's hexagonal silhouette;
- ``aabb``: the axis-aligned bounding rectangle, the region the histogram and
  flow queries use (integral images need axis-aligned rectangles).

Label maps are painted at ``scale`` times the image resolution (a quarter by
default: a 640x480 camera paints 160x120 cells, where a person 5 m from a
paper-lab camera, fx 420 px, covers about 10 x 37 of them).

The regions are measured against the rendered visibility in
docs/reference-tracker.md ("Module choices, measured").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from mhbench.camera import Camera
from mhbench.errors import UserInputError

__all__ = [
    "REGIONS",
    "OcclusionConfig",
    "OcclusionResult",
    "bounding_rects",
    "box_vertices",
    "occlusion_test",
    "project_vertices",
    "raster_convex",
]

Region = Literal["hull", "obb", "aabb"]
REGIONS: tuple[str, ...] = ("hull", "obb", "aabb")

# Vertex j of a box has corner signs (bit 0: along depth, bit 1: across, bit 2: up).
_CORNERS = np.array(
    [[(j & 1) * 2 - 1, (j >> 1 & 1) * 2 - 1, (j >> 2 & 1) * 2 - 1] for j in range(8)]
)


def box_vertices(centres: ArrayLike, sizes: ArrayLike, yaw: ArrayLike | None = None) -> np.ndarray:
    """The 8 vertices (N, 8, 3) of N boxes (Eq. 1), world frame, metres.

    ``centres``: (N, 3) box centres. ``sizes``: (N, 3) or (3,) ``(width,
    depth, height)`` as in ``trajectories.csv`` (width across the facing
    direction, depth along it, height along world z). ``yaw``: (N,) facing
    direction from world +x, radians; None faces +x (depth along x, width
    along y). Vertex ``j`` is at corner signs ``(j & 1, j >> 1 & 1, j >> 2 &
    1)`` along (depth, width, height).
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    half = np.broadcast_to(np.asarray(sizes, dtype=np.float64), c.shape) / 2.0
    # per-box offsets in the box frame: (N, 8, 3) with columns (along, across, up)
    local = _CORNERS[None, :, :] * half[:, None, [1, 0, 2]]
    if yaw is None:
        return c[:, None, :] + local
    th = np.broadcast_to(np.asarray(yaw, dtype=np.float64), c.shape[:1])
    cos, sin = np.cos(th)[:, None], np.sin(th)[:, None]
    x = local[..., 0] * cos - local[..., 1] * sin
    y = local[..., 0] * sin + local[..., 1] * cos
    return c[:, None, :] + np.stack([x, y, local[..., 2]], axis=-1)


def project_vertices(cameras: Sequence[Camera], vertices: np.ndarray) -> np.ndarray:
    """Pixel positions (C, N, 8, 2) of box vertices (N, 8, 3) in each camera (Eq. 2).

    NaN where a vertex is behind a camera (see `Camera.project`).
    """
    pts = vertices.reshape(-1, 3)
    return np.stack([cam.project(pts) for cam in cameras]).reshape(
        len(cameras), *vertices.shape[:-1], 2
    )


def bounding_rects(uv: np.ndarray) -> np.ndarray:
    """Axis-aligned bounds ``(x0, y0, x1, y1)`` (..., 4) of projected vertices (..., 8, 2), px.

    All NaN where any vertex is NaN (a box reaching behind the camera).
    """
    # pairwise over the vertex axis: twice as fast as a strided min/max reduction
    lo, hi = uv[..., 0, :].copy(), uv[..., 0, :].copy()
    for j in range(1, uv.shape[-2]):
        np.minimum(lo, uv[..., j, :], out=lo)
        np.maximum(hi, uv[..., j, :], out=hi)
    return np.concatenate([lo, hi], axis=-1)


@dataclass(frozen=True)
class OcclusionConfig:
    """``region``: ``hull``, ``obb`` or ``aabb`` (see the module docstring);
    ``scale``: label-map resolution as a fraction of the image's, in (0, 1]."""

    region: Region = "hull"
    scale: float = 0.25

    def __post_init__(self) -> None:
        if self.region not in REGIONS:
            raise UserInputError(
                f"occlusion region: expected one of {', '.join(REGIONS)}, got {self.region!r}"
            )
        if not 0.0 < self.scale <= 1.0:
            raise UserInputError(
                f"occlusion scale: expected a number in (0, 1], got {self.scale!r}"
            )


@dataclass(frozen=True)
class OcclusionResult:
    """The occlusion test of N targets in C cameras.

    ``visible_fraction``: (N, C) share of the target's region inside the
    image that no nearer target covers, in [0, 1] (0 when none of it is in
    the image). ``in_frame_fraction``: (N, C) share of the region's area
    inside the image. ``distance``: (N, C) camera centre to box centre,
    metres. ``order``: (C, N) target indices from the farthest to the
    nearest, the painting order. ``rects``: (N, C, 4) axis-aligned bounds
    ``(x0, y0, x1, y1)`` of the projected box, pixels, not clipped; NaN when
    the box reaches behind the camera. ``labels``: per camera a (h, w) int16
    map at ``scale`` (-1: no target, else the nearest target's index).
    """

    visible_fraction: np.ndarray
    in_frame_fraction: np.ndarray
    distance: np.ndarray
    order: np.ndarray
    rects: np.ndarray
    labels: tuple[np.ndarray, ...]

    @property
    def weight(self) -> np.ndarray:
        """(N, C) share of the whole region that is seen: in frame and not occluded."""
        return self.visible_fraction * self.in_frame_fraction


def _region_polygon(points: np.ndarray, region: Region) -> np.ndarray:
    """Convex polygon (k, 2) float32 of a target's region from its projected vertices (8, 2)."""
    import cv2

    p = points.astype(np.float32)
    if region == "hull":
        return cv2.convexHull(p).reshape(-1, 2)
    if region == "obb":
        return cv2.boxPoints(cv2.minAreaRect(p)).astype(np.float32)
    (x0, y0), (x1, y1) = p.min(axis=0), p.max(axis=0)
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float32)


def raster_convex(polys: Sequence[np.ndarray], shape: tuple[int, int]) -> np.ndarray:
    """Coverage (N, h, w) bool of an (h, w) grid by N convex polygons (k_i, 2) (x, y), cell units.

    Cell ``(c, r)`` is centred on ``(c, r)``; a cell is covered when its
    centre lies in the polygon (centres on the boundary count as inside).
    All polygons are scanned at once: each row's covered span is where its
    centre line crosses the polygon's edges.
    """
    h, w = shape
    if not polys:
        return np.zeros((0, h, w), dtype=bool)
    x_left, x_right = _row_spans(polys, h)
    cols = np.arange(w, dtype=np.float64)
    return (cols >= x_left[..., None]) & (cols <= x_right[..., None])


def _row_spans(polys: Sequence[np.ndarray], h: int) -> tuple[np.ndarray, np.ndarray]:
    """Where the centre line of each row of an h-row grid enters and leaves each of N
    convex polygons (k_i, 2): x_left, x_right (N, h) float64 (inf, -inf: it misses)."""
    k = max(len(p) for p in polys)
    # pad with the last vertex: the padding edges have no height and never cross a row
    P = np.stack([np.concatenate([p, np.repeat(p[-1:], k - len(p), axis=0)]) for p in polys])
    Q = np.roll(P, -1, axis=1)
    y = np.arange(h, dtype=np.float64)[None, :, None]  # (1, h, 1)
    py, dy = P[:, None, :, 1], (Q - P)[:, None, :, 1]  # (N, 1, k)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (y - py) / dy  # (N, h, k)
        x = P[:, None, :, 0] + t * (Q - P)[:, None, :, 0]
    crosses = (dy != 0.0) & (t >= 0.0) & (t <= 1.0)
    return np.where(crosses, x, np.inf).min(axis=2), np.where(crosses, x, -np.inf).max(axis=2)


def _spans_by_camera(
    polys: Sequence[Sequence[np.ndarray]], rows: Sequence[int]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """`_row_spans` of every camera's polygons (a list per camera) on its grid of ``rows``
    rows, in one call per row count."""
    out = [(np.zeros((0, h)), np.zeros((0, h))) for h in rows]
    for h in set(rows):
        cams = [m for m, n in enumerate(rows) if n == h and len(polys[m])]
        if not cams:
            continue
        left, right = _row_spans([p for m in cams for p in polys[m]], h)
        ends = np.cumsum([len(polys[m]) for m in cams])[:-1]
        for m, a, b in zip(cams, np.split(left, ends), np.split(right, ends), strict=True):
            out[m] = (a, b)
    return out


def _paint(
    left: np.ndarray, right: np.ndarray, seen: Sequence[int], shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Label map (h, w) int16 of the targets ``seen`` (far to near) whose regions span
    ``left`` to ``right`` (N, h) on each row (`_row_spans`), and each one's covered cells
    (N,): `raster_convex` painted far to near, the nearer over the farther, but each
    target only over its bounding box of cells (a person covers ~2% of the grid): with
    `_spans_by_camera`, the test of 5 targets in the render's 4 cameras takes 2.1 against
    2.7-2.8 ms CPU painting whole coverages."""
    h, w = shape
    label = np.full((h, w), -1, dtype=np.int16)
    covered = np.zeros(len(seen), dtype=np.int64)
    hit = left <= right  # (N, h): the row crosses the region
    first, last = np.argmax(hit, axis=1), h - np.argmax(hit[:, ::-1], axis=1)
    with np.errstate(invalid="ignore"):  # rows that miss: inf, -inf
        c0 = np.maximum(np.floor(np.where(hit, left, np.inf).min(axis=1, initial=np.inf)), 0)
        c1 = np.minimum(np.ceil(np.where(hit, right, -np.inf).max(axis=1, initial=-np.inf)) + 1, w)
    cols = np.arange(w, dtype=np.float64)
    boxes = zip(seen, hit.any(axis=1), first, last, c0, c1, strict=True)
    for j, (i, any_row, r0, r1, a, b) in enumerate(boxes):
        if not any_row or a >= b:
            continue
        box = cols[int(a) : int(b)]
        cells = (box >= left[j, r0:r1, None]) & (box <= right[j, r0:r1, None])
        label[r0:r1, int(a) : int(b)][cells] = i
        covered[j] = np.count_nonzero(cells)
    return label, covered


def _in_frame_fraction(poly: np.ndarray, width: int, height: int) -> float:
    """Exact share of a convex polygon's area inside the image ``[-0.5, W-0.5) x [-0.5, H-0.5)``."""
    import cv2

    area = float(cv2.contourArea(poly))
    if area <= 0.0:
        return 0.0
    frame = np.array(
        [[-0.5, -0.5], [width - 0.5, -0.5], [width - 0.5, height - 0.5], [-0.5, height - 0.5]],
        dtype=np.float32,
    )
    inside, _ = cv2.intersectConvexConvex(poly, frame)
    return min(1.0, max(0.0, float(inside) / area))


def occlusion_test(
    cameras: Sequence[Camera],
    centres: ArrayLike,
    sizes: ArrayLike,
    yaw: ArrayLike | None = None,
    config: OcclusionConfig | None = None,
) -> OcclusionResult:
    """Visible fraction of N boxes in every camera, painted far to near (§3.1.3).

    ``centres``: (N, 3) box centres, metres; ``sizes``: (N, 3) or (3,)
    ``(width, depth, height)``; ``yaw``: (N,) radians or None (see
    `box_vertices`).
    """
    config = config or OcclusionConfig()
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    n, n_cams = len(c), len(cameras)
    uv = project_vertices(cameras, box_vertices(c, sizes, yaw))  # (C, N, 8, 2)
    visible = np.zeros((n, n_cams))
    in_frame = np.zeros((n, n_cams))
    distance = np.stack([np.linalg.norm(c - cam.center, axis=1) for cam in cameras], axis=1)
    order = np.argsort(-distance.T, axis=1, kind="stable")
    s = config.scale
    shapes = [(max(1, round(cam.height * s)), max(1, round(cam.width * s))) for cam in cameras]
    seen, cells = [], []
    for m, cam in enumerate(cameras):
        seen.append([i for i in order[m] if np.all(np.isfinite(uv[m, i]))])  # far to near
        polys = [_region_polygon(uv[m, i], config.region) for i in seen[m]]
        for i, poly in zip(seen[m], polys, strict=True):
            in_frame[i, m] = _in_frame_fraction(poly, cam.width, cam.height)
        # full-resolution pixel u is label cell (u + 0.5) * s - 0.5
        cells.append([(p.astype(np.float64) + 0.5) * s - 0.5 for p in polys])
    labels = []
    for m, spans in enumerate(_spans_by_camera(cells, [h for h, _ in shapes])):
        label, full_px = _paint(*spans, seen[m], shapes[m])
        if seen[m]:
            counts = np.bincount(label.ravel() + 1, minlength=n + 1)[1:][seen[m]]
            visible[seen[m], m] = np.where(full_px > 0, counts / np.maximum(full_px, 1), 0.0)
        labels.append(label)
    return OcclusionResult(
        visible_fraction=visible,
        in_frame_fraction=in_frame,
        distance=distance,
        order=order,
        rects=bounding_rects(uv).transpose(1, 0, 2),
        labels=tuple(labels),
    )
