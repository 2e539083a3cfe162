"""Run a tracker over a dataset honestly: every frame in order, decoded once, each ``step`` timed.

A prefetch thread decodes the next multi-view frame while the tracker works
on the current one; only ``step`` is inside the timer. The predictions are
validated and written atomically as ``predictions.csv``, the run's facts as
``run.json``.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from mhbench.dataset import Dataset, MultiViewFrame, write_predictions
from mhbench.dataset.atomic import atomic_write_bytes
from mhbench.errors import MhbenchError
from mhbench.tracker import SceneInfo, Tracker

__all__ = ["RunResult", "TrackerFailed", "run_tracker"]

PREFETCH = 2
"""Frames decoded ahead of the tracker."""


class TrackerFailed(MhbenchError):
    """The tracker itself raised; the message names it, the exception and the frame."""


@dataclass(frozen=True)
class RunResult:
    """Facts of one run; ``step_seconds`` (n_frames,) wall time of each ``step``."""

    tracker: str
    params: dict
    dataset: str
    manifest_sha256: str
    n_frames: int
    fps: float
    step_seconds: tuple[float, ...]

    @property
    def frames_per_second(self) -> float:
        """Frames the tracker processes per second of ``step`` time."""
        total = sum(self.step_seconds)
        return self.n_frames / total if total > 0 else float("inf")

    @property
    def real_time_factor(self) -> float:
        """Tracker speed over the dataset's frame rate (> 1: faster than real time)."""
        return self.frames_per_second / self.fps


def _prefetch(ds: Dataset) -> Iterator[MultiViewFrame]:
    q: queue.Queue = queue.Queue(maxsize=PREFETCH)
    done = object()

    def work() -> None:
        try:
            for frame in ds.multiview_frames():
                q.put(frame)
        except BaseException as exc:  # re-raised in the consumer
            q.put(exc)
        q.put(done)

    threading.Thread(target=work, daemon=True).start()
    while (item := q.get()) is not done:
        if isinstance(item, BaseException):
            raise item
        yield item


def run_tracker(tracker: Tracker, dataset: str | Path, out_dir: str | Path) -> RunResult:
    """Run ``tracker`` over every frame of ``dataset``; write predictions.csv and run.json."""
    import hashlib

    ds = Dataset.open(dataset)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    label = getattr(type(tracker), "name", type(tracker).__name__)
    try:
        tracker.reset(SceneInfo.from_dataset(ds.root))
    except Exception as exc:
        raise TrackerFailed(
            f"tracker {label!r} raised {type(exc).__name__}: {exc} (in reset)"
        ) from exc
    rows: list[tuple[int, int, float, float, float, float]] = []
    seconds: list[float] = []
    for frame in _prefetch(ds):
        t0 = time.perf_counter()
        try:
            targets = tracker.step(frame)
        except Exception as exc:
            raise TrackerFailed(
                f"tracker {label!r} raised {type(exc).__name__}: {exc} (at frame {frame.index})"
            ) from exc
        seconds.append(time.perf_counter() - t0)
        rows.extend(
            (
                frame.index,
                t.target_id,
                t.x,
                t.y,
                t.z,
                np.nan if t.confidence is None else t.confidence,
            )
            for t in targets
        )
    df = pd.DataFrame(rows, columns=["frame", "target_id", "x", "y", "z", "confidence"])
    if df["confidence"].isna().all():
        df = df.drop(columns="confidence")
    write_predictions(df, out / "predictions.csv")
    result = RunResult(
        tracker=label,
        params=tracker.get_params(),
        dataset=str(ds.root),
        manifest_sha256=hashlib.sha256((ds.root / "manifest.json").read_bytes()).hexdigest(),
        n_frames=ds.n_frames,
        fps=ds.fps,
        step_seconds=tuple(seconds),
    )
    from mhbench import __version__

    facts = {
        **asdict(result),
        "mhbench_version": __version__,
        "frames_per_second": result.frames_per_second,
        "real_time_factor": result.real_time_factor,
    }
    atomic_write_bytes(out / "run.json", (json.dumps(facts, indent=1, default=str) + "\n").encode())
    return result
