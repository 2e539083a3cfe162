"""The tracker interface: a small object with ``reset(scene)`` and ``step(frame)``.

A tracker's constructor only stores its keyword parameters (scikit-learn
style: every ``__init__`` argument is an attribute of the same name), so
`Tracker.get_params` can put them into every result; per-run state ends in
``_`` and is set in `Tracker.reset`. ``step`` is called for every frame, in
order, empty ones too.
"""

from __future__ import annotations

import abc
import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Self

import numpy as np

from mhbench.camera import Camera
from mhbench.dataset.frames import MultiViewFrame

__all__ = ["MultiViewFrame", "SceneInfo", "TrackedTarget", "Tracker"]


@dataclass(frozen=True)
class TrackedTarget:
    """One tracked target at one frame: its id and the 3D centre of its box.

    ``x, y, z``: metres, world frame (z up, floor at 0); ``confidence``:
    optional, higher is more confident.
    """

    target_id: int
    x: float
    y: float
    z: float
    confidence: float | None = None


@dataclass(frozen=True)
class SceneInfo:
    """What a tracker may know before the first frame.

    ``cameras``: calibration, in the order of `MultiViewFrame.images`;
    ``fps``: frames per second; ``tracking_area``: floor polygon (x, y),
    metres; ``backgrounds``: camera -> lighting state -> (H, W, 3) uint8 BGR
    empty-scene plate, when the dataset has them; ``dataset_root``: the
    dataset folder (only baselines that check the metrics, such as
    ``oracle``, read its ground truth).
    """

    cameras: tuple[Camera, ...]
    fps: float
    tracking_area: tuple[tuple[float, float], ...]
    backgrounds: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    dataset_root: Path | None = None

    @classmethod
    def from_dataset(cls, root: str | Path) -> SceneInfo:
        """The scene of a dataset folder (calibration, fps, tracking area, plates)."""
        import yaml

        from mhbench.dataset import Dataset

        ds = Dataset.open(root)
        scenario = yaml.safe_load((ds.root / "scenario.yaml").read_text(encoding="utf-8"))
        polygon = scenario.get("tracking_area", {}).get("polygon", [])
        plates = {
            cam.name: {
                state: ds.background(cam.name, state) for state in ds.background_states(cam.name)
            }
            for cam in ds.cameras
        }
        return cls(
            cameras=tuple(ds.cameras),
            fps=ds.fps,
            tracking_area=tuple((float(x), float(y)) for x, y in polygon),
            backgrounds={k: v for k, v in plates.items() if v},
            dataset_root=ds.root,
        )


class Tracker(abc.ABC):
    """Base class of tracker plug-ins (entry-point group ``mhbench.trackers``)."""

    name: ClassVar[str]
    """Registry name, e.g. ``reference``."""

    @abc.abstractmethod
    def reset(self, scene: SceneInfo) -> None:
        """Forget everything and prepare for a new sequence of ``scene``."""

    @abc.abstractmethod
    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        """Process one frame; return every target tracked at it (``[]`` if none)."""

    @classmethod
    def param_names(cls) -> list[str]:
        """The constructor's keyword parameters, in order."""
        sig = inspect.signature(cls.__init__)
        return [
            p.name
            for p in sig.parameters.values()
            if p.name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        ]

    @classmethod
    def default_params(cls) -> dict[str, Any]:
        """Parameter name -> default value (``inspect.Parameter.empty`` if required)."""
        sig = inspect.signature(cls.__init__)
        return {name: sig.parameters[name].default for name in cls.param_names()}

    def get_params(self) -> dict[str, Any]:
        """The constructor parameters as stored: ``type(t)(**t.get_params())`` is an equal tracker."""
        return {name: getattr(self, name) for name in self.param_names()}

    def set_params(self, **params: Any) -> Self:
        """Change parameters (takes effect at the next `reset`)."""
        unknown = set(params) - set(self.param_names())
        if unknown:
            raise ValueError(
                f"{type(self).__name__}: unknown parameter(s) {sorted(unknown)}; "
                f"expected some of {self.param_names()}"
            )
        for key, value in params.items():
            setattr(self, key, value)
        return self
