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

from mhbench.trackers.common import BackgroundModel, ForegroundParams, foreground_mask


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
