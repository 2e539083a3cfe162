"""Runtime per frame: the wall time of each ``step`` and, where reported, of each module."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mhbench.reports.figures import svg_figure

__all__ = ["runtime_figure"]


def runtime_figure(
    step_seconds: list[float], module_seconds: dict[str, list[float]], fps: float, path: Path
) -> str:
    """Milliseconds per frame of ``step`` (and of each module) against time, log scale; the
    frame budget ``1000 / fps`` ms is the real-time line. Returns the file name."""
    floor = 1e-4  # ms: zero times are drawn here on the log scale
    ms = np.maximum(np.asarray(step_seconds, dtype=np.float64) * 1000.0, floor)
    t = np.arange(len(ms)) / fps
    with svg_figure(path, 10.0, 3.2) as fig:
        ax = fig.add_subplot()
        ax.plot(t, ms, color="black", lw=1.0, label="step")
        # module names are the tracker's strings: the legend numbers them in the order of
        # module_seconds, the page names them; one with another number of frames is left out
        for i, v in enumerate(module_seconds.values()):
            if len(v) == len(ms):
                m = np.maximum(np.asarray(v, dtype=np.float64) * 1000.0, floor)
                ax.plot(t, m, lw=0.8, alpha=0.8, label=f"module {i + 1}")
        ax.axhline(1000.0 / fps, color="#c0392b", ls="--", lw=1.0, label="real time")
        ax.set_ylabel("ms per frame")
        ax.set_xlabel("time (s)")
        ax.set_yscale("log")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return path.name
