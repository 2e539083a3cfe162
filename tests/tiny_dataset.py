"""A tiny synthetic dataset (2 cameras, 3 frames of 32x24) written with the real writer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from mhbench.camera import Camera
from mhbench.dataset import NO_CAMERA, NO_TARGET, DatasetWriter

W, H = 32, 24
FPS = 10.0
N_FRAMES = 3
CAMERA_NAMES = ("cam0", "cam1")


def make_cameras() -> list[Camera]:
    K = np.array([[30.0, 0.0, 15.5], [0.0, 31.0, 11.5], [0.0, 0.0, 1.0]])
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return [
        Camera(
            K=K,
            dist=np.zeros(0),
            R=np.eye(3),
            t=np.array([0.0, 0.0, 5.0]),
            width=W,
            height=H,
            name="cam0",
        ),
        Camera(
            K=K,
            dist=np.array([0.01, -0.002, 0.0, 0.0, 0.0]),
            R=rz,
            t=np.array([0.1, 0.2, 4.0]),
            width=W,
            height=H,
            name="cam1",
        ),
    ]


def make_image(camera: int, frame: int) -> np.ndarray:
    rng = np.random.default_rng(100 * camera + frame)
    return rng.integers(0, 256, size=(H, W, 3), dtype=np.uint8)


def make_tables() -> dict[str, pd.DataFrame]:
    traj_rows = []
    for f in range(N_FRAMES):
        for tid in (2, 1):  # deliberately unsorted
            traj_rows.append(
                {
                    "frame": f,
                    "time": f / FPS,
                    "target_id": tid,
                    "x": 0.1 * f + tid,
                    "y": -0.2 * tid,
                    "z": 0.9,
                    "foot_x": 0.1 * f + tid,
                    "foot_y": -0.2 * tid,
                    "yaw": 0.3 * tid - math.pi / 2,
                    "vx": 1.0,
                    "vy": 0.0,
                    "vz": 0.0,
                    "width": 0.5,
                    "depth": 0.3,
                    "height": 1.8,
                }
            )
    vis_rows = []
    for f in range(N_FRAMES):
        for cam in CAMERA_NAMES:
            for tid in (1, 2):
                occluded = cam == "cam1" and tid == 2 and f == 1
                vis_rows.append(
                    {
                        "frame": f,
                        "camera": cam,
                        "target_id": tid,
                        "visible_px": 0 if occluded else 40 + f,
                        "full_px": 50,
                        "in_frame_fraction": 1.0,
                        "visible_fraction": 0.0 if occluded else (40 + f) / 50,
                        "bbox_x0": math.nan if occluded else 3.0,
                        "bbox_y0": math.nan if occluded else 4.0,
                        "bbox_x1": math.nan if occluded else 10.5,
                        "bbox_y1": math.nan if occluded else 20.25,
                    }
                )
    light_rows = [
        {
            "frame": f,
            "camera": cam,
            "condition": "good" if f < 2 else "insufficient",
            "light_level": 1.0 if f < 2 else 0.1,
            "mean_v": 120.5 if f < 2 else 12.0,
            "clipped": 0.125 if f < 2 else 0.0,
        }
        for f in range(N_FRAMES)
        for cam in CAMERA_NAMES
    ]
    events = [
        {
            "kind": "light_change",
            "target_id": NO_TARGET,
            "camera": NO_CAMERA,
            "start_frame": 2,
            "end_frame": 2,
        },
        {
            "kind": "occlusion",
            "target_id": 2,
            "camera": "cam1",
            "start_frame": 1,
            "end_frame": 1,
        },
        {
            "kind": "entry",
            "target_id": 1,
            "camera": NO_CAMERA,
            "start_frame": 0,
            "end_frame": 0,
        },
    ]
    return {
        "trajectories": pd.DataFrame(traj_rows),
        "visibility": pd.DataFrame(vis_rows),
        "lighting": pd.DataFrame(light_rows),
        "events": pd.DataFrame(events),
    }


SCENARIO_TEXT = "name: tiny\nseed: 7\ncameras: 2\n"


def write_dataset(
    root: Path,
    *,
    scenario_text: str = SCENARIO_TEXT,
    extras: dict[str, bytes] | None = None,
    **finalize_kw: object,
) -> dict[str, pd.DataFrame]:
    """Write the tiny dataset at ``root``; returns the tables as the writer wrote them.

    ``extras``: files to write under ``extras/`` (path relative to it -> bytes).
    """
    written = {}
    with DatasetWriter(root) as w:
        w.write_scenario_yaml(scenario_text)
        for rel, data in (extras or {}).items():
            w.write_extra(rel, data)
        w.write_calibration(make_cameras())
        for c, cam in enumerate(CAMERA_NAMES):
            for f in range(N_FRAMES):
                w.write_frame(cam, f, make_image(c, f))
            w.write_background(cam, "on", make_image(c, 50))
            w.write_background(cam, "off", np.zeros((H, W, 3), np.uint8))
        for name, df in make_tables().items():
            written[name] = w.write_table(name, df)
        kw = {
            "seed": 7,
            "fps": FPS,
            "n_frames": N_FRAMES,
            "blender_version": "5.3.0",
            "mhbench_version": "0.1.0",
            "initial_plate": "on",
        }
        kw.update(finalize_kw)
        w.finalize(**kw)  # type: ignore[arg-type]
    return written
