"""Trackers that hang, die or report their modules' time, importable by a child process."""

from __future__ import annotations

import os
import signal
import time

from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker


class _Stateless(Tracker):
    """Nothing to reset."""

    def reset(self, scene: SceneInfo) -> None:
        pass


class Hanging(_Stateless):
    """Sleeps ``seconds`` in every step."""

    name = "hanging"

    def __init__(self, seconds: float = 60.0) -> None:
        self.seconds = seconds

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        time.sleep(self.seconds)
        return []


class Dying(_Stateless):
    """Kills its own process at frame ``at``."""

    name = "dying"

    def __init__(self, at: int = 1) -> None:
        self.at = at

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        if frame.index == self.at:
            os.kill(os.getpid(), signal.SIGKILL)
        return []


class Raising(_Stateless):
    """Raises at frame ``at``."""

    name = "raising"

    def __init__(self, at: int = 1) -> None:
        self.at = at

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        if frame.index == self.at:
            raise ValueError("bad frame")
        return [TrackedTarget(1, 0.0, 0.0, 0.9)]


class Profiled(_Stateless):
    """Reports a "detect" module every frame and a "fuse" module from frame 1 on."""

    name = "profiled"

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        self.module_seconds_ = {"detect": 0.5 + frame.index}
        if frame.index >= 1:
            self.module_seconds_["fuse"] = 0.25
        return []
