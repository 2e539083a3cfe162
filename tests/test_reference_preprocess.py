"""Reference tracker, pre-processing (§3.1.1): HSV conversion and optical flow."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from mhbench.errors import UserInputError
from mhbench.trackers.reference.preprocess import (
    FlowConfig,
    OpticalFlow,
    Preprocessor,
    to_gray,
    to_hsv,
)


def textured(h: int = 120, w: int = 160, seed: int = 0) -> np.ndarray:
    """A smooth random texture (H, W, 3) uint8 with structure at several scales."""
    rng = np.random.default_rng(seed)
    noise = rng.random((h // 4, w // 4)).astype(np.float32)
    big = cv2.resize(noise, (w, h), interpolation=cv2.INTER_CUBIC)
    fine = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), 1.5)
    gray = np.clip((0.6 * big + 0.4 * fine) * 255, 0, 255).astype(np.uint8)
    return cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)


def shifted(image: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """The image content moved by (dx, dy) pixels (sub-pixel, reflected borders)."""
    M = np.array([[1.0, 0.0, dx], [0.0, 1.0, dy]])
    h, w = image.shape[:2]
    return cv2.warpAffine(image, M, (w, h), flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)


def test_hsv_of_known_colours():
    bgr = np.array([[[0, 0, 255], [255, 0, 0], [0, 255, 0], [128, 128, 128]]], dtype=np.uint8)
    hsv = to_hsv(bgr)
    assert hsv[0].tolist() == [[0, 255, 255], [120, 255, 255], [60, 255, 255], [0, 0, 128]]


def test_gray_scale_and_bad_input():
    img = textured()
    assert to_gray(img, 0.5).shape == (60, 80)
    with pytest.raises(UserInputError, match="uint8 BGR"):
        to_hsv(img.astype(np.float32))
    with pytest.raises(UserInputError, match="uint8 BGR"):
        to_gray(img[..., 0])


@pytest.mark.parametrize(
    ("method", "scale"), [("dis", 0.5), ("dis", 1.0), ("farneback", 0.5), ("farneback", 1.0)]
)
def test_flow_recovers_a_known_shift(method, scale):
    img = textured()
    dx, dy = 2.4, -1.6
    flow = OpticalFlow(FlowConfig(method=method, scale=scale))
    assert flow(img) is None  # no previous image yet
    field = flow(shifted(img, dx, dy))
    assert field is not None
    assert field.scale == scale
    assert field.flow.shape == (round(120 * scale), round(160 * scale), 2)
    h, w = field.flow.shape[:2]
    inner = field.flow[h // 5 : -h // 5, w // 5 : -w // 5].reshape(-1, 2)
    # motion in full-resolution pixels per frame, whatever the scale
    np.testing.assert_allclose(np.median(inner, axis=0), [dx, dy], atol=0.25)


def test_flow_reset_none_method_and_size_change():
    img = textured()
    flow = OpticalFlow(FlowConfig(method="dis"))
    flow(img)
    flow.reset()
    assert flow(img) is None
    assert flow(textured(96, 128)) is None  # size changed: no flow across it
    none = OpticalFlow(FlowConfig(method="none"))
    none(img)
    assert none(img) is None


def test_flow_config_is_validated():
    with pytest.raises(UserInputError, match="flow method"):
        FlowConfig(method="lucas")
    with pytest.raises(UserInputError, match="flow scale"):
        FlowConfig(scale=0.0)
    with pytest.raises(UserInputError, match="dis_preset"):
        FlowConfig(dis_preset="slow")


def test_preprocessor_keeps_one_flow_per_camera():
    a, b = textured(seed=1), textured(seed=2)
    pre = Preprocessor(2, FlowConfig(scale=1.0))
    first = pre([a, b])
    assert all(v.motion is None for v in first)
    np.testing.assert_array_equal(first[0].hsv, to_hsv(a))
    second = pre([shifted(a, 2.0, 0.0), b])
    mean_a = np.median(second[0].motion.flow[30:-30, 40:-40].reshape(-1, 2), axis=0)
    mean_b = np.median(second[1].motion.flow[30:-30, 40:-40].reshape(-1, 2), axis=0)
    np.testing.assert_allclose(mean_a, [2.0, 0.0], atol=0.25)
    np.testing.assert_allclose(mean_b, [0.0, 0.0], atol=0.05)  # camera b did not move
    with pytest.raises(UserInputError, match="expected 2 camera images"):
        pre([a])
