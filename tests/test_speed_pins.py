"""The faster code of issue 18 gives exactly what the code it replaced gave.

Each test runs an optimised piece against a plain version kept here (or the
module's own whole-image path) on synthetic scenes and asserts equality, not
closeness: the tracker's predictions must stay byte-identical.
benchmarks/reference_speed.py ``--baseline`` checks the same on a render.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.trackers.common import BackgroundModel, ForegroundParams, foreground_mask
from mhbench.trackers.reference import likelihood, occlusion
from mhbench.trackers.reference.appearance import BinnedImage, HistogramConfig, IntegralHistogram


def _moving_scene(shape: tuple[int, int], n_frames: int, seed: int) -> tuple[np.ndarray, list]:
    """A textured plate (H, W, 3) and frames over it: coloured blobs that move, a shadow
    that follows them, a static stretch (identical frames) and one frame of noise."""
    rng = np.random.default_rng(seed)
    h, w = shape
    plate = cv2.GaussianBlur(rng.integers(40, 220, (h, w, 3), dtype=np.uint8), (7, 7), 0)
    frames = []
    for k in range(n_frames):
        image = plate.copy()
        t = min(k, n_frames - 4)  # the last frames stand still
        for i, colour in enumerate(((30, 30, 200), (200, 120, 20), (20, 180, 60))):
            x, y = int((0.1 + 0.25 * i) * w + 3 * t * (i + 1)) % w, int(0.3 * h + 2 * t) % h
            cv2.ellipse(image, (x, y), (6 + 2 * i, 14), 10 * i, 0, 360, colour, -1)
            shadow = image[min(y + 14, h - 1) : min(y + 20, h), max(x - 8, 0) : x + 8]
            shadow[:] = (shadow * 0.7).astype(np.uint8)  # darker, same colour
        if k == n_frames // 2:
            image = cv2.add(image, rng.integers(0, 3, image.shape, dtype=np.uint8))
        frames.append(image)
    return plate, frames


@pytest.mark.parametrize(
    ("shape", "params"),
    [
        ((120, 160), ForegroundParams()),
        ((97, 131), ForegroundParams()),  # not a whole number of the 16-px squares
        ((90, 70), ForegroundParams(blur_px=7, open_px=5, close_px=11, min_difference=10.0)),
        ((64, 48), ForegroundParams(blur_px=0, open_px=0, close_px=0)),
    ],
)
def test_incremental_foreground_equals_the_whole_image_test(shape, params) -> None:
    plate, frames = _moving_scene(shape, 14, seed=shape[0])
    dim = (plate * 0.6).astype(np.uint8)
    model = BackgroundModel({"bright": plate, "dim": dim}, params=params)
    for k, image in enumerate(frames):
        if k >= 9:  # the light drops: the other plate, then a set background
            image = (image * 0.62).astype(np.uint8)
        if k == 11:
            model.set_background(dim)
        reference = dim if k >= 9 else plate
        got = model.apply(image)
        np.testing.assert_array_equal(got, foreground_mask(image, reference, params))


def test_incremental_foreground_sees_a_closing_reach_past_the_changed_squares() -> None:
    """A bar moving 1 px a frame towards a still one: the closing (7 px) fills the gap
    between them in pixels that did not change, up to 10 px from those that did."""
    plate = np.full((64, 96, 3), 110, dtype=np.uint8)
    plate[:, :, 1] = np.linspace(90, 130, 96).astype(np.uint8)  # a gradient under the blur
    model = BackgroundModel({"only": plate})
    for x in range(20, 47):
        image = plate.copy()
        image[16:48, 50:54] = (20, 20, 230)  # still
        image[16:48, x - 3 : x] = (230, 40, 20)  # moving, its right edge at x
        np.testing.assert_array_equal(model.apply(image), foreground_mask(image, plate))


def test_incremental_foreground_hands_out_masks_it_does_not_change_later() -> None:
    plate, frames = _moving_scene((80, 96), 6, seed=1)
    model = BackgroundModel({"only": plate})
    masks = [model.apply(f) for f in frames]
    for mask, image in zip(masks, frames, strict=True):
        np.testing.assert_array_equal(mask, foreground_mask(image, plate))
    masks[-1][:] = 1  # a caller writing into its mask does not reach the model
    np.testing.assert_array_equal(model.apply(frames[-1]), foreground_mask(frames[-1], plate))


# ---- the likelihood's few-rectangle counts, the occlusion test's painting


def test_direct_counts_equal_the_integral_histogram() -> None:
    rng = np.random.default_rng(3)
    config = HistogramConfig()
    bins = rng.integers(0, config.n_bins, (40, 60)).astype(np.uint8)
    bins[rng.random(bins.shape) < 0.1] = 255  # EXCLUDED cells
    image = BinnedImage(bins, config)
    support = np.sort(rng.choice(config.n_bins, 23, replace=False))
    window = np.array([5, 7, 31, 50])
    for _ in range(20):  # ranges inside, across and outside the window, some empty
        lo = rng.integers(-5, 45, (likelihood._DIRECT_RANGES, 2))
        ranges = np.concatenate([lo, lo + rng.integers(-2, 20, lo.shape)], axis=1)
        got = likelihood._range_counts(image, window, ranges, support)
        want = IntegralHistogram(image, tuple(window.tolist()), support).range_sums(ranges)
        assert got.dtype == want.dtype and np.array_equal(got, want)


def _painted_far_to_near(cameras, centres, size, config) -> tuple[list[np.ndarray], np.ndarray]:
    """The label maps and visible fractions (N, C) as occlusion_test made them before
    issue 18: the whole coverage of every target, painted one at a time, far to near."""
    c = np.asarray(centres, dtype=np.float64)
    uv = occlusion.project_vertices(cameras, occlusion.box_vertices(c, size))
    labels, visible = [], np.zeros((len(c), len(cameras)))
    for m, cam in enumerate(cameras):
        h, w = round(cam.height * config.scale), round(cam.width * config.scale)
        far_first = np.argsort(-np.linalg.norm(c - cam.center, axis=1), kind="stable")
        seen = [i for i in far_first if np.isfinite(uv[m, i]).all()]
        polys = [occlusion._region_polygon(uv[m, i], config.region) for i in seen]
        cells = [(p.astype(np.float64) + 0.5) * config.scale - 0.5 for p in polys]
        label = np.full((h, w), -1, dtype=np.int16)
        covers = occlusion.raster_convex(cells, (h, w))
        for i, cover in zip(seen, covers, strict=True):
            label[cover] = i
        for i, cover in zip(seen, covers, strict=True):
            visible[i, m] = np.count_nonzero(label[cover] == i) / max(cover.sum(), 1)
        labels.append(label)
    return labels, visible


@pytest.mark.parametrize("region", ["hull", "obb", "aabb"])
def test_occlusion_labels_equal_painting_far_to_near(region) -> None:
    rng = np.random.default_rng(7)
    K = np.array([[105.0, 0.0, 79.5], [0.0, 105.0, 59.5], [0.0, 0.0, 1.0]])
    cameras = [
        Camera.look_at((x, y, 2.6), (0.0, 0.0, 0.9), K=K, width=160, height=120, name=f"c{i}")
        for i, (x, y) in enumerate(((-2.8, -2.8), (2.8, -2.8), (2.8, 2.8), (-2.8, 2.8)))
    ]
    small = np.array([[52.5, 0.0, 39.5], [0.0, 52.5, 29.5], [0.0, 0.0, 1.0]])
    cameras.append(  # another label-map size
        Camera.look_at((0.0, 3.5, 1.5), (0.0, 0.0, 0.9), K=small, width=80, height=60, name="s")
    )
    config = occlusion.OcclusionConfig(region=region)
    for n in (0, 1, 6, 9):
        centres = np.column_stack([rng.uniform(-3.2, 3.2, (n, 2)), np.full(n, 0.875)])
        size = np.array([0.5, 0.5, 1.75])
        got = occlusion.occlusion_test(cameras, centres, size, None, config)
        labels, visible = _painted_far_to_near(cameras, centres, size, config)
        for a, b in zip(got.labels, labels, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        assert np.array_equal(got.visible_fraction, visible)
