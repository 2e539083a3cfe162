"""Appearance model (paper §3, §3.1.4): 2D joint H-S histograms and the Bhattacharyya distance.

A target's appearance in each camera is a normalised joint histogram of the
hue and saturation of the pixels in its image region (Eq. 5 compares two).
The particle filter needs such a histogram for every hypothesis in every
camera, so the regions are axis-aligned rectangles and their counts come
from an integral histogram (`IntegralHistogram`): one integral image per bin,
after which a rectangle's histogram is 4 look-ups per bin whatever its size.
It is built per target and camera, over the window of cells that target's
particles span and over only the bins where its reference is non-zero, so
its cost follows the targets' image area rather than the image size.

The image is binned once per camera and frame (`BinnedImage`), on a grid
subsampled by ``HistogramConfig.scale`` (every 4th pixel by default: cells of
4 x 4 px at 640x480, where a person 5 m from a paper-lab camera, fx 420 px,
spans about 10 x 37 cells). The paper gives no bin counts; the default 10 x 10 (hue x
saturation) follows Pérez et al. (2002), "Color-based probabilistic
tracking", whose H-S histograms and Bhattacharyya likelihood the paper's
Eq. 5-6 take up. Pixels with too little saturation or value have no reliable
hue and can be left out (``min_saturation``, ``min_value``). The paper builds
the HSV image from the background-segmented one (§3.1.1); with a foreground
mask, background pixels go to one extra bin by default (see
`HistogramConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mhbench.errors import UserInputError

__all__ = [
    "EXCLUDED",
    "BinnedImage",
    "HistogramConfig",
    "IntegralHistogram",
    "band_rects",
    "bhattacharyya_coefficient",
    "bhattacharyya_distance",
    "bin_image",
    "cell_ranges",
    "normalise",
    "range_windows",
    "rect_corners",
    "subsample",
    "sum_rects",
    "update_references",
]

EXCLUDED = 255
"""Bin value of a pixel that no histogram counts."""


@dataclass(frozen=True)
class HistogramConfig:
    """H-S histogram layout.

    ``h_bins`` x ``s_bins`` bins (fewer than 254 in all) over hue [0, 180)
    and saturation [0, 256) (OpenCV's HSV ranges). Pixels with saturation
    below ``min_saturation`` or value below ``min_value`` (0-255) are not
    counted. ``scale``: the image is binned on a grid subsampled by this
    factor in (0, 1] (cell ``(c, r)`` is centred on full-resolution pixel
    ``((c + 0.5) / scale - 0.5, (r + 0.5) / scale - 0.5)``); 0.25 suits
    640x480 (0.5 gives a 320x240 image the same cells per person).

    ``background_bin``: with a foreground mask, count background pixels in
    one extra bin (True) instead of leaving them out (False). Left out, a
    region holding a sliver of the target has the target's histogram and
    matches as well as one centred on it; counted, the share of background
    tells them apart, while the background's colours (which change as the
    target moves) still stay out of the comparison (measured alike:
    docs/reference-tracker.md, "Module choices, measured").

    ``parts``: the region is cut into this many horizontal bands of equal
    height, each with its own histogram (1: the paper's single histogram
    per view; 2, the default: upper and lower body, which tells a red shirt
    over blue trousers from the reverse). Same benchmark: median error of the
    peak 0.190 m with 1 part, 0.154 m with 2 (no mask).
    """

    h_bins: int = 10
    s_bins: int = 10
    min_saturation: int = 0
    min_value: int = 0
    scale: float = 0.25
    background_bin: bool = True
    parts: int = 2

    def __post_init__(self) -> None:
        if not (self.h_bins >= 1 and self.s_bins >= 1 and self.h_bins * self.s_bins < EXCLUDED - 1):
            raise UserInputError(
                "histogram bins: expected h_bins, s_bins >= 1 with h_bins * s_bins < "
                f"{EXCLUDED - 1}, got {self.h_bins} x {self.s_bins}"
            )
        for name in ("min_saturation", "min_value"):
            if not 0 <= getattr(self, name) <= 255:
                raise UserInputError(
                    f"histogram {name}: expected 0..255, got {getattr(self, name)!r}"
                )
        if not 0.0 < self.scale <= 1.0:
            raise UserInputError(
                f"histogram scale: expected a number in (0, 1], got {self.scale!r}"
            )
        if isinstance(self.parts, bool) or not isinstance(self.parts, int) or self.parts < 1:
            raise UserInputError(f"histogram parts: expected an int >= 1, got {self.parts!r}")

    @property
    def length(self) -> int:
        """Length of an appearance vector: ``parts * n_bins``."""
        return self.parts * self.n_bins

    @property
    def n_bins(self) -> int:
        """Histogram length: ``h_bins * s_bins``, plus 1 with ``background_bin``."""
        return self.h_bins * self.s_bins + int(self.background_bin)


def subsample(image: np.ndarray, scale: float) -> np.ndarray:
    """The pixels (round(H*scale), round(W*scale), ...) nearest to the cell centres of a
    grid at ``scale``: no averaging, so hue, bins and masks stay exact."""
    H, W = image.shape[:2]
    return _subsample(image, _subsample_index(H, scale), _subsample_index(W, scale))


def _subsample_index(n: int, scale: float) -> np.ndarray:
    """Full-resolution index of each subsampled cell along an axis of n pixels."""
    m = max(1, round(n * scale))
    return np.minimum(((np.arange(m) + 0.5) * (n / m)).astype(np.intp), n - 1)


def bin_image(
    hsv: np.ndarray, config: HistogramConfig, mask: np.ndarray | None = None
) -> np.ndarray:
    """Bin index (h, w) uint8 of each cell of an HSV image (H, W, 3) subsampled by ``scale``.

    Bin ``b = (hue * h_bins // 180) * s_bins + saturation * s_bins // 256``;
    `EXCLUDED` where saturation or value is below the thresholds. Where
    ``mask`` (H, W), non-zero for foreground, is zero: the background bin
    ``h_bins * s_bins`` with ``background_bin``, else `EXCLUDED`.
    """
    if hsv.dtype != np.uint8 or hsv.ndim != 3 or hsv.shape[2] != 3:
        raise UserInputError(f"bin_image: expected an (H, W, 3) uint8 HSV image, got {hsv.shape}")
    return _bin_cells(subsample(hsv, config.scale), config, _cell_mask(mask, hsv, config))


def _cell_mask(mask: np.ndarray | None, image: np.ndarray, config: HistogramConfig) -> Any:
    if mask is None:
        return None
    if mask.shape != image.shape[:2]:
        raise UserInputError(
            f"bin_image: mask shape {mask.shape} is not the image's {image.shape[:2]}"
        )
    return subsample(mask, config.scale)


def _bin_cells(cells: np.ndarray, config: HistogramConfig, mask: np.ndarray | None) -> np.ndarray:
    """Bins (h, w) of HSV cells (h, w, 3) already on the grid, with a mask on the grid."""
    import cv2

    levels = np.arange(256)
    lut_h = (np.minimum(levels, 179) * config.h_bins // 180 * config.s_bins).astype(np.uint8)
    lut_s = (levels * config.s_bins // 256).astype(np.uint8)
    bins = cv2.add(cv2.LUT(cells[..., 0], lut_h), cv2.LUT(cells[..., 1], lut_s))
    drop = np.zeros(bins.shape, dtype=bool)
    if config.min_saturation > 0:
        drop |= cells[..., 1] < config.min_saturation
    if config.min_value > 0:
        drop |= cells[..., 2] < config.min_value
    if mask is not None:
        background = mask == 0
        if config.background_bin:
            bins[background] = config.h_bins * config.s_bins
        else:
            drop |= background
    bins[drop] = EXCLUDED
    return bins


def _subsample(image: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``image[rows][:, cols]``, by slicing when the indices are evenly spaced."""
    dr = np.diff(rows)
    dc = np.diff(cols)
    if (dr.size == 0 or np.all(dr == dr[0])) and (dc.size == 0 or np.all(dc == dc[0])):
        sr = int(dr[0]) if dr.size else 1
        sc = int(dc[0]) if dc.size else 1
        return np.ascontiguousarray(image[rows[0] : rows[-1] + 1 : sr, cols[0] : cols[-1] + 1 : sc])
    return image[rows[:, None], cols[None, :]]


def cell_ranges(rects: np.ndarray, scale: float, shape: tuple[int, int]) -> np.ndarray:
    """Half-open cell ranges ``(r0, c0, r1, c1)`` (..., 4) int of rectangles (..., 4), (h, w) grid.

    ``rects``: ``(x0, y0, x1, y1)`` in full-resolution pixels, inclusive; a
    cell counts when its centre lies in the rectangle (see `HistogramConfig`
    for the cell centres). Ranges are clipped to the grid; a rectangle with
    NaN or no cell inside gets an empty range.
    """
    h, w = shape
    cell = (np.asarray(rects, dtype=np.float64) + 0.5) * scale - 0.5
    bad = ~np.isfinite(cell).all(axis=-1)
    limit = np.array([w, h], dtype=np.float64)
    lo = np.clip(np.ceil(cell[..., :2]), 0.0, limit)
    hi = np.maximum(np.clip(np.floor(cell[..., 2:]) + 1.0, 0.0, limit), lo)
    out = np.concatenate([lo[..., ::-1], hi[..., ::-1]], axis=-1)  # (x, y) -> (row, column)
    out[bad] = 0.0
    return out.astype(np.intp)


def range_windows(ranges: np.ndarray) -> np.ndarray:
    """The smallest window ``(r0, c0, r1, c1)`` (G, 4) holding each group's ranges (G, R, 4)."""
    return np.concatenate([ranges[..., :2].min(axis=-2), ranges[..., 2:].max(axis=-2)], axis=-1)


def rect_corners(ranges: np.ndarray, window: ArrayLike) -> np.ndarray:
    """Flat indices (4, ...) into the integral table of ``window`` for cell ranges (..., 4).

    ``window``: ``(r0, c0, r1, c1)`` (4,) or broadcastable (..., 4), the
    half-open cell window a table covers (its table is (r1 - r0 + 1, c1 - c0
    + 1), flattened). Ranges are clipped to the window. Rows are the corners
    ``(r1, c1), (r0, c1), (r1, c0), (r0, c0)``, so a sum is ``T[0] - T[1] -
    T[2] + T[3]``.
    """
    win = np.asarray(window, dtype=np.intp)
    origin = np.concatenate([win[..., :2], win[..., :2]], axis=-1)
    local = np.clip(ranges, origin, np.concatenate([win[..., 2:], win[..., 2:]], axis=-1)) - origin
    r0, c0 = local[..., 0], local[..., 1]
    r1, c1 = np.maximum(local[..., 2], r0), np.maximum(local[..., 3], c0)
    stride = (win[..., 3] - win[..., 1] + 1)[..., None] if win.ndim > 1 else win[3] - win[1] + 1
    return np.stack([r1 * stride + c1, r0 * stride + c1, r1 * stride + c0, r0 * stride + c0])


def sum_rects(table: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Per-rectangle sums (R, K) from a flattened integral table ((h+1)*(w+1), K).

    ``corners``: (4, R) from `rect_corners`.
    """
    t = np.take(table, corners.ravel(), axis=0).reshape(4, corners.shape[1], -1)
    out = t[0] - t[1]
    out -= t[2]
    out += t[3]
    return out


def band_rects(rects: np.ndarray, parts: int) -> np.ndarray:
    """Each rectangle (R, 4) cut into ``parts`` horizontal bands of equal height (R, parts, 4),
    top first."""
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
    edges = r[:, 1:2] + (r[:, 3:4] - r[:, 1:2]) * (np.arange(parts + 1) / parts)
    bands = np.empty((len(r), parts, 4))
    bands[..., 0], bands[..., 2] = r[:, :1], r[:, 2:3]
    bands[..., 1], bands[..., 3] = edges[:, :-1], edges[:, 1:]
    return bands


@dataclass(frozen=True)
class BinnedImage:
    """One camera image as H-S bin indices: ``bins`` (h, w) uint8 from `bin_image`.

    For a few rectangles (a target's reference, its estimate) `part_counts`
    counts their cells directly; for many (every particle) build an
    `IntegralHistogram` over the window they span with `integral`.
    """

    bins: np.ndarray
    config: HistogramConfig

    @classmethod
    def from_hsv(
        cls, hsv: np.ndarray, config: HistogramConfig, mask: np.ndarray | None = None
    ) -> BinnedImage:
        """Bin an HSV image (H, W, 3) uint8, optionally with a foreground mask (H, W)."""
        return cls(bin_image(hsv, config, mask), config)

    @classmethod
    def from_bgr(
        cls, bgr: np.ndarray, config: HistogramConfig, mask: np.ndarray | None = None
    ) -> BinnedImage:
        """Bin a BGR image (H, W, 3) uint8: the same bins as ``from_hsv(to_hsv(bgr))``, with
        only the grid's pixels converted to HSV (a sixteenth of them at scale 0.25)."""
        from .preprocess import to_hsv

        cells = to_hsv(subsample(bgr, config.scale))
        return cls(_bin_cells(cells, config, _cell_mask(mask, bgr, config)), config)

    def part_counts(self, rects: np.ndarray) -> np.ndarray:
        """Counts (R, parts, n_bins) float64 of each rectangle's bands (`band_rects`), directly."""
        bands = band_rects(rects, self.config.parts)
        ranges = cell_ranges(bands.reshape(-1, 4), self.config.scale, self.bins.shape)
        n_bins = self.config.n_bins
        out = np.zeros((len(ranges), n_bins))
        for i, (r0, c0, r1, c1) in enumerate(ranges.tolist()):
            out[i] = np.bincount(self.bins[r0:r1, c0:c1].ravel(), minlength=256)[:n_bins]
        return out.reshape(*bands.shape[:2], n_bins)

    def histograms(self, rects: np.ndarray) -> np.ndarray:
        """Appearance vectors (R, parts * n_bins) of rectangles (R, 4), summing to 1.

        Each band's histogram is normalised and weighted ``1 / parts``, so the
        Bhattacharyya coefficient of two such vectors is the mean of the
        bands' coefficients. An empty band contributes zeros.
        """
        c = self.part_counts(rects)
        return (normalise(c) / c.shape[1]).reshape(len(c), self.config.length)

    def integral(
        self, rects: np.ndarray | None = None, bins: np.ndarray | None = None
    ) -> IntegralHistogram:
        """An `IntegralHistogram` of ``bins`` (default: all) over the smallest window holding
        every rectangle (R, 4), or over the whole image when ``rects`` is None."""
        h, w = self.bins.shape
        if rects is None:
            return IntegralHistogram(self, (0, 0, h, w), bins)
        ranges = cell_ranges(np.reshape(rects, (-1, 4)), self.config.scale, (h, w))
        if len(ranges) == 0:
            return IntegralHistogram(self, (0, 0, 0, 0), bins)
        return IntegralHistogram(self, tuple(range_windows(ranges[None])[0].tolist()), bins)


class IntegralHistogram:
    """Integral histogram of a window of a `BinnedImage`: any rectangle's counts in O(bins).

    ``window``: ``(r0, c0, r1, c1)``, half-open cell ranges; cells outside it
    are not counted, so build it over the rectangles to be queried
    (`BinnedImage.integral`). ``bins``: (K,) the bin indices it counts
    (default: all ``n_bins``); the Bhattacharyya coefficient needs only the
    bins where the reference is non-zero, often a fifth of them. The table
    ``((r1 - r0 + 1) * (c1 - c0 + 1), K + 1)`` int32 has one row per cell
    corner (a rectangle's four corners are four contiguous rows) and, in its
    last column, the count of every counted cell (the normaliser).
    """

    def __init__(
        self,
        image: BinnedImage,
        window: tuple[int, int, int, int],
        bins: np.ndarray | None = None,
    ) -> None:
        import cv2

        r0, c0, r1, c1 = window
        n_bins = image.config.n_bins
        self.image = image
        self.window = window
        self.bins = np.arange(n_bins) if bins is None else np.asarray(bins, dtype=np.intp)
        k = len(self.bins)
        lut = np.zeros((256, k + 1), dtype=np.uint8)  # bin value -> channel indicators
        lut[self.bins, np.arange(k)] = 1
        lut[:n_bins, k] = 1  # every counted cell (EXCLUDED is not)
        sub = image.bins[r0:r1, c0:c1]
        if sub.size == 0:
            self.table = np.zeros(((r1 - r0 + 1) * (c1 - c0 + 1), k + 1), dtype=np.int32)
        else:
            self.table = cv2.integral(lut[sub], sdepth=cv2.CV_32S).reshape(-1, k + 1)

    def sums(self, rects: np.ndarray) -> np.ndarray:
        """Counts (R, K + 1) float64 in rectangles (R, 4): the bins', then every counted cell's."""
        ranges = cell_ranges(
            np.reshape(rects, (-1, 4)), self.image.config.scale, self.image.bins.shape
        )
        return self.range_sums(ranges)

    def range_sums(self, ranges: np.ndarray) -> np.ndarray:
        """`sums` of cell ranges (R, 4) from `cell_ranges`."""
        return sum_rects(self.table, rect_corners(ranges, self.window)).astype(np.float64)

    def counts(self, rects: np.ndarray) -> np.ndarray:
        """Counts (R, K) of the bins in rectangles (R, 4) ``(x0, y0, x1, y1)``, full-res px."""
        return self.sums(rects)[:, :-1]


def normalise(counts: np.ndarray) -> np.ndarray:
    """Histograms (..., B) scaled to sum 1 along the last axis; all-zero rows stay zero."""
    total = counts.sum(axis=-1, keepdims=True)
    return counts / np.where(total > 0.0, total, 1.0)


def bhattacharyya_coefficient(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``sum_n sqrt(p(n) q(n))`` over the last axis of normalised histograms (broadcast)."""
    return np.sqrt(p * q).sum(axis=-1)


def bhattacharyya_distance(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Eq. 5: ``B = sqrt(1 - sum_n sqrt(p(n) q(n)))`` in [0, 1]; 1 when either is empty."""
    return np.sqrt(np.clip(1.0 - bhattacharyya_coefficient(p, q), 0.0, 1.0))


def update_references(
    reference: np.ndarray,
    valid: np.ndarray,
    observed: np.ndarray,
    visible_fraction: np.ndarray,
    *,
    rate: float,
    min_visible: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference histograms after one frame; only unoccluded views update them (§3.1.3).

    ``reference``: (T, C, L) reference appearance vectors ``q*`` of T
    targets in C cameras (`IntegralHistogram.histograms`); ``valid``: (T, C)
    bool, whether a reference exists; ``observed``: (T, C, L) the vectors at
    the estimated states;
    ``visible_fraction``: (T, C). Where a view is seen well enough
    (``visible_fraction >= min_visible``) and its observed histogram is not
    empty, a missing reference is set to the observed histogram and an
    existing one becomes ``(1 - rate) q* + rate q``; other views keep theirs.
    ``rate`` 0 freezes the references taken at detection. Returns new arrays.
    """
    if not 0.0 <= rate <= 1.0:
        raise UserInputError(f"appearance update rate: expected a number in [0, 1], got {rate!r}")
    seen = (visible_fraction >= min_visible) & (observed.sum(axis=-1) > 0.0)
    blend = np.where(valid, rate, 1.0)[..., None]
    new = np.where(seen[..., None], (1.0 - blend) * reference + blend * observed, reference)
    return new, valid | seen
