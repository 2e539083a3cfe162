"""The reference tracker's background under light changes (paper §4.3), per camera.

`LightChange` owns every camera's `common.background.BackgroundModel` and
keeps it fitting the light: it narrows the plates to the first frame's
light (``background__plates="initial"``), classifies each camera's lighting
(§4.1-4.2, `lighting.LightingClassifier`) and feeds a
`background_update.LightChangeDetector`; on a change, or when a camera's
mask is mostly foreground (``background__max_foreground``: a change inside
one class), it starts that camera's `background_update.BackgroundRebuilder`
(Eq. 12-13), gives the camera local masks around the targets instead of
segmentation while it rebuilds, runs Eq. 14-16 each frame and installs the
result with ``BackgroundModel.set_background``.

The targets' regions ``L(t)`` (Eq. 11) come from the tracker as a callable
``regions(margin_m, ahead_s) -> [(H, W) bool per camera]``: the occlusion
test's label maps of the boxes grown by ``margin_m``, at the estimates moved
on by ``ahead_s`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .background_update import BackgroundRebuilder, LightChangeDetector, local_mask
from .params import BackgroundParams, LightingParams, filled

__all__ = ["Foreground", "LightChange", "Regions"]

Regions = Callable[[float, float], list[np.ndarray]]
"""``regions(margin_m, ahead_s)``: per camera the (H, W) bool union of the targets' grown regions."""


@dataclass
class Foreground:
    """One frame's segmentation, per camera (C of them).

    ``masks``: (H, W) uint8 foreground, None where the camera has none
    (rebuilding, or not fitting the light); ``rebuilding``: (C,) bool, a
    rebuild under way; ``unfit``: (C,) bool, mostly foreground with no rebuild
    started (``background__update`` off); ``started``: cameras whose rebuild
    started at this frame.
    """

    masks: list[np.ndarray | None]
    rebuilding: np.ndarray
    unfit: np.ndarray
    started: list[int]

    @property
    def usable(self) -> np.ndarray:
        """(C,) bool: the cameras whose masks the detection scan may use."""
        return ~self.rebuilding & ~self.unfit


class LightChange:
    """The §4.3 subsystem of C cameras (see the module's text).

    ``backgrounds``: one `BackgroundModel` per camera, in the order of
    ``camera_names``; ``plates``: camera -> lighting state -> (H, W, 3) uint8
    plate (`SceneInfo.backgrounds`); ``classifier``: a `LightingClassifier`, or
    None (no classification: no class change is seen); ``dt``: seconds per frame.

    State: ``light_classes`` (the last class per camera, None before the
    first classification), ``rebuilders``, ``known_background`` (per camera the
    first known empty background: the initial plate, else the first rebuilt
    one) and ``relit`` (it, relit to the light of the rebuild under way).
    """

    def __init__(
        self,
        backgrounds: Sequence[Any],
        camera_names: Sequence[str],
        plates: Mapping[str, Mapping[str, np.ndarray]],
        classifier: Any,
        background: BackgroundParams,
        lighting: LightingParams,
        dt: float,
    ) -> None:
        n = len(backgrounds)
        self.backgrounds = list(backgrounds)
        self.camera_names = tuple(camera_names)
        self.plates = plates
        self.classifier = classifier
        self.params = background
        self.lighting = lighting
        self.dt = dt
        self.light_classes: list[str] | None = None
        self.detector = LightChangeDetector(confirm=lighting.confirm)
        self.rebuilders = [BackgroundRebuilder(bool(background.rebuild_refresh)) for _ in range(n)]
        self.rebuild_frames = np.zeros(n, dtype=np.int64)
        self.known_background: list[np.ndarray | None] = [None] * n
        self.relit: list[np.ndarray | None] = [None] * n
        self.frames_seen = 0

    # ---- per frame, before the tracker

    def watch(self, images: list[np.ndarray], regions: Regions) -> list[int]:
        """The frame's plates and lighting classes (every ``lighting__every`` frames,
        §4.1-4.2); with ``background__update`` on, a camera whose class changed starts
        its rebuild (§4.3). Returns the cameras that started one."""
        if self.frames_seen == 0 and self.params.plates == "initial":
            for c, (name, bg, img) in enumerate(
                zip(self.camera_names, self.backgrounds, images, strict=True)
            ):
                state = bg.plate_state(img)  # the empty scene as the first frame is lit
                if state is not None:
                    bg.set_background(self.plates[name][state])
                    self.known_background[c] = self.plates[name][state]
        self.frames_seen += 1
        if self.classifier is None:
            return []
        due = (self.frames_seen - 1) % self.lighting.every == 0
        if self.light_classes is not None and not due:
            return []
        self.light_classes = [str(self.classifier.predict(img)[0]) for img in images]
        changed = self.detector.update(self.light_classes)
        if not self.params.update:
            return []
        started = [int(c) for c in np.flatnonzero(changed)]
        if started:  # the regions only then: an occlusion test, 2-3 ms a frame
            occupied = regions(self.params.rebuild_margin_m, 0.0)
            for c in started:
                self._start(c, images[c], occupied[c])
        return started

    def segment(self, images: list[np.ndarray], regions: Regions) -> Foreground:
        """Background subtraction (§3.1.1) in every camera not rebuilding. A camera whose
        mask is mostly foreground sees a light its reference does not fit (a change the
        classifier missed, a flicker): with ``background__update`` on it starts a rebuild
        like on a class change; either way it sits the detection scan out."""
        import cv2

        rebuilding = np.array([r.active for r in self.rebuilders])
        masks: list[np.ndarray | None] = [
            None if busy else bg.apply(img)
            for bg, img, busy in zip(self.backgrounds, images, rebuilding, strict=True)
        ]
        limit = filled(self.params.max_foreground, "background__max_foreground")
        # the masks are 0/1: their mean is the share of non-zero pixels (one OpenCV pass)
        unfit = np.array([m is not None and cv2.countNonZero(m) / m.size > limit for m in masks])
        started: list[int] = []
        if self.params.update and unfit.any():
            occupied = regions(self.params.rebuild_margin_m, 0.0)
            started = [int(c) for c in np.flatnonzero(unfit)]
            for c in started:
                self._start(c, images[c], occupied[c])
                masks[c] = None
            rebuilding |= unfit
            unfit[:] = False
        for c in np.flatnonzero(unfit).tolist():
            masks[c] = None
        return Foreground(masks, rebuilding, unfit, started)

    @staticmethod
    def needs_local_masks(fg: Foreground) -> bool:
        """Whether a camera of ``fg`` has no mask of its own this frame."""
        return bool(fg.rebuilding.any() or fg.unfit.any())

    def local_masks(self, fg: Foreground, regions: Regions) -> list[np.ndarray]:
        """Every camera's (H, W) uint8 mask: its own, or for a camera without one the
        targets' regions at the predicted positions grown by ``background__rebuild_margin_m``
        (`background_update.local_mask` adds a pixel for the rasterisation at the
        occlusion test's scale)."""
        grown = regions(self.params.rebuild_margin_m, self.dt)
        return [
            local_mask(r, 1).astype(np.uint8) if m is None else m
            for r, m in zip(grown, fg.masks, strict=True)
        ]

    # ---- per frame, after the tracker

    def rebuild(self, images: list[np.ndarray], regions: Regions) -> None:
        """Eq. 14-16 in every rebuilding camera; a complete (or, after
        ``background__rebuild_max_s``, timed-out) reference image goes into the
        camera's background model and its detection resumes."""
        occupied = regions(self.params.rebuild_margin_m, 0.0)
        limit = max(1, round(self.params.rebuild_max_s / self.dt))
        for c, rebuilder in enumerate(self.rebuilders):
            if not rebuilder.active:
                continue
            self.rebuild_frames[c] += 1
            done = rebuilder.update(images[c], occupied[c] | self._unexplained(c, images[c]))
            if not done and self.rebuild_frames[c] < limit:
                continue
            assert rebuilder.reference is not None and rebuilder.covered is not None
            reference, covered = rebuilder.reference, rebuilder.covered
            if not done:  # still occupied after rebuild_max_s: fill the rest (see _fill)
                reference[~covered] = self._fill(c, images[c], covered, occupied[c])
            self._install(c)

    # ---- helpers

    def _start(self, c: int, image: np.ndarray, occupied: np.ndarray) -> None:
        """Eq. 12-13 in camera ``c``; ``occupied`` (H, W) bool also takes what differs
        from the relit previous background (`_relit`): people no filter covers yet."""
        self.relit[c] = self._relit(c, image, occupied) if self.params.relight else None
        self.rebuilders[c].start(image, occupied | self._unexplained(c, image))
        self.rebuild_frames[c] = 0
        if not self.rebuilders[c].active:  # nothing occupied: N = 0, the image is the model
            self._install(c)

    def _install(self, c: int) -> None:
        """Camera ``c``'s rebuilt reference into its background model; the rebuilder idles."""
        rebuilder = self.rebuilders[c]
        assert rebuilder.reference is not None and rebuilder.covered is not None
        self.backgrounds[c].set_background(rebuilder.reference)
        if self.known_background[c] is None:  # else keep the cleaner first plate
            self.known_background[c] = rebuilder.reference.copy()
        rebuilder.covered[:] = True  # idle

    def _relit(self, c: int, image: np.ndarray, occupied: np.ndarray) -> np.ndarray | None:
        """Camera ``c``'s first known empty background (relighting a rebuilt image would
        carry its flaws on) under the light of ``image``: times a smooth per-channel gain
        field new / old measured outside ``occupied`` (normalised box filter an eighth of
        the image wide); None where no previous one is known."""
        import cv2

        old = self.known_background[c]
        if old is None:
            return None
        free = (~occupied).astype(np.float32)
        ratio = (image.astype(np.float32) + 1.0) / (old.astype(np.float32) + 1.0)
        size = max(3, image.shape[1] // 8) | 1
        weight = cv2.boxFilter(free, -1, (size, size), normalize=False)
        field = cv2.boxFilter(ratio * free[..., None], -1, (size, size), normalize=False)
        gain = field / np.maximum(weight, 1e-6)[..., None]
        gain[weight < 1e-3] = np.median(ratio[free > 0], axis=0) if free.any() else 1.0
        return np.clip(old * gain, 0, 255).round().astype(np.uint8)

    def _unexplained(self, c: int, image: np.ndarray) -> np.ndarray:
        """(H, W) bool: foreground of ``image`` against the relit background of camera
        ``c`` (nothing where there is none), grown by a few pixels."""
        from mhbench.trackers.common import foreground_mask

        relit = self.relit[c]
        if relit is None:
            return np.zeros(image.shape[:2], dtype=bool)
        fg = foreground_mask(image, relit, self.backgrounds[c].params).astype(bool)
        return local_mask(fg, max(1, image.shape[1] // 80))

    def _fill(
        self, c: int, image: np.ndarray, covered: np.ndarray, occupied: np.ndarray
    ) -> np.ndarray:
        """Pixels (n, 3) uint8 for the part of camera ``c``'s image a rebuild did not
        cover: inside the targets' regions ``occupied`` the relit previous background
        (the current image where none is known), elsewhere the current image (light the
        relit one does not explain, e.g. a steep gradient near a lamp)."""
        relit = self.relit[c]
        out = image.copy()
        if relit is not None:
            out[occupied] = relit[occupied]
        return out[~covered]
