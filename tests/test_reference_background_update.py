"""Background update with targets present (§4.3, Eq. 11-16) on synthetic images."""

from __future__ import annotations

import numpy as np

from mhbench.trackers.reference.background_update import (
    BackgroundRebuilder,
    LightChangeDetector,
    local_mask,
)

H, W = 20, 30


def _scene(background: np.ndarray, x0: int) -> tuple[np.ndarray, np.ndarray]:
    """The image with a 6 x 8 target at column x0 and its region L."""
    image = background.copy()
    region = np.zeros((H, W), dtype=bool)
    region[6:14, x0 : x0 + 6] = True
    image[region] = (255, 0, 255)
    return image, region


def test_background_is_rebuilt_from_the_regions_the_target_exposes() -> None:
    rng = np.random.default_rng(0)
    new_light = rng.integers(0, 200, size=(H, W, 3), dtype=np.uint8)
    rebuilder = BackgroundRebuilder()
    image, region = _scene(new_light, 2)
    rebuilder.start(image, region)
    assert rebuilder.active and rebuilder.progress == 1 - region.mean()
    assert np.array_equal(rebuilder.reference[~region], new_light[~region])  # Eq. 13
    done = []
    for x0 in range(3, 12):  # one pixel a frame to the right
        image, region = _scene(new_light, x0)
        before = rebuilder.progress
        done.append(rebuilder.update(image, region))
        # one 8-pixel column exposed a frame until the start region is covered
        expected = 8 if x0 <= 8 else 0
        assert round((rebuilder.progress - before) * H * W) == expected
        # never takes a pixel the target covers now
        assert not (rebuilder.covered & region & (rebuilder.reference != new_light).any(-1)).any()
    assert done == [False] * 5 + [True] * 4  # 6 px wide: covered after 6 moves
    assert not rebuilder.active
    assert np.array_equal(rebuilder.reference, new_light)  # the exact new background


def test_a_still_target_keeps_its_region_uncovered() -> None:
    background = np.full((H, W, 3), 90, dtype=np.uint8)
    rebuilder = BackgroundRebuilder()
    image, region = _scene(background, 5)
    rebuilder.start(image, region)
    assert not rebuilder.update(image, region)
    assert rebuilder.covered.sum() == H * W - region.sum()


def test_no_target_takes_the_whole_image_at_once() -> None:
    background = np.full((H, W, 3), 40, dtype=np.uint8)
    rebuilder = BackgroundRebuilder()
    rebuilder.start(background, np.zeros((H, W), dtype=bool))
    assert not rebuilder.active and rebuilder.progress == 1.0


def test_light_change_detector_waits_for_confirmation() -> None:
    detector = LightChangeDetector(confirm=2)
    assert detector.update(["good", "good"]).tolist() == [False, False]
    assert detector.update(["insufficient", "good"]).tolist() == [False, False]
    assert detector.update(["good", "good"]).tolist() == [False, False]  # a one-frame blip
    assert detector.update(["insufficient", "saturated"]).tolist() == [False, False]
    assert detector.update(["insufficient", "saturated"]).tolist() == [True, True]
    assert detector.update(["insufficient", "saturated"]).tolist() == [False, False]
    immediate = LightChangeDetector()
    immediate.update(["good"])
    assert immediate.update(["saturated"]).tolist() == [True]


def test_local_mask_grows_the_target_regions() -> None:
    region = np.zeros((H, W), dtype=bool)
    region[10, 15] = True
    grown = local_mask(region, 2)
    assert grown.sum() == 25 and grown[8:13, 13:18].all()
    assert np.array_equal(local_mask(region, 0), region)


def test_a_light_still_dimming_during_the_rebuild_ends_in_the_last_frame() -> None:
    """With ``refresh`` every free pixel follows the dimming; without, the first frame stays."""
    rng = np.random.default_rng(1)
    base = rng.integers(100, 200, size=(H, W, 3)).astype(np.float64)
    frames = [_scene((base * g).astype(np.uint8), x0) for g, x0 in ((0.9, 2), (0.7, 4), (0.5, 8))]
    fresh, paper = BackgroundRebuilder(), BackgroundRebuilder(refresh=False)
    for r in (fresh, paper):
        r.start(*frames[0])
        for image, region in frames[1:]:
            r.update(image, region)
    last = (base * 0.5).astype(np.uint8)
    free = ~frames[-1][1]
    assert np.array_equal(fresh.reference[free], last[free])
    # the paper's Eq. 15 keeps the 0.9 light where the target never stood
    never = free & ~frames[0][1] & ~frames[1][1]
    assert np.array_equal(paper.reference[never], (base * 0.9).astype(np.uint8)[never])
    assert np.array_equal(fresh.covered, paper.covered)  # D(t) of Eq. 16 either way
