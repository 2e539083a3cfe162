"""Per-camera light levels from calibration renders of the empty scene.

Light transport is linear in the emitted energy (for any number of
bounces), so the empty scene's mean linear radiance in camera ``c`` at
frame ``t`` is ``sum_i w[i, c] * f_i(t)``: ``w[i, c]`` is what camera ``c``
sees of light ``i`` alone at its nominal energy, ``f_i(t)`` the light's
power factor. The level of an image is that radiance over the nominal
one (1 = the lighting as written):

    level[t, c] = sum_i w[i, c] f_i(t) / sum_i w[i, c]

``w[i, c]`` is measured: the mean over pixels of ``max(R, G, B)`` (the
linear counterpart of HSV's V) of a render of the empty scene from camera
``c`` with only light ``i`` on (`mhbench.blender_scenes.worker` writes them
to ``calib/<camera>/<light index>.exr``). A scene needs no calibration when
the level cannot depend on the weights: every light follows the same factor
row (then the level is that row in every camera), or Workbench renders it
(it ignores the scene's lights; the nominal `light_weights` are kept).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mhbench.errors import MhbenchError
from mhbench.generate.job import light_level
from mhbench.generate.passes import read_exr
from mhbench.scenario import Scenario

__all__ = [
    "CALIBRATION_SCALE",
    "WEIGHTS_FILE",
    "calibration_path",
    "camera_levels",
    "measured_weights",
    "needs_calibration",
    "per_camera_levels",
    "weights_json",
]

CALIBRATION_SCALE = 4
"""Calibration renders are this many times smaller than the frames in width and
height: ``w`` is a mean over the image, and at a quarter of the linear size it
still averages thousands of pixels (4800 at 320x240) times the samples, while
costing a sixteenth of a frame's render."""

WEIGHTS_FILE = "lighting_weights.json"
"""Name of the measured weights under the dataset's ``extras/``."""


def calibration_path(raw: Path, camera: str, light: int) -> Path:
    """Where the worker writes the render of light ``light`` (0-based) alone from ``camera``."""
    return raw / "calib" / camera / f"{light}.exr"


def needs_calibration(s: Scenario, factors: np.ndarray) -> bool:
    """Whether per-camera weights can change a level, from the (n_lights, n_frames) factors.

    False for Workbench (it ignores scene lights), for fewer than two lights,
    and when every light has the same factor row.
    """
    if s.render.engine == "workbench" or len(factors) < 2:
        return False
    return not bool((factors == factors[:1]).all())


def camera_levels(weights: np.ndarray, factors: np.ndarray) -> np.ndarray:
    """(n_frames, n_cameras) levels from (n_lights, n_cameras) weights and (n_lights,
    n_frames) factors. A camera that sees no light at all (every weight 0) has level 0."""
    w = np.asarray(weights, dtype=np.float64)
    f = np.asarray(factors, dtype=np.float64)
    total = w.sum(axis=0)
    return (f.T @ w) / np.where(total > 0, total, 1.0)


def per_camera_levels(
    s: Scenario, factors: np.ndarray, n_cameras: int, weights: np.ndarray | None
) -> np.ndarray:
    """(n_frames, n_cameras) level of every image: measured ``weights`` (n_lights,
    n_cameras) when given, else the nominal frame level (`light_level`) in every camera."""
    if weights is None:
        return np.repeat(light_level(s, factors)[:, None], n_cameras, axis=1)
    return camera_levels(weights, factors)


def measured_weights(raw: Path, n_lights: int, cameras: Sequence[str]) -> np.ndarray:
    """(n_lights, n_cameras) mean linear ``max(R, G, B)`` of each calibration render."""
    w = np.zeros((n_lights, len(cameras)))
    for c, cam in enumerate(cameras):
        for i in range(n_lights):
            path = calibration_path(raw, cam, i)
            if not path.is_file():
                raise MhbenchError(
                    f"internal: calibration render {path} is missing; "
                    "run the generation again without --resume"
                )
            rgb = read_exr(path).rgb
            w[i, c] = float(rgb.max(axis=2).mean(dtype=np.float64))
    return w


def weights_json(s: Scenario, cameras: Sequence[str], weights: np.ndarray) -> bytes:
    """``extras/lighting_weights.json``: the measured weights, per light and camera."""
    doc = {
        "format": "mhbench-lighting-weights",
        "version": 1,
        "quantity": "mean linear max(R, G, B) of the empty scene, only this light on at "
        "its nominal energy",
        "calibration_scale": CALIBRATION_SCALE,
        "cameras": list(cameras),
        "lights": [
            {"name": lt.name, "weights": [float(v) for v in row]}
            for lt, row in zip(s.lights, weights, strict=True)
        ],
    }
    return (json.dumps(doc, indent=2) + "\n").encode("utf-8")
