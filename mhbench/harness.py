"""Run a tracker over a dataset honestly: every frame in order, decoded once, each ``step`` timed.

The tracker never sees the dataset folder: it runs on the public view that
its protocol allows (`mhbench.protocol.public_view`), and ``run.json``
records the protocol. A prefetch thread decodes the next multi-view frame while the tracker works
on the current one; only ``step`` is inside the timer. The predictions are
validated and written atomically as ``predictions.csv``, the run's facts as
``run.json``. `run_tracker_isolated` runs the same in a child process with a
time limit, so a tracker that hangs or crashes the interpreter is reported
as failed instead of taking the evaluation down with it.

A tracker may report where its time goes: after each ``step``, a
``module_seconds_`` attribute (dict of module name -> seconds spent in it
during that step) is collected into ``run.json`` as ``module_seconds``
(module -> seconds per frame, NaN where the module did not report). It may
also set ``frame_trace_``, a JSON-serialisable dict of what its modules saw
in that step (or None); the traces go into ``trace.jsonl``, a line per frame
(`TRACE_FILE`; the keys the report draws: `mhbench.frame_trace`).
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
from mhbench.jsonable import jsonable
from mhbench.protocol import DEFAULT_PROTOCOL, check_protocol, public_view
from mhbench.tracker import SceneInfo, Tracker
from mhbench.view import PublicView

__all__ = [
    "TRACE_FILE",
    "RunResult",
    "Track",
    "TrackerFailed",
    "run_tracker",
    "run_tracker_isolated",
    "track_view",
    "tracker_label",
]

PREFETCH = 2
"""Frames decoded ahead of the tracker."""

TRACE_FILE = "trace.jsonl"
"""The per-frame traces of a run: ``{"frame": i, "trace": {...} or null}`` a line, every
frame in order, keys sorted, compact, non-finite numbers as null; written only when the
tracker set ``frame_trace_`` at least once."""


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
    protocol: str | None = None
    """What the tracker saw (`mhbench.protocol`); None in a run.json older than protocols."""
    suite: str | None = None
    """The suite the run belongs to; None for a plain ``mhbench eval``."""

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
            protocol=facts.get("protocol"),
            suite=facts.get("suite"),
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


def _prefetch(view: PublicView) -> Iterator[MultiViewFrame]:
    q: queue.Queue = queue.Queue(maxsize=PREFETCH)
    done = object()

    def work() -> None:
        try:
            for frame in view.multiview_frames():
                q.put(frame)
        except BaseException as exc:  # re-raised in the consumer
            q.put(exc)
        q.put(done)

    threading.Thread(target=work, daemon=True).start()
    while (item := q.get()) is not done:
        if isinstance(item, BaseException):
            raise item
        yield item


@dataclass(frozen=True)
class Track:
    """What a tracker made of a public view: ``predictions`` (frame, target_id, x, y, z
    [, confidence]; metres, world frame), ``step_seconds`` (n_frames,) wall time of each
    ``step``, the modules' seconds per frame when it reports them, its parameters, and
    its per-frame traces when it sets ``frame_trace_``."""

    predictions: pd.DataFrame
    step_seconds: tuple[float, ...]
    module_seconds: dict[str, tuple[float, ...]] | None
    params: dict
    frame_traces: tuple[str, ...] | None = None
    """(n_frames,) each frame's line of `TRACE_FILE` (its ``frame_trace_`` as JSON, null
    where it was None); None when the tracker never set one."""


def tracker_label(tracker: Tracker) -> str:
    """The tracker's registry name (its class name when it has none)."""
    return getattr(type(tracker), "name", type(tracker).__name__)


def track_view(tracker: Tracker, view: str | Path, progress: bool = False) -> Track:
    """Run ``tracker`` over every frame of the public view at ``view`` (`mhbench.view`):
    ``reset`` with its `SceneInfo`, then ``step`` on each frame in order, each timed.
    Raises `TrackerFailed` naming the tracker, the exception and the frame."""
    pv = PublicView.open(view)
    label = tracker_label(tracker)
    try:
        tracker.reset(SceneInfo.from_public_view(pv.root))
    except Exception as exc:
        raise TrackerFailed(
            f"tracker {label!r} raised {type(exc).__name__}: {exc} (in reset)"
        ) from exc
    rows: list[tuple[int, int, float, float, float, float]] = []
    seconds: list[float] = []
    modules: dict[str, list[float]] = {}
    traces: list[str] = []
    traced = False
    for frame in _with_progress(_prefetch(pv), pv.n_frames, label, progress):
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
        trace = getattr(tracker, "frame_trace_", None)
        traced = traced or trace is not None
        text = _trace_json(trace, label, frame.index)
        traces.append(f'{{"frame":{frame.index},"trace":{text}}}')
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
    return Track(
        predictions=df,
        step_seconds=tuple(seconds),
        module_seconds={k: tuple(v) for k, v in modules.items()} if modules else None,
        params=tracker.get_params(),
        frame_traces=tuple(traces) if traced else None,
    )


def _trace_json(trace: object, label: str, frame: int) -> str:
    """The ``frame_trace_`` of one step as compact JSON with sorted keys; raises
    `TrackerFailed` when it is neither None nor a JSON-serialisable dict."""
    if trace is not None and not isinstance(trace, dict):
        raise TrackerFailed(
            f"tracker {label!r} set frame_trace_ to a {type(trace).__name__}, expected a "
            f"dict or None (at frame {frame})"
        )
    try:
        return json.dumps(
            jsonable(trace, finite=True), sort_keys=True, separators=(",", ":"), allow_nan=False
        )
    except (TypeError, ValueError) as exc:
        raise TrackerFailed(
            f"tracker {label!r} set a frame_trace_ that is not JSON ({exc}) (at frame {frame})"
        ) from None


def _start(
    tracker: Tracker, dataset: str | Path, out_dir: str | Path, protocol: str
) -> tuple[Dataset, Path]:
    """Open the dataset, check the protocol admits the tracker, empty the run folder."""
    ds = Dataset.open(dataset)
    check_protocol(protocol, type(tracker), tracker_label(tracker))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _remove_run_files(out)  # a failed run must not leave an older run's files behind
    return ds, out


def _finish(
    ds: Dataset, out: Path, label: str, track: Track, protocol: str, suite: str | None
) -> RunResult:
    """Write predictions.csv, trace.jsonl (when the tracker traced) and run.json of
    ``track`` into ``out``."""
    import hashlib

    from mhbench import __version__

    write_predictions(track.predictions, out / "predictions.csv")
    if track.frame_traces is not None:
        lines = "".join(f"{line}\n" for line in track.frame_traces)
        atomic_write_bytes(out / TRACE_FILE, lines.encode())
    result = RunResult(
        tracker=label,
        params=track.params,
        dataset=str(ds.root),
        manifest_sha256=hashlib.sha256((ds.root / "manifest.json").read_bytes()).hexdigest(),
        n_frames=ds.n_frames,
        fps=ds.fps,
        step_seconds=track.step_seconds,
        module_seconds=track.module_seconds,
        protocol=protocol,
        suite=suite,
    )
    facts = {
        **asdict(result),
        "mhbench_version": __version__,
        "frames_per_second": result.frames_per_second,
        "real_time_factor": result.real_time_factor,
    }
    atomic_write_bytes(out / "run.json", (json.dumps(facts, indent=1, default=str) + "\n").encode())
    return result


def run_tracker(
    tracker: Tracker,
    dataset: str | Path,
    out_dir: str | Path,
    progress: bool = False,
    protocol: str = DEFAULT_PROTOCOL,
    suite: str | None = None,
) -> RunResult:
    """Run ``tracker`` in this process over every frame of the public view of ``dataset``
    under ``protocol`` (`mhbench.protocol`); write predictions.csv and run.json (which
    records the protocol and ``suite``). ``progress``: show a progress bar on a terminal's
    stderr. In this process the tracker shares mhbench's working folder, environment and
    memory; `run_tracker_isolated` gives it nothing but the view."""
    ds, out = _start(tracker, dataset, out_dir, protocol)
    with public_view(ds.root, protocol) as view:
        track = track_view(tracker, view, progress)
    return _finish(ds, out, tracker_label(tracker), track, protocol, suite)


RUN_FILES = ("predictions.csv", "run.json", TRACE_FILE)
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


def run_tracker_isolated(
    tracker: Tracker,
    dataset: str | Path,
    out_dir: str | Path,
    timeout_s: float,
    progress: bool = False,
    protocol: str = DEFAULT_PROTOCOL,
    suite: str | None = None,
) -> RunResult:
    """`run_tracker` in a child process allowed ``timeout_s`` seconds in all, which knows
    nothing but the public view (`mhbench.isolation`: no path into the dataset in its
    arguments, working folder or environment).

    ``tracker`` must pickle (a freshly built tracker does: it holds only its
    parameters). Raises `TrackerFailed` when the tracker raises, runs past the
    limit (the child is killed) or its process dies; nothing is left in
    ``out_dir`` from the failed run.
    """
    from mhbench.isolation import track_in_child

    ds, out = _start(tracker, dataset, out_dir, protocol)
    with public_view(ds.root, protocol) as view:
        track = track_in_child(tracker, view, ds.root, timeout_s, progress)
    return _finish(ds, out, tracker_label(tracker), track, protocol, suite)
