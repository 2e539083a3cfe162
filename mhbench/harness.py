"""Run a tracker over a dataset honestly: every frame in order, decoded once, each ``step`` timed.

A prefetch thread decodes the next multi-view frame while the tracker works
on the current one; only ``step`` is inside the timer. The predictions are
validated and written atomically as ``predictions.csv``, the run's facts as
``run.json``. `run_tracker_isolated` runs the same in a child process with a
time limit, so a tracker that hangs or crashes the interpreter is reported
as failed instead of taking the evaluation down with it.

A tracker may report where its time goes: after each ``step``, a
``module_seconds_`` attribute (dict of module name -> seconds spent in it
during that step) is collected into ``run.json`` as ``module_seconds``
(module -> seconds per frame, NaN where the module did not report).
"""

from __future__ import annotations

import json
import multiprocessing
import queue
import signal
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

__all__ = ["RunResult", "TrackerFailed", "run_tracker", "run_tracker_isolated"]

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
    module_seconds: dict[str, tuple[float, ...]] | None = None
    """Module -> seconds per frame, when the tracker reports ``module_seconds_``."""

    @classmethod
    def from_json(cls, path: str | Path) -> RunResult:
        """Read back the ``run.json`` that `run_tracker` wrote."""
        facts = json.loads(Path(path).read_text(encoding="utf-8"))
        modules = facts.get("module_seconds")
        return cls(
            tracker=facts["tracker"],
            params=facts["params"],
            dataset=facts["dataset"],
            manifest_sha256=facts["manifest_sha256"],
            n_frames=facts["n_frames"],
            fps=facts["fps"],
            step_seconds=tuple(facts["step_seconds"]),
            module_seconds=None
            if modules is None
            else {k: tuple(float(x) for x in v) for k, v in modules.items()},
        )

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


def run_tracker(
    tracker: Tracker, dataset: str | Path, out_dir: str | Path, progress: bool = False
) -> RunResult:
    """Run ``tracker`` over every frame of ``dataset``; write predictions.csv and run.json.
    ``progress``: show a progress bar on a terminal's stderr (frames, frames per second)."""
    import hashlib

    ds = Dataset.open(dataset)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _remove_run_files(out)  # a failed run must not leave an older run's files behind
    label = getattr(type(tracker), "name", type(tracker).__name__)
    try:
        tracker.reset(SceneInfo.from_dataset(ds.root))
    except Exception as exc:
        raise TrackerFailed(
            f"tracker {label!r} raised {type(exc).__name__}: {exc} (in reset)"
        ) from exc
    rows: list[tuple[int, int, float, float, float, float]] = []
    seconds: list[float] = []
    modules: dict[str, list[float]] = {}
    for frame in _with_progress(_prefetch(ds), ds.n_frames, label, progress):
        t0 = time.perf_counter()
        try:
            targets = tracker.step(frame)
        except Exception as exc:
            raise TrackerFailed(
                f"tracker {label!r} raised {type(exc).__name__}: {exc} (at frame {frame.index})"
            ) from exc
        seconds.append(time.perf_counter() - t0)
        profile = getattr(tracker, "module_seconds_", None)
        for name, value in (profile or {}).items():
            column = modules.setdefault(str(name), [float("nan")] * (len(seconds) - 1))
            column.append(float(value))
        for column in modules.values():
            column.extend([float("nan")] * (len(seconds) - len(column)))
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
        module_seconds={k: tuple(v) for k, v in modules.items()} if modules else None,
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


RUN_FILES = ("predictions.csv", "run.json")
"""What a run writes into its folder."""


def _remove_run_files(out: Path) -> None:
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)


def _with_progress(
    frames: Iterator[MultiViewFrame], total: int, label: str, show: bool
) -> Iterator[MultiViewFrame]:
    """``frames``, with a rich progress bar on stderr when ``show`` and stderr is a terminal."""
    import sys

    if not show or not sys.stderr.isatty():
        yield from frames
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    columns = (
        "{task.description}", BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()
    )  # fmt: skip
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(f"{label}: frames", total=total)
        for frame in frames:
            yield frame
            bar.advance(task)


def _child(tracker: Tracker, dataset: str, out_dir: str, conn, progress: bool) -> None:
    try:
        run_tracker(tracker, dataset, out_dir, progress)
    except BaseException as exc:  # reported to the parent, which raises it there
        message = str(exc) if isinstance(exc, MhbenchError) else f"{type(exc).__name__}: {exc}"
        conn.send((type(exc).__name__, message))
    else:
        conn.send(None)
    finally:
        conn.close()


def run_tracker_isolated(
    tracker: Tracker,
    dataset: str | Path,
    out_dir: str | Path,
    timeout_s: float,
    progress: bool = False,
) -> RunResult:
    """`run_tracker` in a child process (``spawn``) allowed ``timeout_s`` seconds in all.

    ``tracker`` must pickle (a freshly built tracker does: it holds only its
    parameters). Raises `TrackerFailed` when the tracker raises, runs past the
    limit (the child is killed) or its process dies; nothing is left in
    ``out_dir`` from the failed run.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    label = getattr(type(tracker), "name", type(tracker).__name__)
    ctx = multiprocessing.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(
        target=_child,
        args=(tracker, str(dataset), str(out), send, progress),
        name=f"tracker-{label}",
    )
    child.start()
    send.close()
    child.join(timeout_s)
    if child.is_alive():
        child.kill()
        child.join()
        _remove_run_files(out)
        raise TrackerFailed(f"tracker {label!r} timed out after {timeout_s:g} s (killed)")
    try:
        report = receive.recv() if receive.poll() else None
    except EOFError:  # the child died before it could say anything
        report = None
    if report is not None:
        raise TrackerFailed(report[1])
    if child.exitcode != 0:
        _remove_run_files(out)
        code = child.exitcode or 0
        how = (
            f"was killed by {signal.Signals(-code).name}"
            if code < 0
            else f"exited with status {code}"
        )
        raise TrackerFailed(f"tracker {label!r} process {how}")
    return RunResult.from_json(out / "run.json")
