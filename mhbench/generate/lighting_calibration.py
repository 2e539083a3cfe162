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
to ``calib/<camera>/<light index>.exr``). The level does not depend on the
weights when every light follows the same factor row (then it is that row
in every camera), and Workbench ignores the scene's lights (there the
nominal `light_weights` are kept and nothing is calibrated).

The same renders tell where the sensor clips: the empty scene's linear
image from camera ``c`` at frame ``t`` is ``sum_i f_i(t) E[i, c]`` (``E`` the
renders themselves), and its pixels with ``max(R, G, B) >= 1`` come out at
V = 255 (`clipped_fractions`). The ``saturated`` label reads that fraction
(`LightingThresholds.saturated_clipped`), so Cycles scenes with a light are
calibrated whenever it is set, whatever their schedules.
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
    "clipped_fractions",
    "measured_weights",
    "needs_calibration",
    "per_camera_levels",
    "schedules_differ",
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


def schedules_differ(factors: np.ndarray) -> bool:
    """Whether two of the (n_lights, n_frames) factor rows differ (only then do a light's
    weights change the level)."""
    return len(factors) >= 2 and not bool((factors == factors[:1]).all())


def needs_calibration(s: Scenario, factors: np.ndarray) -> bool:
    """Whether the scene needs calibration renders, from the (n_lights, n_frames) factors.

    False for Workbench (it ignores scene lights) and for a scene without
    lights; otherwise true when the ``saturated`` label reads the clipped
    fraction (``saturated_clipped`` set) or the lights' schedules differ.
    """
    if s.render.engine == "workbench" or len(factors) == 0:
        return False
    return s.outputs.lighting_thresholds.saturated_clipped is not None or schedules_differ(factors)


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


def _renders(raw: Path, n_lights: int, camera: str) -> np.ndarray:
    """(n_lights, h, w, 3) linear calibration renders of one camera."""
    stack = []
    for i in range(n_lights):
        path = calibration_path(raw, camera, i)
        if not path.is_file():
            raise MhbenchError(
                f"internal: calibration render {path} is missing; "
                "run the generation again without --resume"
            )
        stack.append(read_exr(path).rgb.astype(np.float64))
    return np.stack(stack)


def measured_weights(raw: Path, n_lights: int, cameras: Sequence[str]) -> np.ndarray:
    """(n_lights, n_cameras) mean linear ``max(R, G, B)`` of each calibration render."""
    w = np.zeros((n_lights, len(cameras)))
    for c, cam in enumerate(cameras):
        w[:, c] = _renders(raw, n_lights, cam).max(axis=3).mean(axis=(1, 2))
    return w


def clipped_fractions(
    raw: Path, cameras: Sequence[str], factors: np.ndarray, chunk: int = 64
) -> np.ndarray:
    """(n_frames, n_cameras) fraction of each camera's view of the empty scene that clips.

    ``factors``: (n_lights, n_frames) power factors. A pixel clips when the
    linear ``max(R, G, B)`` of ``sum_i f_i(t) E[i]`` reaches 1, the top of the
    sensor's range (it is written as V = 255). ``chunk`` frames are summed at
    a time, to bound memory on long scenes.
    """
    f = np.asarray(factors, dtype=np.float64)
    n_lights, n_frames = f.shape
    out = np.zeros((n_frames, len(cameras)))
    for c, cam in enumerate(cameras):
        renders = _renders(raw, n_lights, cam)
        flat = renders.reshape(n_lights, -1)  # (n_lights, h * w * 3)
        for a in range(0, n_frames, chunk):
            linear = (f[:, a : a + chunk].T @ flat).reshape(-1, *renders.shape[1:])
            out[a : a + chunk, c] = (linear.max(axis=3) >= 1.0).mean(axis=(1, 2))
    return out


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
