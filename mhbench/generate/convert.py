"""Convert one rendered camera image (raw EXR passes + scene state) into dataset files and rows."""

from __future__ import annotations

import functools
import json
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mhbench.camera import Camera
from mhbench.dataset.writer import StagedFiles
from mhbench.generate.ground_truth import FrameState, visibility_row
from mhbench.generate.job import PassIndex
from mhbench.generate.passes import Warp, linear_to_srgb8, read_exr
from mhbench.scenario import Scenario

__all__ = ["Converter", "load_part_geometry"]


def load_part_geometry(path: Path, scenario: Scenario) -> dict[int, list[np.ndarray]]:
    """Local part vertices per target id, in part order, from the worker's ``parts.npz``."""
    with np.load(path) as data:
        out: dict[int, list[np.ndarray]] = {}
        for h in scenario.humans:
            parts = []
            k = 0
            while f"h{h.id}_p{k}" in data:
                parts.append(np.array(data[f"h{h.id}_p{k}"]))
                k += 1
            out[h.id] = parts
    return out


@functools.lru_cache(maxsize=8)
def _state(path: Path, mtime_ns: int) -> FrameState:
    """A frame's read-back scene, parsed once for all its cameras (``mtime_ns`` keys the
    cache, so a state file rewritten by a later run is read again)."""
    return FrameState.from_json(json.loads(path.read_text(encoding="utf-8")))


def _encode_png16(labels: np.ndarray) -> bytes:
    import cv2

    ok, buf = cv2.imencode(".png", labels.astype(np.uint16), [cv2.IMWRITE_PNG_COMPRESSION, 3])
    assert ok
    return buf.tobytes()


@dataclass
class Converter:
    """Turns raw passes into frames, extras and ground-truth rows for one dataset.

    ``cameras`` are the dataset cameras (as read back from Blender, with the
    scenario's distortion); ``warps`` map each camera's pinhole render into it.
    """

    scenario: Scenario
    cameras: dict[str, Camera]
    warps: dict[str, Warp]
    writer: StagedFiles
    parts: dict[int, list[np.ndarray]]
    camera_order: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(
        default_factory=lambda: {"read_exr_s": 0.0, "write_image_s": 0.0, "ground_truth_s": 0.0}
    )
    """Host seconds spent per step, summed over images (for the benchmark)."""
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def _add(self, key: str, t0: float) -> float:
        now = time.perf_counter()
        with self._lock:
            self.timings[key] += now - t0
        return now

    def _image(self, raw_rgb: np.ndarray, camera: str, frame: int) -> np.ndarray:
        sigma = self.scenario.render.sensor_noise.sigma
        rgb = self.warps[camera].image(raw_rgb)
        rng = None
        if sigma > 0:
            cam_index = self.camera_order.index(camera)
            rng = np.random.default_rng([self.scenario.seed, 2_000 + cam_index, frame])
        return linear_to_srgb8(rgb, sigma, rng)

    def frame(
        self, exr: Path, state_path: Path, camera: str, frame: int
    ) -> tuple[list[dict], dict, list[str]]:
        """Write frame ``frame`` of ``camera`` (and its extras).

        Returns its visibility rows, ``{frame, camera, mean_v}`` and the
        dataset-relative paths written.
        """
        t0 = time.perf_counter()
        raw = read_exr(exr)
        t0 = self._add("read_exr_s", t0)
        outputs = self.scenario.outputs
        image = self._image(raw.rgb, camera, frame)
        self.writer.write_frame(camera, frame, image)
        written = [f"frames/{camera}/{frame:06d}.png"]
        t0 = self._add("write_image_s", t0)
        mean_v = float(image.max(axis=2).mean())
        labels = self.warps[camera].labels(raw.index)
        state = _state(state_path, state_path.stat().st_mtime_ns)
        cam = self.cameras[camera]
        rows = [  # a row per camera for every target in the scene at this frame
            visibility_row(frame, cam, h, PassIndex.human(i), labels, self.parts[h.target_id])
            for i, h in enumerate(state.humans)
            if h.present
        ]
        if outputs.instance_masks:
            ids = np.zeros(labels.shape, dtype=np.int64)
            for i, h in enumerate(state.humans):
                ids[labels == PassIndex.human(i)] = h.target_id + 1
            rel = f"instances/{camera}/{frame:06d}.png"
            self.writer.write_extra(rel, _encode_png16(ids))
            written.append(f"extras/{rel}")
        if outputs.depth and raw.depth is not None:
            depth = self.warps[camera].image(raw.depth[..., None])
            rel = f"depth/{camera}/{frame:06d}.exr"
            self.writer.write_extra(rel, _depth_exr(depth))
            written.append(f"extras/{rel}")
        self._add("ground_truth_s", t0)
        return rows, {"frame": frame, "camera": camera, "mean_v": mean_v}, written

    def plate(self, exr: Path, camera: str, name: str) -> None:
        """Write the empty-scene plate ``name`` of ``camera`` (noise-free)."""
        raw = read_exr(exr)
        rgb = self.warps[camera].image(raw.rgb)
        self.writer.write_background(camera, name, linear_to_srgb8(rgb))


def _depth_exr(depth: np.ndarray) -> bytes:
    """A single-channel float32 EXR (metres along the optical axis), no time stamps."""
    import tempfile

    import OpenEXR

    z = np.ascontiguousarray(np.squeeze(depth).astype(np.float32))
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "depth.exr"
        with OpenEXR.File(header, {"Z": z}) as f:
            f.write(str(path))
        return path.read_bytes()
