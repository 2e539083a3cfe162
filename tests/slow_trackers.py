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


class Traced(_Stateless):
    """Sets ``frame_trace_`` from frame 1 on (numpy values, a NaN, keys out of order);
    ``bad`` sets a trace that is not a dict at frame 1."""

    name = "traced"

    def __init__(self, bad: bool = False) -> None:
        self.bad = bad

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        import numpy as np

        if frame.index == 0:
            self.frame_trace_ = None
        elif self.bad:
            self.frame_trace_ = [1, 2]
        else:
            self.frame_trace_ = {
                "scan": frame.index == 2,
                "rebuilding": np.array([True, False]),
                "targets": [{"id": 4, "colour_distance": np.float32(0.5), "log_flow": np.nan}],
            }
        return [TrackedTarget(4, 0.0, 0.0, 0.9)]
