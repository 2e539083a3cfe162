"""Per-camera background model and foreground masks (the background segmentation of paper §3.1.1).

The reference image is the dataset's empty-scene plate of the current
lighting state when there are plates (`mhbench.tracker.SceneInfo.backgrounds`;
the plate whose mean brightness is nearest the frame's), otherwise the
per-pixel median of the first frames. A pixel is foreground when it differs
from the reference in a way a shadow or a highlight cannot explain: the
colour model of Horprasert et al. (1999) splits the difference between a
pixel ``I`` and its reference ``E`` (RGB vectors) into a brightness ratio
``alpha = I.E / E.E`` and a chromatic distortion ``|I - alpha E| / |E|``.
A shadow darkens (``alpha < 1``) without changing the colour; a person
changes the colour or is much darker or brighter than any shadow.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mhbench.errors import UserInputError

__all__ = ["BackgroundModel", "ForegroundParams", "foreground_mask"]


@dataclass(frozen=True)
class ForegroundParams:
    """How a pixel is told from the background.

    Attributes:
        min_difference: ``|I - E|`` (RGB distance, 0-255 units) at or below
            which a pixel is background whatever the ratios say (sensor
            noise, black-on-black).
        chroma: chromatic distortion ``|I - alpha E| / |E|`` above which a
            pixel is foreground (a change of colour, not of brightness).
        dark_ratio: brightness ratio ``alpha`` below which a pixel is
            foreground (darker than any shadow).
        bright_ratio: ``alpha`` above which a pixel is foreground.
        blur_px: side of the Gaussian kernel applied to image and reference
            before comparing (odd; 0 or 1 for none): averages render and
            sensor noise.
        open_px: side of the elliptical kernel of the morphological opening
            (removes specks; 0 or 1 for none).
        close_px: side of the kernel of the closing that follows (fills
            holes; 0 or 1 for none).
        scale: the test runs on image and reference area-averaged to this
            fraction of their size, in (0, 1], with the three kernels scaled
            alike (to the nearest odd side), and the mask is brought back to
            full size by nearest neighbour: 0.5 costs a quarter of the
            arithmetic for masks that differ along the silhouettes' edges.
    """

    min_difference: float = 24.0
    chroma: float = 0.12
    dark_ratio: float = 0.55
    bright_ratio: float = 1.6
    blur_px: int = 5
    open_px: int = 3
    close_px: int = 7
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (isinstance(self.scale, int | float) and 0.0 < self.scale <= 1.0):
            raise UserInputError(f"foreground: scale must be in (0, 1], got {self.scale!r}")
        if not (0.0 < self.dark_ratio < 1.0 < self.bright_ratio):
            raise UserInputError(
                f"foreground: expected 0 < dark_ratio < 1 < bright_ratio, got "
                f"{self.dark_ratio}, {self.bright_ratio}"
            )
        if self.min_difference < 0 or self.chroma <= 0:
            raise UserInputError(
                f"foreground: expected min_difference >= 0 and chroma > 0, got "
                f"{self.min_difference}, {self.chroma}"
            )
        for name in ("blur_px", "open_px", "close_px"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise UserInputError(f"foreground: {name} must be an int >= 0, got {value!r}")
        if self.blur_px > 1 and self.blur_px % 2 == 0:
            raise UserInputError(f"foreground: blur_px must be odd, got {self.blur_px}")

    @classmethod
    def from_attributes(cls, owner: object, prefix: str = "fg_") -> ForegroundParams:
        """The fields ``owner`` holds as ``<prefix><field>`` attributes (a tracker's flat
        constructor parameters); the others at their defaults."""
        names = [f.name for f in fields(cls)]
        return cls(**{n: getattr(owner, prefix + n) for n in names if hasattr(owner, prefix + n)})


_ONES = np.ones((1, 3), dtype=np.float32)  # cv2.transform matrix: the sum of 3 channels


def _side(px: int, scale: float) -> int:
    """A kernel side of ``px`` full-resolution pixels at ``scale``: the nearest odd side."""
    if px <= 1 or scale == 1.0:
        return px
    return 2 * int((px - 1) * scale / 2.0 + 0.5) + 1


def _small_size(shape: tuple[int, ...], scale: float) -> tuple[int, int]:
    """(w, h) of an (H, W, ...) image at ``scale``."""
    return max(1, round(shape[1] * scale)), max(1, round(shape[0] * scale))


def _blurred(
    image: np.ndarray, p: ForegroundParams, out: NDArray[np.float32] | None = None
) -> np.ndarray:
    """A BGR image (H, W, 3) as float32 at ``p.scale``, Gaussian-smoothed (into ``out``)."""
    import cv2

    if p.scale != 1.0:
        image = cv2.resize(image, _small_size(image.shape, p.scale), interpolation=cv2.INTER_AREA)
    f = np.empty(image.shape, dtype=np.float32) if out is None else out
    np.copyto(f, image)
    blur_px = _side(p.blur_px, p.scale)
    if blur_px > 1:
        cv2.GaussianBlur(f, (blur_px, blur_px), 0, dst=f)
    return f


class _Reference:
    """A reference image prepared once for `_compare`: its smoothed colours ``e`` (H, W, 3)
    float32 and, per pixel, ``1 / E.E`` and the three thresholds the tests reduce to.

    With ``E.E`` floored at 1 (a black reference: the ratios mean nothing there and
    ``min_difference`` decides), ``alpha < dark_ratio`` is ``I.E < dark_ratio E.E``,
    ``alpha > bright_ratio`` is ``I.E > bright_ratio E.E`` and ``|I - E|^2 >
    min_difference^2`` is ``I.I - 2 I.E > min_difference^2 - E.E``.
    """

    __slots__ = ("bright", "dark", "e", "far", "inv_ee")

    def __init__(self, image: np.ndarray, p: ForegroundParams) -> None:
        import cv2

        self.e = _blurred(image, p)
        ee = np.maximum(cv2.transform(cv2.multiply(self.e, self.e), _ONES), np.float32(1.0))
        self.inv_ee = np.float32(1.0) / ee
        self.dark = ee * np.float32(p.dark_ratio)
        self.bright = ee * np.float32(p.bright_ratio)
        self.far = np.float32(p.min_difference**2) - ee

    def crop(self, y0: int, y1: int, x0: int, x1: int) -> _Reference:
        """The reference of the pixels ``[y0:y1, x0:x1]`` (views, not copies)."""
        out = object.__new__(_Reference)
        for name in self.__slots__:
            setattr(out, name, getattr(self, name)[y0:y1, x0:x1])
        return out


class _Workspace:
    """Scratch arrays of one image size, reused frame after frame (fresh full-frame
    arrays cost page faults that take as long as the arithmetic); `view` lends their
    memory to a smaller image."""

    def __init__(self, shape: tuple[int, ...], scale: float = 1.0, memory: Any = None) -> None:
        w, h = _small_size(shape, scale)
        self.shape = shape
        if memory is None:
            n = h * w
            memory = [np.empty(3 * n, np.float32) for _ in range(2)]
            memory += [np.empty(n, np.float32) for _ in range(4)]
            memory += [np.empty(n, np.uint8) for _ in range(2)]
        self._memory = memory
        planes = [(h, w, 3)] * 2 + [(h, w)] * 6
        self.i, self.prod, self.dot, self.ii, self.a, self.b, self.m, self.n = (
            buf[: int(np.prod(s))].reshape(s) for buf, s in zip(memory, planes, strict=True)
        )

    def view(self, h: int, w: int) -> _Workspace:
        """A workspace for an (h, w) image at scale 1 in this one's memory (at most its size)."""
        return _Workspace((h, w, 3), 1.0, self._memory)


def _brightness(image: np.ndarray) -> float:
    """Mean of all channels of a BGR image (``image.mean()``, one OpenCV pass)."""
    import cv2

    return float(np.mean(cv2.mean(image)[:3]))


def _morph(mask: np.ndarray, op: int, size: int) -> np.ndarray:
    import cv2

    if size <= 1:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    return cv2.morphologyEx(mask, op, kernel)


def _check_image(image: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise UserInputError(
            f"{what}: expected an (H, W, 3) uint8 BGR image, got {a.dtype} {a.shape}"
        )
    return a


def _compare(
    image: np.ndarray, ref: _Reference, p: ForegroundParams, ws: _Workspace | None = None
) -> np.ndarray:
    """Foreground (H, W) uint8 0/1 of a BGR ``image`` against a prepared reference.

    The colour model of the module docstring on OpenCV passes over float32
    planes, in ``ws``'s arrays when given: ``alpha = I.E / E.E`` and
    ``chroma^2 = I.I / E.E - alpha^2`` (``|I - alpha E|^2 / |E|^2``).
    """
    import cv2

    ws = ws or _Workspace(image.shape, p.scale)
    i = _blurred(image, p, ws.i)
    dot = cv2.transform(cv2.multiply(i, ref.e, dst=ws.prod), _ONES, dst=ws.dot)
    ii = cv2.transform(cv2.multiply(i, i, dst=ws.prod), _ONES, dst=ws.ii)
    alpha = cv2.multiply(dot, ref.inv_ee, dst=ws.a)
    chroma_sq = cv2.subtract(
        cv2.multiply(ii, ref.inv_ee, dst=ws.b), cv2.multiply(alpha, alpha, dst=ws.a), dst=ws.b
    )
    # OpenCV takes a scalar as src2 (every element against it); its stub has arrays only
    changed = cv2.compare(  # type: ignore[call-overload]
        chroma_sq, float(p.chroma**2), cv2.CMP_GT, dst=ws.m
    )
    cv2.bitwise_or(changed, cv2.compare(dot, ref.dark, cv2.CMP_LT, dst=ws.n), dst=changed)
    cv2.bitwise_or(changed, cv2.compare(dot, ref.bright, cv2.CMP_GT, dst=ws.n), dst=changed)
    far = cv2.compare(cv2.scaleAdd(dot, -2.0, ii, dst=ws.a), ref.far, cv2.CMP_GT, dst=ws.n)
    mask = cv2.bitwise_and(changed, far)  # 0/255, a new array: it is returned
    mask = _morph(mask, cv2.MORPH_OPEN, _side(p.open_px, p.scale))
    mask = _morph(mask, cv2.MORPH_CLOSE, _side(p.close_px, p.scale))
    if p.scale != 1.0:
        mask = cv2.resize(mask, image.shape[1::-1], interpolation=cv2.INTER_NEAREST)
    return cv2.threshold(mask, 127, 1, cv2.THRESH_BINARY, dst=mask)[1]


def foreground_mask(
    image: np.ndarray, background: np.ndarray, params: ForegroundParams | None = None
) -> np.ndarray:
    """Foreground mask (H, W) uint8, 1 = foreground, of a BGR ``image`` against a ``background``.

    Both (H, W, 3) uint8 BGR of the same size. See `ForegroundParams`.
    """
    p = params or ForegroundParams()
    image = _check_image(image, "foreground image")
    background = _check_image(background, "background image")
    if image.shape != background.shape:
        raise UserInputError(
            f"foreground: image {image.shape} and background {background.shape} differ in size"
        )
    return _compare(image, _Reference(background, p), p)


_TILE_PX = 16
"""Side of the squares in which `_Incremental` looks for changed pixels."""


def _reach(p: ForegroundParams) -> int:
    """How far (px) a changed pixel can change the mask: the radii of the blur, the opening
    (erosion and dilation) and the closing (at scale 1)."""
    return sum(k * (px // 2) for k, px in ((1, p.blur_px), (2, p.open_px), (2, p.close_px)))


def _changed_rects(
    image: np.ndarray,
    previous: np.ndarray,
    reach: int,
    tile: int = _TILE_PX,
    diff: np.ndarray | None = None,
) -> list[tuple[int, int, int, int]]:
    """Rectangles ``(x0, y0, x1, y1)`` holding every pixel of an (H, W, 3) image within
    ``reach`` px of one that differs from ``previous``: the `_TILE_PX` squares with a
    changed pixel, grown by enough squares to cover ``reach``, as the bounding boxes of
    their 8-connected groups (clipped to the image; they may overlap). ``diff``: scratch
    (H, W, 3) uint8 for the differences."""
    import cv2

    H, W = image.shape[:2]
    th, tw = -(-H // tile), -(-W // tile)
    diff = cv2.absdiff(image, previous, dst=diff).reshape(H, W * 3)
    if th * tile != H:
        diff = np.concatenate([diff, np.zeros((th * tile - H, W * 3), np.uint8)])
    rows = diff.reshape(th, tile, W * 3).max(axis=1)  # in two steps: 7x faster than one
    if tw * tile != W:
        rows = np.concatenate([rows, np.zeros((th, (tw * tile - W) * 3), np.uint8)], axis=1)
    dirty = rows.reshape(th, tw, tile * 3).max(axis=2)
    if not dirty.any():
        return []
    grow = 2 * -(-reach // tile) + 1
    dirty = cv2.dilate((dirty > 0).astype(np.uint8), np.ones((grow, grow), np.uint8))
    stats = cv2.connectedComponentsWithStats(dirty, connectivity=8)[2]
    return [
        (x * tile, y * tile, min((x + w) * tile, W), min((y + h) * tile, H))
        for x, y, w, h, _ in stats[1:].tolist()
    ]


class _Incremental:
    """The last frame's image and mask of one reference: the next frame's mask is that
    mask with only the rectangles near changed pixels tested again (`_changed_rects`).

    The same mask as a whole-image `_compare`: a pixel's mask depends only on the image
    within `_reach` px (10 px by default), and each rectangle is tested on a crop grown by
    that reach (clipped to the image, where the filters' borders are the image's own).
    On the 640x480 Workbench render of ``paper-five-targets`` 3.7% of the pixels change
    from one frame to the next and the rectangles hold ~13% of the image.
    """

    def __init__(self, image: np.ndarray, ref: _Reference, mask: np.ndarray) -> None:
        self.image, self.ref, self.mask = image.copy(), ref, mask.copy()
        self.diff = np.empty_like(image)  # scratch, reused (fresh, its page faults cost)

    def fits(self, image: np.ndarray, ref: _Reference) -> bool:
        return ref is self.ref and image.shape == self.image.shape

    def update(self, image: np.ndarray, p: ForegroundParams, ws: _Workspace) -> np.ndarray:
        """The mask of ``image`` (a new array); remembers image and mask."""
        H, W = image.shape[:2]
        r = _reach(p)
        mask = self.mask
        for x0, y0, x1, y1 in _changed_rects(image, self.image, r, diff=self.diff):
            X0, Y0, X1, Y1 = max(x0 - r, 0), max(y0 - r, 0), min(x1 + r, W), min(y1 + r, H)
            part = _compare(
                image[Y0:Y1, X0:X1], self.ref.crop(Y0, Y1, X0, X1), p, ws.view(Y1 - Y0, X1 - X0)
            )
            mask[y0:y1, x0:x1] = part[y0 - Y0 : y1 - Y0, x0 - X0 : x1 - X0]
        np.copyto(self.image, image)
        return mask.copy()


class BackgroundModel:
    """One camera's background and its foreground masks, frame after frame.

    ``plates``: lighting state -> (H, W, 3) uint8 BGR empty-scene plate;
    for each frame the plate whose mean brightness is nearest the frame's is
    the reference (ties: first state in sorted order). Without plates the
    reference is the per-pixel median of the frames seen so far, up to
    ``n_median_frames`` (then frozen): the first frame is all background,
    and anyone standing still through the first frames becomes background.
    """

    def __init__(
        self,
        plates: Mapping[str, np.ndarray] | None = None,
        *,
        n_median_frames: int = 25,
        params: ForegroundParams | None = None,
    ) -> None:
        if n_median_frames < 1:
            raise UserInputError(f"background: n_median_frames must be >= 1, got {n_median_frames}")
        self.params = params or ForegroundParams()
        self.n_median_frames = n_median_frames
        plates = plates or {}
        self._states = sorted(plates)
        self._plates = [_check_image(plates[s], f"background plate {s!r}") for s in self._states]
        self._plate_means = np.array([_brightness(p) for p in self._plates])
        self._refs: dict[int, _Reference] = {}
        self._history: list[np.ndarray] | None = []
        self._median: _Reference | None = None
        self._workspace: _Workspace | None = None
        self._last: _Incremental | None = None

    @property
    def has_plates(self) -> bool:
        """Whether the reference comes from empty-scene plates (else from a median of frames)."""
        return bool(self._plates)

    def plate_state(self, image: np.ndarray) -> str | None:
        """The lighting state whose plate is nearest ``image`` in mean brightness (None: no plates)."""
        if not self._plates:
            return None
        return self._states[self._nearest_plate(image)]

    def set_background(self, image: np.ndarray) -> None:
        """Use ``image`` (H, W, 3) uint8 BGR as the only reference from now on (state
        ``"set"``), e.g. a background rebuilt after a light change (paper §4.3); the
        plates and any median being learnt are forgotten."""
        image = _check_image(image, "background image").copy()
        if self._plates and image.shape != self._plates[0].shape:
            raise UserInputError(
                f"background: new image {image.shape} and plate {self._plates[0].shape} "
                "differ in size"
            )
        self._states, self._plates = ["set"], [image]
        self._plate_means = np.array([_brightness(image)])
        self._refs, self._history, self._median = {}, None, None

    def _nearest_plate(self, image: np.ndarray) -> int:
        return int(np.argmin(np.abs(self._plate_means - _brightness(image))))

    def _reference_for(self, image: np.ndarray) -> _Reference:
        if self._plates:
            i = self._nearest_plate(image)
            if i not in self._refs:
                self._refs[i] = _Reference(self._plates[i], self.params)
            return self._refs[i]
        if self._history is not None:  # still learning
            self._history.append(image.copy())
            med = np.median(np.stack(self._history), axis=0).round().astype(np.uint8)
            self._median = _Reference(med, self.params)
            if len(self._history) == self.n_median_frames:
                self._history = None  # frozen from now on
        assert self._median is not None
        return self._median

    def apply(self, image: np.ndarray) -> np.ndarray:
        """Foreground mask (H, W) uint8 (1 = foreground) of the next frame's BGR ``image``.

        At scale 1 and with the reference of the last frame, only the parts near pixels
        that changed are tested again (`_Incremental`; the same mask): on the 640x480
        render of ``paper-five-targets``, 6.9 ms a frame for the 4 cameras against 17.0
        for whole images (2026-12-18, 300 frames, one core busy with other work).
        """
        image = _check_image(image, "foreground image")
        if self._plates and image.shape != self._plates[0].shape:
            raise UserInputError(
                f"background: frame {image.shape} and plate {self._plates[0].shape} differ in size"
            )
        ref = self._reference_for(image)
        if self._workspace is None or self._workspace.shape != image.shape:
            self._workspace = _Workspace(image.shape, self.params.scale)
        if self.params.scale == 1.0 and self._last is not None and self._last.fits(image, ref):
            return self._last.update(image, self.params, self._workspace)
        mask = _compare(image, ref, self.params, self._workspace)
        self._last = _Incremental(image, ref, mask)
        return mask
