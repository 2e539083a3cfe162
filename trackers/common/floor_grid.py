"""A grid of floor cells over the tracking area and the human box model projected from each cell.

The detection scan of paper §3.1.2 ("a scan along the tracking floor area
using the 3D box target model") needs, for every floor cell and camera, the
image region a person standing in that cell would cover. That region is the
bounding rectangle of the 8 projected box vertices (Eq. 1-2), clipped to the
image; it depends only on the calibration, so it is computed once per
sequence for all cells x cameras as arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mhbench.camera import Camera
from mhbench.errors import UserInputError

__all__ = ["BoxModel", "FloorGrid", "GridProjection", "project_boxes", "project_grid"]


@dataclass(frozen=True)
class BoxModel:
    """The 3D box a standing human is modelled as (paper §3), metres.

    ``width_m`` along world x, ``depth_m`` along world y (the orientation of
    a person is unknown at detection, so the default footprint is square),
    ``height_m`` from its bottom up, the bottom ``lift_m`` above the floor
    (0: standing on it; a lifted box is a horizontal slice of a person's).
    The box centre is at ``lift_m + height_m / 2``.
    """

    width_m: float = 0.5
    depth_m: float = 0.5
    height_m: float = 1.75
    lift_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("width_m", "depth_m", "height_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise UserInputError(f"box model: {name} must be a positive number, got {value!r}")
        if not (np.isfinite(self.lift_m) and self.lift_m >= 0):
            raise UserInputError(f"box model: lift_m must be a number >= 0, got {self.lift_m!r}")

    @property
    def centre_z(self) -> float:
        """Height of the box centre above the floor, metres."""
        return self.lift_m + self.height_m / 2.0

    def vertices(self, floor_xy: ArrayLike) -> NDArray[np.float64]:
        """The 8 corners (n, 8, 3) of boxes above floor points ``floor_xy`` (n, 2), metres."""
        xy = np.asarray(floor_xy, dtype=np.float64).reshape(-1, 2)
        hx, hy = self.width_m / 2.0, self.depth_m / 2.0
        offsets = np.array(
            [
                (sx * hx, sy * hy, z)
                for z in (self.lift_m, self.lift_m + self.height_m)
                for sx in (-1, 1)
                for sy in (-1, 1)
            ]
        )
        corners = np.repeat(offsets[None], len(xy), axis=0)
        corners[:, :, :2] += xy[:, None, :]
        return corners


def _distance_to_polygon(points: NDArray[np.float64], poly: NDArray[np.float64]) -> np.ndarray:
    """Distance (n,) from points (n, 2) to the nearest edge of a closed polygon (k, 2)."""
    a = poly[None, :, :]
    ab = np.roll(poly, -1, axis=0)[None] - a
    ap = points[:, None, :] - a
    denom = np.maximum((ab * ab).sum(axis=2), 1e-300)
    s = np.clip((ap * ab).sum(axis=2) / denom, 0.0, 1.0)
    nearest = a + s[..., None] * ab
    return np.sqrt(((points[:, None, :] - nearest) ** 2).sum(axis=2)).min(axis=1)


@dataclass(frozen=True)
class FloorGrid:
    """Square floor cells: ``centres`` (n, 2) float64, world x, y in metres, ``cell_m`` wide.

    Cells are ordered row by row (y, then x, both increasing).
    """

    centres: NDArray[np.float64]
    cell_m: float

    def __len__(self) -> int:
        return len(self.centres)

    @classmethod
    def over(
        cls, polygon: Sequence[Sequence[float]], cell_m: float, margin_m: float = 0.0
    ) -> FloorGrid:
        """The cells whose centres lie in ``polygon`` (k, 2), metres, or within ``margin_m`` of it.

        The lattice starts half a cell inside the polygon's bounding box
        (grown by the margin), so a 4 x 4 m square with 0.5 m cells gives the
        64 centres -1.75, -1.25, ..., 1.75 in x and y.

        Raises:
            UserInputError: fewer than 3 vertices, non-finite values,
                ``cell_m`` <= 0 or ``margin_m`` < 0.
        """
        from mhbench.scenario.room import TrackingArea

        poly = np.asarray(polygon, dtype=np.float64)
        if poly.ndim != 2 or poly.shape[0] < 3 or poly.shape[1] != 2 or not np.isfinite(poly).all():
            raise UserInputError(
                f"tracking_area: expected a polygon of >= 3 finite (x, y) vertices in metres, "
                f"got {np.asarray(polygon).tolist()!r}"
            )
        if not (np.isfinite(cell_m) and cell_m > 0):
            raise UserInputError(f"floor grid: cell_m must be a positive number, got {cell_m!r}")
        if not (np.isfinite(margin_m) and margin_m >= 0):
            raise UserInputError(f"floor grid: margin_m must be >= 0, got {margin_m!r}")
        lo = poly.min(axis=0) - margin_m
        hi = poly.max(axis=0) + margin_m
        n = np.maximum(np.floor((hi - lo) / cell_m + 1e-9).astype(int), 1)
        start = (lo + hi) / 2.0 - (n - 1) * cell_m / 2.0  # centred lattice
        xs = start[0] + cell_m * np.arange(n[0])
        ys = start[1] + cell_m * np.arange(n[1])
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        keep = TrackingArea(polygon=[tuple(p) for p in poly]).contains(pts)
        if margin_m > 0:
            keep |= _distance_to_polygon(pts, poly) <= margin_m + 1e-9
        return cls(centres=pts[keep], cell_m=float(cell_m))


@dataclass(frozen=True)
class GridProjection:
    """Every cell's projected box in every camera, as pixel index ranges.

    Attributes:
        rects: (n_cells, n_cameras, 4) int32 ``x0, y0, x1, y1``: the pixels
            ``[y0:y1, x0:x1]`` whose centres lie inside the bounding rectangle
            of the 8 projected vertices, clipped to the image (empty when
            ``x1 <= x0`` or ``y1 <= y0``).
        in_view: (n_cells, n_cameras) float64 in [0, 1]: the share of the
            unclipped rectangle's area inside the image (0 when a vertex is
            behind the camera).
        visible: (n_cells, n_cameras) bool: ``in_view >= min_in_view``.
        image_sizes: per camera ``(width, height)``, pixels.
    """

    rects: NDArray[np.int32]
    in_view: NDArray[np.float64]
    visible: NDArray[np.bool_]
    image_sizes: tuple[tuple[int, int], ...]

    @property
    def area_px(self) -> NDArray[np.int64]:
        """(n_cells, n_cameras) pixel count of each clipped rectangle."""
        r = self.rects.astype(np.int64)
        return np.maximum(r[..., 2] - r[..., 0], 0) * np.maximum(r[..., 3] - r[..., 1], 0)


def project_grid(
    grid: FloorGrid, box: BoxModel, cameras: Sequence[Camera], min_in_view: float = 0.5
) -> GridProjection:
    """Project ``box`` standing in every cell of ``grid`` into every camera.

    Uses each camera's own projection, lens distortion included
    (`Camera.project`). A vertex behind a camera makes the cell invisible
    there. ``min_in_view``: smallest share of the box rectangle that must be
    inside the image for the cell to count as visible in that camera.
    """
    return project_boxes(box.vertices(grid.centres), cameras, min_in_view)


def project_boxes(
    vertices: NDArray[np.float64], cameras: Sequence[Camera], min_in_view: float = 0.5
) -> GridProjection:
    """`project_grid` for any boxes: the corners (n, 8, 3) of n boxes, metres (`BoxModel.vertices`)."""
    if not 0.0 <= min_in_view <= 1.0:
        raise UserInputError(f"floor grid: min_in_view must be in [0, 1], got {min_in_view!r}")
    n = len(vertices)
    verts = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    rects = np.zeros((n, len(cameras), 4), dtype=np.int32)
    in_view = np.zeros((n, len(cameras)))
    for c, cam in enumerate(cameras):
        uv = cam.project(verts).reshape(n, 8, 2)
        front = np.isfinite(uv).all(axis=(1, 2))
        uv = np.where(front[:, None, None], uv, 0.0)
        u0, v0 = uv[..., 0].min(axis=1), uv[..., 1].min(axis=1)
        u1, v1 = uv[..., 0].max(axis=1), uv[..., 1].max(axis=1)
        # Pixel i's centre is at i: pixels ceil(u0) .. floor(u1) have their centre inside.
        x0 = np.clip(np.ceil(u0), 0, cam.width)
        x1 = np.clip(np.floor(u1) + 1, 0, cam.width)
        y0 = np.clip(np.ceil(v0), 0, cam.height)
        y1 = np.clip(np.floor(v1) + 1, 0, cam.height)
        x1, y1 = np.maximum(x1, x0), np.maximum(y1, y0)
        rects[:, c] = np.column_stack([x0, y0, x1, y1]).astype(np.int32)
        full = (np.floor(u1) + 1 - np.ceil(u0)) * (np.floor(v1) + 1 - np.ceil(v0))
        clipped = (x1 - x0) * (y1 - y0)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(full > 0, clipped / full, 0.0)
        in_view[:, c] = np.where(front, share, 0.0)
        rects[~front, c] = 0
    return GridProjection(
        rects=rects,
        in_view=in_view,
        visible=in_view >= max(min_in_view, 1e-12),
        image_sizes=tuple((cam.width, cam.height) for cam in cameras),
    )
