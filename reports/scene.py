"""The dataset side of a report: ground truth, cameras, room and tracking area.

Read once per dataset folder and shared by every run on it. A dataset that
is gone (moved, deleted) gives None and the report leaves out what needs it;
one that is there but malformed raises :class:`UserInputError`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from mhbench.camera import Camera
from mhbench.dataset import Dataset
from mhbench.errors import UserInputError

__all__ = ["Scene", "load_scene"]


@dataclass(frozen=True, eq=False)
class Scene:
    """What the report reads from one dataset.

    ``room_size``: (3,) metres (x, y, z extents; the room is centred on the
    origin) or None; ``tracking_area``: (n, 2) floor polygon, metres, or None;
    tables as :class:`mhbench.dataset.Dataset` reads them.
    """

    dataset: Dataset
    name: str
    room_size: np.ndarray | None
    tracking_area: np.ndarray | None
    trajectories: pd.DataFrame
    events: pd.DataFrame
    lighting: pd.DataFrame
    manifest_sha256: str

    @property
    def fps(self) -> float:
        """Frames per second."""
        return self.dataset.fps

    @property
    def n_frames(self) -> int:
        """Frames per camera."""
        return self.dataset.n_frames

    @property
    def cameras(self) -> tuple[Camera, ...]:
        """The calibrated cameras, in dataset order."""
        return self.dataset.cameras

    @property
    def target_ids(self) -> list[int]:
        """Ground-truth target ids, sorted."""
        return sorted(int(t) for t in self.trajectories["target_id"].unique())


def _array(value: Any, shape_tail: int, where: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise UserInputError(f"{where}: expected numbers, got {value!r}") from None
    if a.ndim != (1 if shape_tail == 0 else 2) or (shape_tail and a.shape[1] != shape_tail):
        raise UserInputError(f"{where}: unexpected shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise UserInputError(f"{where}: expected finite numbers")
    return a


def _scenario_fields(path: Path) -> tuple[str | None, np.ndarray | None, np.ndarray | None]:
    import yaml

    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise UserInputError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise UserInputError(f"{path}: expected a YAML mapping")
    name = data.get("name")
    room = data.get("room")
    area = data.get("tracking_area")
    size = None
    if isinstance(room, dict) and room.get("size") is not None:
        size = _array(room["size"], 0, f"{path}: room.size")
        if size.shape != (3,):
            raise UserInputError(f"{path}: room.size: expected [x, y, z] metres")
    polygon = None
    if isinstance(area, dict) and area.get("polygon") is not None:
        polygon = _array(area["polygon"], 2, f"{path}: tracking_area.polygon")
    return (str(name) if name is not None else None), size, polygon


def load_scene(dataset: Path | None) -> Scene | None:
    """The scene of the dataset at ``dataset``; None when it is not there or is sealed
    (its ground truth is in a truth bundle the report is not given)."""
    if dataset is None or not (dataset / "manifest.json").is_file():
        return None
    ds = Dataset.open(dataset)
    if ds.manifest.sealed:
        return None
    name, size, polygon = None, None, None
    if (ds.root / "scenario.yaml").is_file():
        name, size, polygon = _scenario_fields(ds.root / "scenario.yaml")
    return Scene(
        dataset=ds,
        name=name or ds.root.name,
        room_size=size,
        tracking_area=polygon,
        trajectories=ds.trajectories(),
        events=ds.events(),
        lighting=ds.lighting(),
        manifest_sha256=hashlib.sha256((ds.root / "manifest.json").read_bytes()).hexdigest(),
    )
