"""Light-change detection and background-model update with targets present (paper §4.3,
Eq. 11-16).

`LightChangeDetector` reads the lighting classifier's class of every camera
each frame and reports a change when a camera's class differs from the one
it had (after ``confirm`` consecutive frames of the new class, so a single
misclassified frame does not restart the background).

`BackgroundRebuilder` is the Background Model Updater of one camera. On a
change it takes the current image as the new reference everywhere except the
region the targets occupy, ``L(t) = ∪_j l_j(t)`` (Eq. 11): the covered area
starts as ``D(t0) = (A ∩ L(t0))^c`` (Eq. 12) and ``I_ref = I`` on it (Eq. 13).
Each later frame adds the pixels the targets exposed since the previous
frame, ``h_L(t) = L(t-1) \\ (L(t) ∩ L(t-1))`` (Eq. 14): ``I_ref = I`` on
``h_L`` (Eq. 15) and ``D(t) = D(t-1) ∪ h_L(t)`` (Eq. 16), until ``D`` covers
the whole image ``A``. With no target in view the whole image is taken at
once (the paper's ``N = 0`` case). While a camera rebuilds, the tracker
suspends detection and uses `local_mask` (the dilated target regions)
instead of background subtraction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["BackgroundRebuilder", "LightChangeDetector", "local_mask"]


@dataclass
class LightChangeDetector:
    """Per-camera class history; ``confirm``: frames a new class must last to count."""

    confirm: int = 1
    _current: list[str] | None = field(default=None, init=False, repr=False)
    _pending: list[tuple[str, int]] = field(default_factory=list, init=False, repr=False)

    def update(self, classes: list[str] | tuple[str, ...]) -> np.ndarray:
        """(C,) bool: which cameras' lighting class changed at this frame."""
        if self._current is None:
            self._current = list(classes)
            self._pending = [(c, 0) for c in classes]
            return np.zeros(len(classes), dtype=bool)
        changed = np.zeros(len(classes), dtype=bool)
        for i, c in enumerate(classes):
            if c == self._current[i]:
                self._pending[i] = (c, 0)
                continue
            seen = self._pending[i][1] + 1 if self._pending[i][0] == c else 1
            self._pending[i] = (c, seen)
            if seen >= self.confirm:
                self._current[i] = c
                self._pending[i] = (c, 0)
                changed[i] = True
        return changed


def local_mask(regions: np.ndarray, margin_px: int) -> np.ndarray:
    """(H, W) bool: the target regions ``regions`` (H, W) bool grown by ``margin_px``
    pixels, the foreground used while a camera's background is rebuilt (§4.3)."""
    if margin_px <= 0 or not regions.any():
        return regions.copy()
    import cv2

    size = 2 * margin_px + 1
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (size, size))
    return cv2.dilate(regions.astype(np.uint8), kernel).astype(bool)


class BackgroundRebuilder:
    """Rebuilds one camera's reference image from the regions the targets expose.

    ``reference``: (H, W, 3) uint8, the image being rebuilt (valid on
    ``covered``); ``covered``: (H, W) bool, ``D(t)``.

    ``refresh`` (not in the paper): each frame also retakes every pixel no
    target occupies, so the reference ends as the latest view of each pixel.
    For a step change this is Eq. 15 (the light no longer changes); for a
    light that dims over a second (``paper-lighting-fusion``) the pixels taken
    at the start would otherwise keep a brightness the room has left.
    """

    def __init__(self, refresh: bool = True) -> None:
        self.refresh = refresh
        self.reference: np.ndarray | None = None
        self.covered: np.ndarray | None = None
        self._previous: np.ndarray | None = None

    @property
    def active(self) -> bool:
        """A rebuild is under way (started and not yet complete)."""
        return self.covered is not None and not bool(self.covered.all())

    @property
    def progress(self) -> float:
        """Share of the image covered, ``|D(t)| / |A|`` (1.0 when idle)."""
        return 1.0 if self.covered is None else float(self.covered.mean())

    def start(self, image: np.ndarray, occupied: np.ndarray) -> None:
        """Eq. 12-13: take ``image`` (H, W, 3) outside the target region ``occupied``
        (H, W) bool, ``L(t0)``."""
        self.covered = ~occupied  # (A ∩ L)^c: every pixel of the image not occupied
        self.reference = image.copy()
        self._previous = occupied.copy()

    def update(self, image: np.ndarray, occupied: np.ndarray) -> bool:
        """Eq. 14-16 for the next frame; returns True once the image is covered."""
        if self.covered is None or self._previous is None or self.reference is None:
            raise RuntimeError("BackgroundRebuilder.update before start")
        exposed = self._previous & ~occupied  # h_L = L(t-1) \ (L(t) ∩ L(t-1))
        take = ~occupied if self.refresh else exposed  # refresh: every free pixel
        self.reference[take] = image[take]
        self.covered |= exposed
        self._previous = occupied.copy()
        return bool(self.covered.all())
