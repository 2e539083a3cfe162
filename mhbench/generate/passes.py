"""Turn the worker's raw passes into dataset images and per-pixel labels.

Colour: Cycles' scene-linear ``Combined`` goes through the sRGB transfer
function (IEC 61966-2-1, Blender's "Standard" view), is clipped to 0..1 and
rounded to 8 bits; optional Gaussian sensor noise is added before rounding,
seeded per (scenario seed, camera, frame). No dithering, so the same raw
pass always gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mhbench.generate.cameras import RenderCamera

__all__ = ["RawPasses", "Warp", "linear_to_srgb8", "read_exr"]


@dataclass(frozen=True)
class RawPasses:
    """One camera image as rendered: ``rgb`` (H, W, 3) float32 linear, ``index`` (H, W)
    int32 object-index pass, ``depth`` (H, W) float32 metres along the optical axis or None."""

    rgb: np.ndarray
    index: np.ndarray
    depth: np.ndarray | None


ID_LEVELS = 32
"""Base of the Workbench id colours (see `mhbench.blender_scenes.render`)."""


def _channels(path: Path) -> dict[str, np.ndarray]:
    import OpenEXR

    channels: dict[str, np.ndarray] = {}
    with OpenEXR.File(str(path), separate_channels=True) as f:
        for part in f.parts:
            for name, ch in part.channels.items():
                channels[name.split(".", 1)[-1]] = ch.pixels
    return channels


def read_exr(path: Path) -> RawPasses:
    """Read a multilayer EXR written by the worker (OpenEXR).

    The instance ids come from Cycles' object-index pass, or for Workbench
    from the flat id-colour image ``<frame>.ids.exr`` beside it.
    """
    channels = _channels(path)
    rgb = np.stack([channels[f"Combined.{c}"] for c in "RGB"], axis=-1).astype(np.float32)
    index_key = next((k for k in channels if k.startswith(("Object Index", "IndexOB"))), None)
    ids_path = path.with_name(f"{path.stem}.ids.exr")
    if index_key is not None:
        index = np.rint(channels[index_key]).astype(np.int32)
    elif ids_path.exists():
        ids = _channels(ids_path)
        digits = [np.rint(ids[f"Combined.{c}"] * ID_LEVELS).astype(np.int32) for c in "RGB"]
        index = digits[0] + ID_LEVELS * digits[1] + ID_LEVELS**2 * digits[2]
    else:
        index = np.zeros(rgb.shape[:2], np.int32)
    depth_key = next((k for k in channels if k.startswith("Depth")), None)
    depth = channels[depth_key].astype(np.float32) if depth_key else None
    return RawPasses(rgb, index, depth)


def linear_to_srgb8(
    rgb: np.ndarray, noise_sigma: float = 0.0, rng: np.random.Generator | None = None
) -> np.ndarray:
    """(H, W, 3) linear RGB -> (H, W, 3) uint8 **BGR** (OpenCV order), sRGB-encoded."""
    x = np.clip(rgb.astype(np.float64), 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055) * 255.0
    if noise_sigma > 0:
        assert rng is not None
        srgb = srgb + rng.normal(0.0, noise_sigma, size=srgb.shape)
    return np.clip(np.rint(srgb), 0, 255).astype(np.uint8)[..., ::-1].copy()


@dataclass(frozen=True)
class Warp:
    """Pinhole render -> dataset image (identity without lens distortion)."""

    render_camera: RenderCamera
    maps: tuple[np.ndarray, np.ndarray] | None

    @classmethod
    def for_camera(cls, rc: RenderCamera) -> Warp:
        """Precompute the remap tables once per camera."""
        return cls(rc, rc.distortion_maps() if rc.needs_warp else None)

    def image(self, rgb: np.ndarray) -> np.ndarray:
        """Warp linear colour (bilinear)."""
        if self.maps is None:
            return rgb
        import cv2

        return cv2.remap(rgb, *self.maps, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def labels(self, index: np.ndarray) -> np.ndarray:
        """Warp a label image (nearest: labels are never blended)."""
        if self.maps is None:
            return index
        import cv2

        warped = cv2.remap(
            index.astype(np.float32),
            *self.maps,
            cv2.INTER_NEAREST,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0,
        )
        return np.rint(warped).astype(np.int32)
