"""Foreground occupancy of every floor cell's projected box in every camera, via integral images.

For the detection scan of paper §3.1.2: a target is recorded where "the
target occupancy is beyond a certain threshold in 2 or more cameras". The
occupancy of a cell in a camera is the share of foreground pixels inside the
cell's projected box rectangle (`floor_grid.GridProjection`); with one
integral image per camera (``cv2.integral``) each rectangle costs four
look-ups, so all cells x cameras are one vectorised gather.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mhbench.errors import UserInputError
from mhbench.trackers.common.floor_grid import GridProjection

__all__ = ["OccupancyMap", "occupancy"]


@dataclass(frozen=True)
class OccupancyMap:
    """One frame's occupancy.

    ``fraction``: (n_cells, n_cameras) float64 in [0, 1], the share of
    foreground pixels in each cell's rectangle (0 where the cell is not
    visible); ``visible``: (n_cells, n_cameras) bool, the cell's box is in
    view of the camera (`GridProjection.visible`).
    """

    fraction: NDArray[np.float64]
    visible: NDArray[np.bool_]

    def cameras_over(self, threshold: float) -> NDArray[np.int64]:
        """(n_cells,) number of cameras that see each cell with occupancy >= ``threshold``."""
        return np.count_nonzero(self.visible & (self.fraction >= threshold), axis=1)

    def mean_visible(self) -> NDArray[np.float64]:
        """(n_cells,) mean occupancy over the cameras that see each cell (0 if none)."""
        n = np.count_nonzero(self.visible, axis=1)
        total = np.where(self.visible, self.fraction, 0.0).sum(axis=1)
        return np.divide(total, n, out=np.zeros(len(n)), where=n > 0)


def _binary(mask: np.ndarray, size: tuple[int, int], what: str) -> np.ndarray:
    width, height = size
    binary = (np.asarray(mask) != 0).astype(np.uint8)
    if binary.shape != (height, width):
        raise UserInputError(
            f"occupancy: {what} has shape {binary.shape}, expected ({height}, {width}) "
            "(the camera image the grid was projected into)"
        )
    return binary


def _box_sums(mask: np.ndarray, rects: np.ndarray) -> NDArray[np.int64]:
    """Pixels set in ``mask`` inside each rectangle (n, 4) ``x0, y0, x1, y1``, via an integral image."""
    import cv2

    S = cv2.integral(mask)  # (H + 1, W + 1) int32: S[y, x] = sum of mask[:y, :x]
    x0, y0, x1, y1 = rects.T
    return (S[y1, x1] - S[y0, x1] - S[y1, x0] + S[y0, x0]).astype(np.int64)


def occupancy(
    masks: Sequence[np.ndarray],
    projection: GridProjection,
    excluded: Sequence[np.ndarray] | None = None,
    min_free: float = 0.5,
) -> OccupancyMap:
    """Occupancy of every cell in every camera for one frame's foreground ``masks``.

    ``masks``: one (H, W) array per camera, in the cameras' order of
    ``projection``; non-zero is foreground. ``excluded``: optional masks of
    pixels already explained (by targets found before): they count neither
    as foreground nor as area, and a camera sees a cell only while at least
    ``min_free`` of the cell's rectangle is not excluded (a box hidden
    behind, or standing in front of, an explained target is not seen there).
    """
    n_cells, n_cams, _ = projection.rects.shape
    for what, given in (("masks", masks), ("excluded masks", excluded)):
        if given is not None and len(given) != n_cams:
            raise UserInputError(
                f"occupancy: expected {n_cams} {what} (one per camera), got {len(given)}"
            )
    fraction = np.zeros((n_cells, n_cams))
    visible = projection.visible.copy()
    area = projection.area_px
    for c, mask in enumerate(masks):
        size = projection.image_sizes[c]
        rects = projection.rects[:, c]
        fg = _binary(mask, size, f"mask {c}")
        free = area[:, c]
        if excluded is not None:
            out = _binary(excluded[c], size, f"excluded mask {c}")
            fg &= 1 - out
            free = free - _box_sums(out, rects)
            visible[:, c] &= free >= min_free * area[:, c]
        fraction[:, c] = np.divide(
            _box_sums(fg, rects), free, out=np.zeros(n_cells), where=free > 0
        )
    return OccupancyMap(fraction=np.where(visible, fraction, 0.0), visible=visible)
