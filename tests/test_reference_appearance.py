"""Reference tracker, appearance: H-S bins, integral histograms, Bhattacharyya (Eq. 5), updates."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mhbench.errors import UserInputError
from mhbench.trackers.reference.appearance import (
    EXCLUDED,
    BinnedImage,
    HistogramConfig,
    bhattacharyya_coefficient,
    bhattacharyya_distance,
    bin_image,
    normalise,
    subsample,
    update_references,
)


def random_hsv(h: int = 48, w: int = 64, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    hue = rng.integers(0, 180, (h, w))
    sv = rng.integers(0, 256, (h, w, 2))
    return np.dstack([hue, sv]).astype(np.uint8)


def brute_counts(bins: np.ndarray, rect, scale: float, n_bins: int) -> np.ndarray:
    """Counts of the cells whose centre (in full-resolution pixels) lies in the rectangle."""
    h, w = bins.shape
    cx = (np.arange(w) + 0.5) / scale - 0.5
    cy = (np.arange(h) + 0.5) / scale - 0.5
    x0, y0, x1, y1 = rect
    inside = ((cy >= y0) & (cy <= y1))[:, None] & ((cx >= x0) & (cx <= x1))[None, :]
    return np.bincount(bins[inside].ravel(), minlength=256)[:n_bins]


def test_bin_of_known_pixels():
    cfg = HistogramConfig(h_bins=10, s_bins=10, scale=1.0)
    hsv = np.array([[[90, 128, 200], [0, 0, 0], [179, 255, 255]]], dtype=np.uint8)
    # (90 * 10 // 180) * 10 + 128 * 10 // 256 = 55; the last hue bin is 9, last sat bin 9
    assert bin_image(hsv, cfg).tolist() == [[55, 0, 99]]
    dark = HistogramConfig(min_saturation=20, min_value=50, scale=1.0)
    assert bin_image(hsv, dark).tolist() == [[55, EXCLUDED, 99]]


def test_mask_background_bin_or_excluded():
    hsv = np.array([[[90, 128, 200], [30, 40, 90]]], dtype=np.uint8)
    mask = np.array([[1, 0]], dtype=np.uint8)
    with_bin = HistogramConfig(scale=1.0, background_bin=True)
    assert with_bin.n_bins == 101
    assert bin_image(hsv, with_bin, mask).tolist() == [[55, 100]]
    without = HistogramConfig(scale=1.0, background_bin=False)
    assert without.n_bins == 100
    assert bin_image(hsv, without, mask).tolist() == [[55, EXCLUDED]]
    with pytest.raises(UserInputError, match="mask shape"):
        bin_image(hsv, with_bin, np.ones((2, 2), np.uint8))


def test_binning_bgr_equals_binning_its_hsv():
    rng = np.random.default_rng(5)
    bgr = rng.integers(0, 256, (48, 64, 3)).astype(np.uint8)
    mask = (rng.random((48, 64)) > 0.5).astype(np.uint8)
    for scale in (1.0, 0.5, 0.25):
        cfg = HistogramConfig(scale=scale, min_saturation=30)
        want = BinnedImage.from_hsv(cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV), cfg, mask).bins
        np.testing.assert_array_equal(BinnedImage.from_bgr(bgr, cfg, mask).bins, want)


def test_subsample_picks_cell_centres():
    img = np.arange(8 * 6).reshape(6, 8)
    # scale 0.5: cell c is centred on pixel 2c + 0.5, it takes pixel 2c + 1
    np.testing.assert_array_equal(subsample(img, 0.5), img[1::2, 1::2])
    assert subsample(np.zeros((7, 9)), 0.5).shape == (4, 4)  # round(3.5), round(4.5)


@pytest.mark.parametrize("scale", [1.0, 0.5, 0.25])
def test_integral_counts_equal_brute_force(scale):
    hsv = random_hsv()
    cfg = HistogramConfig(h_bins=6, s_bins=5, scale=scale, parts=1)
    bins = bin_image(hsv, cfg)
    image = BinnedImage(bins, cfg)
    ih = image.integral()  # the whole image
    rng = np.random.default_rng(1)
    x0, y0 = rng.uniform(-10, 60, 50), rng.uniform(-10, 45, 50)
    rects = np.stack([x0, y0, x0 + rng.uniform(0, 30, 50), y0 + rng.uniform(0, 30, 50)], 1)
    rects[0] = [-100, -100, 500, 500]  # the whole image
    rects[1] = [70, 10, 90, 20]  # right of the image
    got = ih.counts(rects)
    want = np.stack([brute_counts(bins, r, scale, cfg.n_bins) for r in rects])
    np.testing.assert_array_equal(got, want)
    assert got[0].sum() == bins.size and got[1].sum() == 0
    assert np.all(ih.counts(np.full((1, 4), np.nan)) == 0)
    # an integral over the window the rectangles span gives the same counts
    some = np.array([[10.0, 10.0, 20.0, 18.0], [12.0, 5.0, 25.0, 15.0]])
    local = image.integral(some)
    np.testing.assert_array_equal(
        local.counts(some), [brute_counts(bins, r, scale, cfg.n_bins) for r in some]
    )
    r0, c0, r1, c1 = local.window
    assert (r1 - r0) * (c1 - c0) < bins.size / 4
    # direct counting (for a few rectangles) agrees, band by band
    np.testing.assert_array_equal(image.part_counts(rects)[:, 0], want)


def test_integral_of_selected_bins_and_the_total():
    hsv = random_hsv()
    hsv[:10, :, 1] = 5  # low saturation: excluded below
    cfg = HistogramConfig(h_bins=4, s_bins=4, min_saturation=10, scale=0.5)
    image = BinnedImage.from_hsv(hsv, cfg)
    rects = np.array([[0.0, 0.0, 63.0, 47.0], [5.0, 3.0, 30.0, 40.0], [40.0, 30.0, 50.0, 45.0]])
    full = image.integral(rects).counts(rects)
    chosen = np.array([1, 7, 15])
    sums = image.integral(rects, chosen).sums(rects)
    np.testing.assert_array_equal(sums[:, :3], full[:, chosen])
    # the last column counts every cell that is not excluded
    np.testing.assert_array_equal(sums[:, 3], full.sum(axis=1))
    assert sums[0, 3] == np.count_nonzero(image.bins != EXCLUDED) < image.bins.size


def test_parts_are_stacked_bands():
    hsv = np.zeros((40, 20, 3), dtype=np.uint8)
    hsv[:20, :, :2] = (0, 255)  # top half red, saturated: bin 9
    hsv[20:, :, :2] = (120, 255)  # bottom half blue: bin (120*10//180)*10 + 9 = 69
    cfg = HistogramConfig(scale=1.0, parts=2, background_bin=False)
    image = BinnedImage.from_hsv(hsv, cfg)
    rect = np.array([[-0.5, -0.5, 19.5, 39.5]])
    parts = image.part_counts(rect)[0]
    assert parts[0, 9] == 400 and parts[1, 69] == 400
    vec = image.histograms(rect)[0]
    assert vec.shape == (200,) and vec.sum() == pytest.approx(1.0)
    assert vec[9] == 0.5 and vec[100 + 69] == 0.5
    # the same colours upside down match only in the bins they share: coefficient 0
    flipped = BinnedImage.from_hsv(hsv[::-1].copy(), cfg).histograms(rect)[0]
    assert bhattacharyya_coefficient(vec, flipped) == 0.0
    single = HistogramConfig(scale=1.0, parts=1, background_bin=False)
    a = BinnedImage.from_hsv(hsv, single).histograms(rect)[0]
    b = BinnedImage.from_hsv(hsv[::-1].copy(), single).histograms(rect)[0]
    assert bhattacharyya_distance(a, b) == pytest.approx(0.0, abs=1e-7)


def test_bhattacharyya_known_pairs():
    p = np.array([0.5, 0.5, 0.0])
    q = np.array([1.0, 0.0, 0.0])
    assert bhattacharyya_coefficient(p, q) == pytest.approx(np.sqrt(0.5))
    assert bhattacharyya_distance(p, q) == pytest.approx(np.sqrt(1 - np.sqrt(0.5)))
    assert bhattacharyya_distance(p, p) == pytest.approx(0.0, abs=1e-7)
    assert bhattacharyya_distance(q, np.array([0.0, 0.0, 1.0])) == 1.0
    assert bhattacharyya_distance(q, np.zeros(3)) == 1.0  # empty region
    # broadcasting: (2, 3) against (3,)
    np.testing.assert_allclose(
        bhattacharyya_distance(np.stack([p, q]), q), [0.5412, 0.0], atol=1e-4
    )


def test_normalise_keeps_empty_rows_zero():
    out = normalise(np.array([[2.0, 2.0], [0.0, 0.0]]))
    np.testing.assert_array_equal(out, [[0.5, 0.5], [0.0, 0.0]])


def test_reference_update_only_from_unoccluded_views():
    ref = np.array([[[1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]])  # (T=1, C=3, B=2)
    valid = np.array([[True, False, True]])
    obs = np.array([[[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]]])
    vis = np.array([[1.0, 0.95, 0.5]])  # the third view is half occluded
    new, new_valid = update_references(ref, valid, obs, vis, rate=0.25, min_visible=0.9)
    np.testing.assert_allclose(new[0, 0], [0.75, 0.25])  # blended
    np.testing.assert_allclose(new[0, 1], [0.0, 1.0])  # first reference: taken as observed
    np.testing.assert_allclose(new[0, 2], [1.0, 0.0])  # occluded: unchanged
    assert new_valid.tolist() == [[True, True, True]]
    frozen, _ = update_references(ref, valid, obs, vis, rate=0.0, min_visible=0.9)
    np.testing.assert_allclose(frozen[0, 0], [1.0, 0.0])
    empty, still = update_references(ref, valid, np.zeros_like(obs), vis, rate=0.5, min_visible=0.9)
    np.testing.assert_array_equal(empty, ref)
    assert still.tolist() == valid.tolist()
    with pytest.raises(UserInputError, match="update rate"):
        update_references(ref, valid, obs, vis, rate=1.5, min_visible=0.9)


def test_config_is_validated():
    with pytest.raises(UserInputError, match="histogram bins"):
        HistogramConfig(h_bins=16, s_bins=16)
    with pytest.raises(UserInputError, match="min_value"):
        HistogramConfig(min_value=300)
    with pytest.raises(UserInputError, match="histogram scale"):
        HistogramConfig(scale=0.0)
    with pytest.raises(UserInputError, match="histogram parts"):
        HistogramConfig(parts=0)
