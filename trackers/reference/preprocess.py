"""Pre-processing of the sensor images (paper §3.1.1): RGB -> HSV and optical flow.

Each camera image is converted to HSV (for the H-S colour histograms of
`appearance`) and, with the previous image of the same camera, to a dense
motion field (for the flow likelihood of `likelihood`). Background
segmentation, the third step of §3.1.1, lives with the detection module
(``trackers/common``); its foreground mask can be handed to the histogram and
flow queries.

The default optical flow, DIS ``ultrafast`` at half resolution, and why its
error does not matter to the tracker: docs/reference-tracker.md ("Module
choices, measured").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from mhbench.errors import UserInputError
from mhbench.trackers.common.scratch import scratch

__all__ = [
    "FLOW_METHODS",
    "FlowConfig",
    "MotionField",
    "OpticalFlow",
    "PreprocessedView",
    "Preprocessor",
    "to_gray",
    "to_hsv",
]

FlowMethod = Literal["dis", "farneback", "none"]
FLOW_METHODS: tuple[str, ...] = ("dis", "farneback", "none")
"""Optical flow methods: OpenCV DIS, OpenCV Farneback, or none (no flow cue)."""

_DIS_PRESETS = {"ultrafast": 0, "fast": 1, "medium": 2}


def _check_image(image: np.ndarray, what: str) -> None:
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise UserInputError(
            f"{what}: expected an (H, W, 3) uint8 BGR image, got {image.dtype} {image.shape}"
        )


def to_hsv(bgr: np.ndarray) -> np.ndarray:
    """HSV image (H, W, 3) uint8 of a BGR image (H, W, 3) uint8 (OpenCV ranges).

    Hue in [0, 180) (2 degrees per unit), saturation and value in [0, 255].
    """
    import cv2

    _check_image(bgr, "to_hsv")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)


def to_gray(bgr: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """Grey image (round(H*scale), round(W*scale)) uint8 of a BGR image, area-averaged."""
    import cv2

    _check_image(bgr, "to_gray")
    if scale == 1.0:
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    # the full-size grey is a temporary: a scratch plane (fresh, its page faults cost)
    gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY, dst=scratch("to_gray", bgr.shape[:2], np.uint8))
    h, w = gray.shape
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    return cv2.resize(gray, size, interpolation=cv2.INTER_AREA)


@dataclass(frozen=True)
class FlowConfig:
    """How the optical flow is computed.

    ``method``: ``dis`` (OpenCV's Dense Inverse Search), ``farneback`` or
    ``none`` (no flow: the flow cue is switched off). ``scale``: the flow is
    computed on images resized by this factor in (0, 1] and reported in
    full-resolution pixels. ``dis_preset``: ``ultrafast``, ``fast`` or
    ``medium``. ``farneback_*``: OpenCV's ``calcOpticalFlowFarneback``
    parameters (pyramid levels, averaging window in pixels, iterations).
    """

    method: FlowMethod = "dis"
    scale: float = 0.5
    dis_preset: str = "ultrafast"
    farneback_levels: int = 3
    farneback_window: int = 15
    farneback_iterations: int = 3

    def __post_init__(self) -> None:
        if self.method not in FLOW_METHODS:
            raise UserInputError(
                f"flow method: expected one of {', '.join(FLOW_METHODS)}, got {self.method!r}"
            )
        if not 0.0 < self.scale <= 1.0:
            raise UserInputError(f"flow scale: expected a number in (0, 1], got {self.scale!r}")
        if self.dis_preset not in _DIS_PRESETS:
            raise UserInputError(
                f"flow dis_preset: expected one of {', '.join(_DIS_PRESETS)}, "
                f"got {self.dis_preset!r}"
            )


@dataclass(frozen=True)
class MotionField:
    """Image motion from the previous frame to this one, on a reduced grid.

    ``flow``: (h, w, 2) float32, the motion ``(du, dv)`` in full-resolution
    pixels per frame of the point seen at each grid cell now (where it was
    one frame ago is ``position - flow``). ``scale``: grid cell ``(c, r)``
    is centred on full-resolution pixel ``((c + 0.5) / scale - 0.5, (r +
    0.5) / scale - 0.5)``, the convention of `mhbench.camera.Camera.scaled`.
    ``image_shape``: (H, W) of the full-resolution image.
    """

    flow: np.ndarray
    scale: float
    image_shape: tuple[int, int]


class OpticalFlow:
    """Dense optical flow of one camera's image stream (keeps the previous image).

    The flow is computed backwards, from the current image to the previous
    one, and negated, so that it is defined on the current image's pixels
    (where the tracker's hypotheses are) rather than the previous image's.
    """

    def __init__(self, config: FlowConfig | None = None) -> None:
        self.config = config or FlowConfig()
        self._previous: np.ndarray | None = None
        self._dis = None
        if self.config.method == "dis":
            import cv2

            self._dis = cv2.DISOpticalFlow.create(_DIS_PRESETS[self.config.dis_preset])

    def reset(self) -> None:
        """Forget the previous image (the next call returns None)."""
        self._previous = None

    def __call__(self, bgr: np.ndarray) -> MotionField | None:
        """Motion field of `bgr` (H, W, 3) uint8 against the previous call's image.

        None on the first call, after `reset`, when the method is ``none``,
        or when the image size changed.
        """
        if self.config.method == "none":
            return None
        gray = to_gray(bgr, self.config.scale)
        previous, self._previous = self._previous, gray
        if previous is None or previous.shape != gray.shape:
            return None
        backward = self._backward(gray, previous)
        # grid cells are 1/scale full-resolution pixels wide; motion = -backward flow
        flow = backward * np.float32(-1.0 / self.config.scale)
        return MotionField(flow=flow, scale=self.config.scale, image_shape=bgr.shape[:2])

    def _backward(self, current: np.ndarray, previous: np.ndarray) -> np.ndarray:
        import cv2

        if self._dis is not None:
            # OpenCV allocates the flow for None; the stub wants an array there
            return self._dis.calc(current, previous, None)  # type: ignore[call-overload]
        c = self.config
        return cv2.calcOpticalFlowFarneback(
            current,
            previous,
            None,
            pyr_scale=0.5,
            levels=c.farneback_levels,
            winsize=c.farneback_window,
            iterations=c.farneback_iterations,
            poly_n=5,
            poly_sigma=1.1,
            flags=0,
        )


@dataclass(frozen=True)
class PreprocessedView:
    """One camera's pre-processed image: ``hsv`` (H, W, 3) uint8 (None when not asked
    for) and its `MotionField`."""

    hsv: np.ndarray | None
    motion: MotionField | None


@dataclass
class Preprocessor:
    """Pre-processing of every camera of a multi-view stream (one `OpticalFlow` per camera).

    ``hsv``: convert every image to HSV; a consumer that needs HSV only on a
    subsampled grid (`appearance.BinnedImage.from_bgr`) turns it off.
    """

    n_cameras: int
    flow: FlowConfig = field(default_factory=FlowConfig)
    hsv: bool = True

    def __post_init__(self) -> None:
        self._flows = [OpticalFlow(self.flow) for _ in range(self.n_cameras)]

    def reset(self) -> None:
        """Forget the previous images of every camera."""
        for f in self._flows:
            f.reset()

    def __call__(self, images: Sequence[np.ndarray]) -> tuple[PreprocessedView, ...]:
        """HSV and motion of each camera's BGR image, in camera order."""
        if len(images) != self.n_cameras:
            raise UserInputError(
                f"preprocess: expected {self.n_cameras} camera images, got {len(images)}"
            )
        return tuple(
            PreprocessedView(hsv=to_hsv(img) if self.hsv else None, motion=flow(img))
            for img, flow in zip(images, self._flows, strict=True)
        )
