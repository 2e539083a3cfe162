"""Foreground occupancy of every floor cell's projected box in every camera, via integral images.

For the detection scan of paper §3.1.2: a target is recorded where "the
target occupancy is beyond a certain threshold in 2 or more cameras". The
occupancy of a cell in a camera is the share of foreground pixels inside the
cell's projected box rectangle (`floor_grid.GridProjection`); with one
integral image per camera (``cv2.integral``) each rectangle costs four
look-ups, so all cells x cameras are one vectorised gather.

The detection scan explains one person-sized rectangle per camera at a time
and asks for the occupancy again; `OccupancyCounts` keeps the per-cell pixel
counts and updates them from the newly explained pixels of that rectangle
alone (an integral image of the rectangle, not of the frame), with the same
integer counts, so the same occupancy, as a fresh `occupancy` call.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mhbench.errors import UserInputError
from mhbench.trackers.common.floor_grid import GridProjection
from mhbench.trackers.common.scratch import scratch

__all__ = ["OccupancyCounts", "OccupancyMap", "occupancy"]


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
    """(H, W) uint8, 1 where ``mask`` is non-zero (a new array)."""
    import cv2

    width, height = size
    mask = np.asarray(mask)
    if mask.dtype == np.uint8 and mask.ndim == 2:  # one OpenCV pass: 0.03 against 0.3 ms
        binary = cv2.threshold(mask, 0, 1, cv2.THRESH_BINARY)[1]
    elif mask.dtype == np.bool_:  # (the birth scan's excluded regions) a copy of the bytes
        binary = mask.view(np.uint8).copy()
    else:
        binary = (mask != 0).astype(np.uint8)
    if binary.shape != (height, width):
        raise UserInputError(
            f"occupancy: {what} has shape {binary.shape}, expected ({height}, {width}) "
            "(the camera image the grid was projected into)"
        )
    return binary


def _corners(rects: np.ndarray, shape: tuple[int, int]) -> NDArray[np.int64]:
    """Flat indices (4, n) into an (H + 1, W + 1) integral image of the corners of rectangles
    (n, 4) ``x0, y0, x1, y1``, clipped to an (H, W) image (an empty one sums to 0)."""
    h, w = shape
    r = rects.astype(np.int64)
    x0, y0 = np.minimum(np.maximum(r[:, 0], 0), w), np.minimum(np.maximum(r[:, 1], 0), h)
    x1, y1 = np.minimum(np.maximum(r[:, 2], x0), w), np.minimum(np.maximum(r[:, 3], y0), h)
    y0 *= w + 1
    y1 *= w + 1
    return np.stack([y1 + x1, y0 + x1, y1 + x0, y0 + x0])


def _integral(mask: np.ndarray) -> NDArray[np.int32]:
    """``cv2.integral(mask)`` (H + 1, W + 1) int32, ``S[y, x]`` the sum of ``mask[:y, :x]``,
    in a `scratch` table (valid until the next call): 0.12 against 1.05 ms fresh at 640x480."""
    import cv2

    table = scratch("integral", (mask.shape[0] + 1, mask.shape[1] + 1), np.int32)
    return np.asarray(cv2.integral(mask, sum=table), dtype=np.int32)  # no copy: table


def _sums(mask: np.ndarray, corners: np.ndarray) -> NDArray[np.int64]:
    """Pixels set in ``mask`` inside each rectangle given by `_corners`, via an integral image."""
    S = _integral(mask).ravel()
    t = S[corners]
    return (t[0] - t[1] - t[2] + t[3]).astype(np.int64)


def _box_sums(mask: np.ndarray, rects: np.ndarray) -> NDArray[np.int64]:
    """Pixels set in ``mask`` inside each rectangle (n, 4) ``x0, y0, x1, y1``."""
    return _sums(mask, _corners(rects, mask.shape))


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


class OccupancyCounts:
    """One frame's foreground and free pixel counts per cell and camera, updated as
    rectangles get explained (the detection scan's loop).

    ``masks``, ``projection``, ``excluded``: as `occupancy`. `explain` marks a
    rectangle of one camera as explained; `map` gives what `occupancy` would
    give for the masks and the pixels explained so far (the same integer counts).
    ``excluded`` None and nothing explained yet: every camera sees its cells
    as `GridProjection.visible` says, without the ``min_free`` test, as in
    `occupancy`.
    """

    def __init__(
        self,
        masks: Sequence[np.ndarray],
        projection: GridProjection,
        excluded: Sequence[np.ndarray] | None = None,
    ) -> None:
        import cv2

        n_cells, n_cams, _ = projection.rects.shape
        for what, given in (("masks", masks), ("excluded masks", excluded)):
            if given is not None and len(given) != n_cams:
                raise UserInputError(
                    f"occupancy: expected {n_cams} {what} (one per camera), got {len(given)}"
                )
        self.projection = projection
        self._area = projection.area_px
        self._fg = [_binary(m, projection.image_sizes[c], f"mask {c}") for c, m in enumerate(masks)]
        self._excluding = excluded is not None
        self.fg_px = np.zeros((n_cells, n_cams), dtype=np.int64)
        self.free_px = self._area.copy()
        self._done: list[np.ndarray] = []
        for c, fg in enumerate(self._fg):
            corners = _corners(projection.rects[:, c], fg.shape)
            if excluded is None:
                self._done.append(np.zeros_like(fg))
                self.fg_px[:, c] = _sums(fg, corners)
                continue
            out = _binary(excluded[c], projection.image_sizes[c], f"excluded mask {c}")
            self._done.append(out)
            self.free_px[:, c] -= _sums(out, corners)
            self.fg_px[:, c] = _sums(cv2.subtract(fg, out), corners)  # 0/1: fg & (1 - out)

    def explain(self, camera: int, rect: Sequence[int]) -> None:
        """Mark pixels ``[y0:y1, x0:x1]`` of ``camera`` as explained (``rect``: x0, y0, x1, y1)."""
        h, w = self._fg[camera].shape
        x0, y0 = min(max(int(rect[0]), 0), w), min(max(int(rect[1]), 0), h)
        x1, y1 = min(max(int(rect[2]), x0), w), min(max(int(rect[3]), y0), h)
        self._excluding = True
        if x1 <= x0 or y1 <= y0:
            return
        done = self._done[camera][y0:y1, x0:x1]
        new = 1 - done  # pixels explained now and not before
        new_fg = new & self._fg[camera][y0:y1, x0:x1]
        done[:] = 1
        # only the cells whose rectangles overlap this one change (a tenth of them: 0.1
        # against 0.27 ms a call)
        rects = self.projection.rects[:, camera]
        hit = np.flatnonzero(
            (rects[:, 0] < x1) & (rects[:, 2] > x0) & (rects[:, 1] < y1) & (rects[:, 3] > y0)
        )
        local = rects[hit] - np.array([x0, y0, x0, y0], dtype=np.int32)
        corners = _corners(local, new.shape)  # the cells' rectangles within this one
        self.free_px[hit, camera] -= _sums(new, corners)
        self.fg_px[hit, camera] -= _sums(new_fg, corners)

    @property
    def excluding(self) -> bool:
        """Whether any pixel is explained (then `map` applies the ``min_free`` test)."""
        return self._excluding

    def counts_in(
        self, camera: int, rects: np.ndarray
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """Foreground, free and total pixels (k,) of other rectangles (k, 4) ``x0, y0, x1,
        y1`` of ``camera`` (clipped to the image), with what is explained so far left out:
        the counts `map` keeps for the grid's own rectangles, for a few others."""
        fg, done = self._fg[camera], self._done[camera]
        h, w = fg.shape
        out = np.zeros((3, len(rects)), dtype=np.int64)
        for i, (x0, y0, x1, y1) in enumerate(np.asarray(rects).tolist()):
            x0, y0 = min(max(x0, 0), w), min(max(y0, 0), h)
            x1, y1 = min(max(x1, x0), w), min(max(y1, y0), h)
            if x1 > x0 and y1 > y0:
                d = done[y0:y1, x0:x1]
                out[0, i] = np.count_nonzero(fg[y0:y1, x0:x1] > d)
                out[2, i] = d.size
                out[1, i] = d.size - np.count_nonzero(d)
        return out[0], out[1], out[2]

    @property
    def explained(self) -> list[np.ndarray]:
        """Per camera (H, W) uint8, 1 where pixels are explained (excluded or by `explain`)."""
        return self._done

    def map(self, min_free: float = 0.5) -> OccupancyMap:
        """The `OccupancyMap` of the masks with the explained pixels left out."""
        visible = self.projection.visible.copy()
        if self._excluding:
            visible &= self.free_px >= min_free * self._area
        free = self.free_px
        fraction = np.divide(self.fg_px, free, out=np.zeros(free.shape), where=free > 0)
        return OccupancyMap(fraction=np.where(visible, fraction, 0.0), visible=visible)
