"""The tracker interface: a small object with ``reset(scene)`` and ``step(frame)``.

A tracker's constructor only stores its keyword parameters (scikit-learn
style: every ``__init__`` argument is an attribute of the same name), so
`Tracker.get_params` can put them into every result; per-run state ends in
``_`` and is set in `Tracker.reset`. A parameter whose default is a (frozen)
dataclass is a group: its fields are named ``<group>__<field>`` (scikit-learn's
nested keys) in `Tracker.param_names`, `Tracker.get_params`,
`Tracker.set_params` and `Tracker.from_params`. ``step`` is called for every frame, in
order, empty ones too.
"""

from __future__ import annotations

import abc
import dataclasses
import inspect
from collections.abc import Iterable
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

    renamed_params: ClassVar[dict[str, str]] = {}
    """Old parameter name -> its name now, for the hint of an unknown parameter."""

    @classmethod
    def _groups(cls) -> dict[str, Any]:
        """Constructor parameter -> its default, for the parameters that are groups (a
        dataclass instance as default)."""
        sig = inspect.signature(cls.__init__)
        return {
            p.name: p.default
            for p in sig.parameters.values()
            if dataclasses.is_dataclass(p.default) and not isinstance(p.default, type)
        }

    @classmethod
    def _arg_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        return [
            p.name
            for p in sig.parameters.values()
            if p.name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        ]

    @classmethod
    def param_names(cls) -> list[str]:
        """The parameters, in constructor order; a group (a parameter whose default is a
        dataclass) is listed as its fields, ``<group>__<field>``."""
        groups = cls._groups()
        names: list[str] = []
        for name in cls._arg_names():
            if name in groups:
                names += [f"{name}__{f.name}" for f in dataclasses.fields(groups[name]) if f.init]
            else:
                names.append(name)
        return names

    @classmethod
    def default_params(cls) -> dict[str, Any]:
        """Parameter name (`param_names`) -> default value (``inspect.Parameter.empty`` if
        required)."""
        sig = inspect.signature(cls.__init__)
        groups = cls._groups()
        out: dict[str, Any] = {}
        for name in cls._arg_names():
            if name in groups:
                out.update(_fields_of(name, groups[name]))
            else:
                out[name] = sig.parameters[name].default
        return out

    def get_params(self) -> dict[str, Any]:
        """The parameters as stored, by `param_names`: ``type(t).from_params(**t.get_params())``
        is an equal tracker."""
        groups = self._groups()
        out: dict[str, Any] = {}
        for name in self._arg_names():
            value = getattr(self, name)
            if name in groups and dataclasses.is_dataclass(value):
                out.update(_fields_of(name, value))
            else:
                out[name] = value
        return out

    @classmethod
    def check_param_names(cls, names: Iterable[str]) -> list[str]:
        """The names in ``names`` that are not parameters, each with its hint: ``"x"``,
        or ``"x (now called y)"`` for a name in `renamed_params`."""
        known = set(cls.param_names()) | set(cls._groups())
        return [
            f"{n} (now called {cls.renamed_params[n]})" if n in cls.renamed_params else n
            for n in sorted(set(names) - known)
        ]

    @classmethod
    def _split(cls, params: dict[str, Any], base: dict[str, Any]) -> dict[str, Any]:
        """Constructor arguments: ``base`` (argument -> value) with ``params`` applied,
        ``<group>__<field>`` keys replacing the field in the group's value."""
        unknown = cls.check_param_names(params)
        if unknown:
            raise ValueError(
                f"{cls.__name__}: unknown parameter(s) {unknown}; "
                f"expected some of {cls.param_names()}"
            )
        out = dict(base)
        fields: dict[str, dict[str, Any]] = {}
        for key, value in params.items():
            group, sep, name = key.partition("__")
            if sep:
                fields.setdefault(group, {})[name] = value
            else:
                out[key] = value
        groups = cls._groups()
        for group, changes in fields.items():
            out[group] = dataclasses.replace(out.get(group, groups[group]), **changes)
        return out

    @classmethod
    def from_params(cls, **params: Any) -> Self:
        """A tracker built from parameters named as in `param_names` (nested keys too)."""
        return cls(**cls._split(params, {}))

    def set_params(self, **params: Any) -> Self:
        """Change parameters, nested keys too (takes effect at the next `reset`)."""
        current = {name: getattr(self, name) for name in self._arg_names()}
        for key, value in self._split(params, current).items():
            setattr(self, key, value)
        return self


def _fields_of(group: str, value: Any) -> dict[str, Any]:
    return {
        f"{group}__{f.name}": getattr(value, f.name) for f in dataclasses.fields(value) if f.init
    }
