"""Reference tracker, likelihoods (§3.1.4, Eq. 5-9) on synthetic views with known answers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.errors import MhbenchError, UserInputError
from mhbench.trackers.reference.appearance import BinnedImage, HistogramConfig
from mhbench.trackers.reference.likelihood import (
    CameraCues,
    LikelihoodConfig,
    MotionIntegral,
    colour_distances,
    evaluate,
    flow_distances,
    fuse,
    hypothesis_motion,
    hypothesis_rects,
    log_likelihood,
    view_weights,
)
from mhbench.trackers.reference.occlusion import occlusion_test
from mhbench.trackers.reference.preprocess import MotionField, to_hsv

W, H, F = 160, 120, 120.0
SIZE = np.array([0.5, 0.3, 1.8])
TRUTH = np.array([0.2, -0.1, 0.9])


def cameras() -> list[Camera]:
    K = np.array([[F, 0.0, (W - 1) / 2], [0.0, F, (H - 1) / 2], [0.0, 0.0, 1.0]])
    return [
        Camera.look_at((5.0, 0.0, 1.5), (0.0, 0.0, 0.9), K=K, width=W, height=H, name="east"),
        Camera.look_at((0.0, -5.0, 1.5), (0.0, 0.0, 0.9), K=K, width=W, height=H, name="south"),
    ]


def scene_images(cams: list[Camera]) -> list[np.ndarray]:
    """Grey views with the true box painted red above (shirt) and blue below (trousers)."""
    out = []
    rects = hypothesis_rects(cams, TRUTH[None, None, :], SIZE)
    for cam, r in zip(cams, rects[:, 0, 0], strict=True):
        img = np.full((cam.height, cam.width, 3), 128, dtype=np.uint8)
        x0, y0, x1, y1 = (round(v) for v in r)
        mid = (y0 + y1) // 2
        img[y0:mid, x0 : x1 + 1] = (30, 30, 220)
        img[mid : y1 + 1, x0 : x1 + 1] = (200, 60, 20)
        out.append(img)
    return out


def cues_and_reference(cfg: HistogramConfig):
    cams = cameras()
    cues = [CameraCues(BinnedImage.from_hsv(to_hsv(img), cfg)) for img in scene_images(cams)]
    rects = hypothesis_rects(cams, TRUTH[None, None, :], SIZE)
    reference = np.stack([c.image.histograms(rects[m, 0]) for m, c in enumerate(cues)], axis=1)
    return cams, cues, reference  # reference: (T=1, C=2, L)


@pytest.mark.parametrize("parts", [1, 2])
def test_colour_distance_is_zero_at_the_truth_and_grows_away(parts):
    cams, cues, reference = cues_and_reference(HistogramConfig(scale=1.0, parts=parts))
    offsets = np.linspace(-0.6, 0.6, 13)
    positions = np.tile(TRUTH, (1, 13, 1))
    positions[0, :, 0] += offsets  # along x: sideways for the south camera
    rects = hypothesis_rects(cams, positions, SIZE)
    d = colour_distances(cues, rects, reference)
    assert d.shape == (1, 13, 2)
    assert d[0, 6] == pytest.approx([0.0, 0.0], abs=1e-6)
    south = d[0, :, 1]
    assert np.all(np.diff(south[:7]) <= 1e-12) and np.all(np.diff(south[6:]) >= -1e-12)
    assert south[0] > 0.5 and south[-1] > 0.5
    # a hypothesis outside every image has distance 1
    far = hypothesis_rects(cams, np.array([[[0.0, 0.0, -50.0]]]), SIZE)
    np.testing.assert_allclose(colour_distances(cues, far, reference), 1.0)


def test_two_parts_tell_swapped_colours_apart():
    cfg1, cfg2 = HistogramConfig(scale=1.0, parts=1), HistogramConfig(scale=1.0, parts=2)
    cams = cameras()
    img = scene_images(cams)[0]
    rects = hypothesis_rects(cams, TRUTH[None, None, :], SIZE)[:1]
    flipped = img[::-1].copy()  # the box upside down: trousers on top
    rect_flipped = rects.copy()
    rect_flipped[..., 1], rect_flipped[..., 3] = H - 1 - rects[..., 3], H - 1 - rects[..., 1]
    for cfg, same in ((cfg1, True), (cfg2, False)):
        ref = BinnedImage.from_hsv(to_hsv(img), cfg).histograms(rects[0, 0])[None, None]
        cue = CameraCues(BinnedImage.from_hsv(to_hsv(flipped), cfg))
        d = colour_distances([cue], rect_flipped, ref)[0, 0, 0]
        assert (d < 0.05) == same


def test_log_likelihood_forms_by_hand():
    d = np.array([[[0.1, 0.2]]])
    w = np.array([[1.0, 0.5]])
    gauss = log_likelihood(d, w, 0.02, "gaussian")
    assert gauss[0, 0] == pytest.approx(-(0.01 / 0.02 + 0.5 * 0.04 / 0.02))
    printed = log_likelihood(d, w, 0.02, "paper_log")
    assert printed[0, 0] == pytest.approx(-(math.log(0.5) + 0.5 * math.log(2.0)))
    # the printed form is unbounded at d = 0; the clip keeps it finite
    assert log_likelihood(np.zeros((1, 1, 1)), np.ones((1, 1)), 0.02, "paper_log")[0, 0] == (
        pytest.approx(-math.log(1e-6 / 0.02))
    )
    # zero-weight views and NaN distances do not count; none counting gives 0
    d2 = np.array([[[0.1, np.nan, 0.9]]])
    w2 = np.array([[1.0, 1.0, 0.0]])
    assert log_likelihood(d2, w2, 0.02)[0, 0] == pytest.approx(-0.5)
    assert log_likelihood(d2, np.zeros((1, 3)), 0.02)[0, 0] == 0.0


def test_fusion_eq9_sum_and_product():
    lc = np.array([[0.0, -2.0]])
    lf = np.array([[-1.0, -1.0]])
    s = fuse(lc, lf, 0.75, 0.25, "sum")
    np.testing.assert_allclose(np.exp(s), 0.75 * np.exp(lc) + 0.25 * np.exp(lf))
    np.testing.assert_allclose(fuse(lc, lf, 3.0, 1.0, "product"), 0.75 * lc + 0.25 * lf)
    np.testing.assert_allclose(fuse(lc, None, 0.5, 0.5), lc)  # flow missing: colour only
    np.testing.assert_allclose(fuse(lc, lf, 0.0, 1.0), lf)
    # per-target weights; a target with both weights 0 gets no information (0)
    two_c, two_f = np.vstack([lc, lc]), np.vstack([lf, lf])
    out = fuse(two_c, two_f, np.array([1.0, 0.0]), np.array([0.0, 0.0]))
    np.testing.assert_allclose(out, [[0.0, -2.0], [0.0, 0.0]])
    with pytest.raises(UserInputError, match="fusion"):
        fuse(lc, lf, fusion="max")


def axis_camera() -> Camera:
    K = np.array([[100.0, 0.0, (W - 1) / 2], [0.0, 100.0, (H - 1) / 2], [0.0, 0.0, 1.0]])
    return Camera(K=K, dist=(), R=np.eye(3), t=np.zeros(3), width=W, height=H)


def test_motion_integral_means_with_and_without_mask():
    flow = np.zeros((60, 80, 2), dtype=np.float32)
    flow[:, 40:, 0] = 4.0  # the right half moves 4 px/frame to the right
    field = MotionField(flow=flow, scale=0.5, image_shape=(H, W))
    rects = np.array([[0.0, 0.0, 79.0, 119.0], [80.0, 0.0, 159.0, 119.0], [40.0, 0, 119.0, 119]])
    mask = np.zeros((H, W), dtype=np.uint8)
    mask[:, 100:] = 1  # only the moving part is foreground
    for scale in (0.5, 0.25):  # the field as computed, and area-averaged to a coarser grid
        mi = MotionIntegral(field, scale=scale)
        assert mi.shape == (round(H * scale), round(W * scale))
        np.testing.assert_allclose(mi.mean(rects), [[0.0, 0.0], [4.0, 0.0], [2.0, 0.0]])
        masked = MotionIntegral(field, mask, scale=scale)
        np.testing.assert_allclose(masked.mean(rects), [[0.0, 0.0], [4.0, 0.0], [4.0, 0.0]])
    with pytest.raises(MhbenchError, match="mask shape"):
        MotionIntegral(field, np.ones((10, 10), np.uint8))


def test_flow_distance_is_zero_for_the_true_velocity():
    cam = axis_camera()
    dt = 0.1
    # a box 10 m ahead moving 3 m/s along x projects 100 * 3 * 0.1 / 10 = 3 px/frame
    flow = np.zeros((60, 80, 2), dtype=np.float32)
    flow[..., 0] = 3.0
    cues = [
        CameraCues(
            BinnedImage.from_hsv(np.zeros((H, W, 3), np.uint8), HistogramConfig()),
            MotionIntegral(MotionField(flow=flow, scale=0.5, image_shape=(H, W))),
        )
    ]
    states = np.array([[[0.0, 0.0, 10.0, 3.0, 0.0, 0.0], [0.0, 0.0, 10.0, 0.0, 0.0, 0.0]]])
    predicted = hypothesis_motion([cam], states, dt)
    np.testing.assert_allclose(predicted[0, 0], [[3.0, 0.0], [0.0, 0.0]], atol=1e-9)
    size = np.array([1.0, 1.0, 1.0])  # 1 m cube: its region is 100/9.5 px tall
    rects = hypothesis_rects([cam], states[..., :3], size)
    d = flow_distances(cues, rects, predicted)
    height = rects[0, 0, 1, 3] - rects[0, 0, 1, 1]
    np.testing.assert_allclose(d[0, :, 0], [0.0, 3.0 / height], atol=1e-9)
    no_motion = [CameraCues(cues[0].image, None)]
    assert np.all(np.isnan(flow_distances(no_motion, rects, predicted)))


def test_view_weights_follow_the_occlusion_test():
    cam = axis_camera()
    occ = occlusion_test([cam], [[0.0, 0.0, 10.0], [-0.5, 0.0, 5.0]], [1.0, 1.0, 1.0])
    np.testing.assert_allclose(view_weights(occ)[:, 0], [0.5, 1.0], atol=0.03)
    np.testing.assert_allclose(view_weights(occ, occlusion_weighting=False)[:, 0], [1.0, 1.0])


def test_evaluate_ranks_the_truth_first_and_switches_modalities():
    cams, cues, reference = cues_and_reference(HistogramConfig(scale=0.5))
    rng = np.random.default_rng(0)
    states = np.zeros((1, 50, 6))
    states[0, :, :3] = TRUTH + rng.normal(0.0, 0.3, (50, 3)) * [1, 1, 0]
    states[0, 0, :3] = TRUTH
    valid = np.ones((1, 2), dtype=bool)
    occ = occlusion_test(cams, TRUTH[None], SIZE)
    res = evaluate(cams, cues, states, SIZE, reference, valid, occ, 0.1, w_flow=0.0)
    assert res.log_global.shape == (1, 50) and res.log_flow is None
    assert int(np.argmax(res.log_global[0])) == 0
    np.testing.assert_allclose(res.log_global, res.log_colour)
    # without a valid reference the colour term says nothing
    blind = evaluate(cams, cues, states, SIZE, reference, ~valid, occ, 0.1)
    np.testing.assert_array_equal(blind.log_global, 0.0)
    # no motion fields: the flow weight alone gives no information either
    flow_only = evaluate(cams, cues, states, SIZE, reference, valid, occ, 0.1, w_colour=0.0)
    assert flow_only.log_colour is None and flow_only.log_flow is None
    np.testing.assert_array_equal(flow_only.log_global, 0.0)


def test_evaluate_weighs_occluded_views_less_unless_switched_off():
    cams, cues, reference = cues_and_reference(HistogramConfig(scale=0.5))
    states = np.zeros((1, 3, 6))
    states[0, :, :3] = TRUTH + np.array([[0.2, 0.1, 0.0], [-0.1, 0.3, 0.0], [0.0, 0.0, 0.0]])
    valid = np.ones((1, 2), dtype=bool)
    full = occlusion_test(cams, TRUTH[None], SIZE)
    half = dataclasses.replace(full, visible_fraction=np.array([[0.5, 1.0]]))
    lam = 0.02
    for weighting, w0 in ((True, 0.5), (False, 1.0)):
        cfg = LikelihoodConfig(colour_lambda=lam, occlusion_weighting=weighting)
        res = evaluate(cams, cues, states, SIZE, reference, valid, half, 0.1, cfg, w_flow=0.0)
        d = res.colour_distance[0]
        np.testing.assert_allclose(res.log_colour[0], -(w0 * d[:, 0] ** 2 + d[:, 1] ** 2) / lam)


def test_config_is_validated():
    with pytest.raises(UserInputError, match="colour_lambda"):
        LikelihoodConfig(colour_lambda=0.0)
    with pytest.raises(UserInputError, match="likelihood form"):
        LikelihoodConfig(form="laplace")
    with pytest.raises(UserInputError, match="likelihood fusion"):
        LikelihoodConfig(fusion="max")
