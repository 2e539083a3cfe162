"""Appearance model (paper §3, §3.1.4): 2D joint H-S histograms and the Bhattacharyya distance.

A target's appearance in each camera is a normalised joint histogram of the
hue and saturation of the pixels in its image region. The particle filter
needs such a histogram for every hypothesis in every camera, so the regions
are axis-aligned rectangles queried from an integral histogram (one integral
image per bin, built once per camera and frame; a rectangle's histogram is
then 4 look-ups per bin whatever its size).

The paper gives no bin counts; the default 10 x 10 (hue x saturation) bins
follow Pérez et al. (2002), "Color-based probabilistic tracking", whose H-S
histograms and Bhattacharyya likelihood the paper's Eq. 5-6 take up. Pixels
with too little saturation or value have no reliable hue and are left out
(``min_saturation``, ``min_value``); so are pixels outside a foreground mask
when one is given (the paper builds the HSV image from the background-
segmented one, §3.1.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mhbench.errors import UserInputError

__all__ = [
    "EXCLUDED",
    "HistogramConfig",
    "IntegralHistogram",
    "bhattacharyya_coefficient",
    "bhattacharyya_distance",
    "bin_image",
    "normalise",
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

    ``h_bins`` x ``s_bins`` bins (at most 255 in all) over hue [0, 180) and
    saturation [0, 256) (OpenCV's HSV ranges). Pixels with saturation below
    ``min_saturation`` or value below ``min_value`` (0-255) are not counted.
    ``scale``: the integral histogram is built on the image subsampled by
    this factor in (0, 1] (cell ``(c, r)`` is centred on full-resolution pixel
    ``((c + 0.5) / scale - 0.5, (r + 0.5) / scale - 0.5)``).
    ``background_bin``: with a foreground mask, count background pixels in
    one extra bin (True) instead of leaving them out (False). Left out, a
    region that holds a sliver of the target has the target's histogram and
    matches as well as one centred on it; counted, the share of background
    tells them apart, while the background's colours (which change as the
    target moves) still do not enter the comparison.
    """

    h_bins: int = 10
    s_bins: int = 10
    min_saturation: int = 0
    min_value: int = 0
    scale: float = 0.5
    background_bin: bool = True
    parts: int = 2

    def __post_init__(self) -> None:
        if not (self.h_bins >= 1 and self.s_bins >= 1 and self.h_bins * self.s_bins < EXCLUDED - 1):
            raise UserInputError(
                f"histogram bins: expected h_bins, s_bins >= 1 with h_bins * s_bins < {EXCLUDED - 1}, "
                f"got {self.h_bins} x {self.s_bins}"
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
    import cv2

    H, W = hsv.shape[:2]
    cells = subsample(hsv, config.scale)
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
        if mask.shape != (H, W):
            raise UserInputError(f"bin_image: mask shape {mask.shape} is not the image's {(H, W)}")
        background = subsample(mask, config.scale) == 0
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


def rect_corners(rects: np.ndarray, scale: float, shape: tuple[int, int]) -> np.ndarray:
    """Flat indices (4, R) into an (h+1, w+1) integral table of the cells in each rectangle.

    ``rects``: (R, 4) ``(x0, y0, x1, y1)`` in full-resolution pixels,
    inclusive; a cell counts when its centre lies in the rectangle. Rows are
    the corners ``(y1, x1), (y0, x1), (y1, x0), (y0, x0)`` of the half-open
    cell ranges, so a sum is ``T[0] - T[1] - T[2] + T[3]``. Rectangles with
    NaN or no cell inside give equal corners (a sum of 0).
    """
    h, w = shape
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
    cell = (r + 0.5) * scale - 0.5
    bad = ~np.all(np.isfinite(cell), axis=1)
    cell[bad] = 0.0
    lo = np.ceil(cell[:, :2])
    hi = np.floor(cell[:, 2:]) + 1.0
    c0 = np.clip(lo[:, 0], 0, w).astype(np.intp)
    r0 = np.clip(lo[:, 1], 0, h).astype(np.intp)
    c1 = np.maximum(np.clip(hi[:, 0], 0, w).astype(np.intp), c0)
    r1 = np.maximum(np.clip(hi[:, 1], 0, h).astype(np.intp), r0)
    c1[bad], r1[bad] = c0[bad], r0[bad]
    stride = w + 1
    return np.stack([r1 * stride + c1, r0 * stride + c1, r1 * stride + c0, r0 * stride + c0])


def sum_rects(table: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Per-rectangle sums (R, K) from K flattened integral images (K, (h+1)*(w+1)).

    ``corners``: (4, R) from `rect_corners`.
    """
    t = np.take(table, corners, axis=1)  # (K, 4, R)
    return (t[:, 0] - t[:, 1] - t[:, 2] + t[:, 3]).T


class IntegralHistogram:
    """Integral histogram of a bin image: any rectangle's H-S histogram in O(bins).

    ``bins``: (h, w) uint8 from `bin_image` with ``config``. Stores an int32
    table (n_bins, (h+1)*(w+1)).
    """

    def __init__(self, bins: np.ndarray, config: HistogramConfig) -> None:
        import cv2

        h, w = bins.shape
        self.shape = (h, w)
        self.config = config
        table = np.empty((config.n_bins, h + 1, w + 1), dtype=np.int32)
        for k in range(config.n_bins):
            cv2.integral((bins == k).view(np.uint8), table[k], sdepth=cv2.CV_32S)
        self.table = table.reshape(config.n_bins, -1)

    @classmethod
    def from_hsv(
        cls, hsv: np.ndarray, config: HistogramConfig, mask: np.ndarray | None = None
    ) -> IntegralHistogram:
        """The integral histogram of an HSV image (H, W, 3) uint8 (see `bin_image`)."""
        return cls(bin_image(hsv, config, mask), config)

    def counts(self, rects: np.ndarray) -> np.ndarray:
        """Pixel counts (R, n_bins) float64 of rectangles (R, 4) ``(x0, y0, x1, y1)``, full-res px."""
        corners = rect_corners(rects, self.config.scale, self.shape)
        return sum_rects(self.table, corners).astype(np.float64)

    def part_counts(self, rects: np.ndarray) -> np.ndarray:
        """Counts (R, parts, n_bins) of each rectangle's ``parts`` horizontal bands, top first."""
        r = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
        k = self.config.parts
        if k == 1:
            return self.counts(r)[:, None, :]
        edges = r[:, 1:2] + (r[:, 3:4] - r[:, 1:2]) * (np.arange(k + 1) / k)  # (R, k+1)
        bands = np.empty((len(r), k, 4))
        bands[..., 0], bands[..., 2] = r[:, :1], r[:, 2:3]
        bands[..., 1], bands[..., 3] = edges[:, :-1], edges[:, 1:]
        return self.counts(bands.reshape(-1, 4)).reshape(len(r), k, -1)

    def histograms(self, rects: np.ndarray) -> np.ndarray:
        """Appearance vectors (R, parts * n_bins) of rectangles (R, 4), summing to 1.

        Each band's histogram is normalised and weighted ``1 / parts``, so the
        Bhattacharyya coefficient of two such vectors is the mean of the
        bands' coefficients. An empty band contributes zeros.
        """
        c = self.part_counts(rects)
        return (normalise(c) / c.shape[1]).reshape(len(c), -1)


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
