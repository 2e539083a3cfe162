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
from typing import TYPE_CHECKING, Any, ClassVar, Self

import numpy as np

from mhbench.camera import Camera
from mhbench.dataset.frames import MultiViewFrame

if TYPE_CHECKING:
    import pandas as pd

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
    """What a tracker may know before the first frame: the public view's facts.

    ``cameras``: calibration, in the order of `MultiViewFrame.images`;
    ``fps``: frames per second; ``tracking_area``: floor polygon (x, y),
    metres; ``backgrounds``: camera -> lighting state -> (H, W, 3) uint8 BGR
    empty-scene plate, only the plates the protocol gives (under ``initial``
    those of frame 0's light); ``protocol``: the name of the protocol
    (`mhbench.protocol.PROTOCOLS`); ``trajectories``: the ground-truth
    trajectories table, only under the ``oracle`` protocol (None otherwise).
    It holds no path: nothing leads from it into the dataset.
    """

    cameras: tuple[Camera, ...]
    fps: float
    tracking_area: tuple[tuple[float, float], ...]
    backgrounds: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    protocol: str = "initial"
    trajectories: pd.DataFrame | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_public_view(cls, path: str | Path) -> SceneInfo:
        """The scene of a public view folder (`mhbench.view`)."""
        from mhbench.view import PublicView

        view = PublicView.open(path)
        return cls(
            cameras=view.cameras,
            fps=view.fps,
            tracking_area=view.tracking_area,
            backgrounds=view.backgrounds(),
            protocol=view.protocol,
            trajectories=view.trajectories(),
        )

    @classmethod
    def from_dataset(cls, root: str | Path, protocol: str = "initial") -> SceneInfo:
        """The scene a tracker gets from the dataset at ``root`` under ``protocol``: read
        from a public view built for it (`mhbench.protocol.public_view`), by the same rules."""
        from mhbench.protocol import public_view

        with public_view(root, protocol) as view:
            return cls.from_public_view(view)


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
