"""Score predictions against a dataset, and run-then-score a tracker (``mhbench eval``/``score``).

Results are frozen dataclasses, written as ``results.json`` per run and one
row per run in ``summary.csv``; `combined_summary` merges several runs as
TrackEval does (counts summed, scores recomputed).
"""

from __future__ import annotations

import contextlib
import json
import shlex
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np
import pandas as pd

from mhbench.dataset import Dataset, read_predictions
from mhbench.dataset.atomic import atomic_write_bytes
from mhbench.errors import MhbenchError, UserInputError
from mhbench.executor import Executor, LocalExecutor, Report
from mhbench.harness import RUN_FILES
from mhbench.jsonable import jsonable

if TYPE_CHECKING:
    from mhbench.harness import RunResult
    from mhbench.metrics import Metric

__all__ = [
    "RESULT_FILES",
    "EvalReport",
    "RunConfig",
    "RunOutcome",
    "Score",
    "check_output_folder",
    "check_threshold",
    "combined_summary",
    "evaluate_run",
    "evaluate_runs",
    "run_tracker_command",
    "score_predictions",
    "summary_row",
    "write_failure",
    "write_score",
    "write_summary",
]


@dataclass(frozen=True)
class Score:
    """Every metric of one (dataset, predictions) pair (see docs/metrics.md).

    ``results``: metric name -> its result, for each of ``metrics`` (in their order);
    ``score[CLEAR]`` gives a metric's result with its type (`mhbench.metrics.Metric`)."""

    dataset: str
    threshold_m: float
    space: str
    results: dict[str, object]
    metrics: tuple[Metric, ...] = field(default=(), repr=False, compare=False)

    def __getitem__[R](self, metric: Metric[R]) -> R:
        return cast(R, self.results[metric.name])

    def summary(self) -> dict[str, float]:
        """The headline numbers (one row of summary.csv, without runtime): each metric's
        fields, in order."""
        return {k: v for m in self.metrics for k, v in m.summary(self.results[m.name]).items()}

    def facts(self) -> dict[str, Any]:
        """Every field as JSON values: ``dataset``, ``threshold_m``, ``space`` and one
        object per metric, under its name (results.json)."""
        head = {"dataset": self.dataset, "threshold_m": self.threshold_m, "space": self.space}
        return jsonable({**head, **self.results})


def score_predictions(
    dataset: str | Path,
    predictions: str | Path | pd.DataFrame,
    threshold_m: float = 0.5,
    space: Literal["ground_plane", "3d"] = "ground_plane",
    visible_fraction: float = 0.5,
    min_cameras: int = 1,
    recovery_m: float | None = None,
    lost_window_s: float = 2.0,
    truth: str | Path | None = None,
    metrics: Sequence[Metric] | None = None,
) -> Score:
    """Score a predictions table (validated with row numbers first) against a dataset.

    ``visible_fraction``, ``min_cameras``: the occlusion-event definition;
    ``recovery_m`` (default ``threshold_m``), ``lost_window_s``: the light-change
    recovery (docs/metrics.md). ``truth``: the truth bundle of a sealed
    dataset (or a folder of bundles named after their datasets), checked to
    be bound to ``dataset`` (`mhbench.dataset.truth.open_truth`); None reads
    the ground truth of the (unsealed) dataset itself. Both give the same Score.
    ``metrics``: what to compute (default `mhbench.metrics.METRICS`, less those the
    dataset has no data for: an imported layout's occlusion and lighting). ``dataset`` may
    be a WILDTRACK or MultiviewX folder: it is converted into a temporary dataset
    (`mhbench.export.importer.dataset_folder`), and the Score names the folder given.
    """
    from mhbench.export.importer import dataset_folder

    check_threshold(threshold_m)
    with dataset_folder(dataset) as root:
        score = _score(
            root, predictions, threshold_m, space, visible_fraction, min_cameras, recovery_m,
            lost_window_s, truth, metrics,
        )  # fmt: skip
    return score if root == Path(dataset) else replace(score, dataset=str(dataset))


def _score(
    dataset: Path,
    predictions: str | Path | pd.DataFrame,
    threshold_m: float,
    space: Literal["ground_plane", "3d"],
    visible_fraction: float,
    min_cameras: int,
    recovery_m: float | None,
    lost_window_s: float,
    truth: str | Path | None,
    metrics: Sequence[Metric] | None,
) -> Score:
    """`score_predictions` on an mhbench dataset folder."""
    from mhbench.dataset.truth import open_truth
    from mhbench.export.importer import unavailable_metrics
    from mhbench.metrics import METRICS, ScoringInput, ScoringOptions, prepare_sequence

    ds = Dataset.open(dataset)
    source = open_truth(truth, ds)
    pred = predictions if isinstance(predictions, pd.DataFrame) else read_predictions(predictions)
    _check_frames(pred, predictions, source.n_frames)
    cols = ["frame", "target_id", "x", "y", "z"]
    gt = source.trajectories()[cols]
    pred = pred[cols]
    data = ScoringInput(
        prepare_sequence(gt, pred, source.n_frames, threshold_m, space),
        gt,
        pred,
        source.fps,
        ScoringOptions(
            visible_fraction,
            min_cameras=min_cameras,
            recovery_m=recovery_m,
            lost_window_s=lost_window_s,
        ),
        source.visibility,
        source.lighting,
        source.events,
    )
    if metrics is None:  # a layout folder has no visibility, lighting or events to score
        lacking = unavailable_metrics(ds)
        metrics = [m for m in METRICS if m.name not in lacking]
    chosen = tuple(metrics)
    results = {m.name: m.eval_sequence(data) for m in chosen}
    return Score(str(ds.root), threshold_m, space, results, chosen)


def check_threshold(threshold_m: float) -> None:
    """Refuse a matching distance that is not a finite number of metres above 0."""
    ok = isinstance(threshold_m, int | float) and not isinstance(threshold_m, bool)
    if not (ok and np.isfinite(threshold_m) and threshold_m > 0):
        raise UserInputError(
            f"threshold: expected a matching distance in metres above 0, got {threshold_m!r}"
        )


def _check_frames(pred: pd.DataFrame, source: str | Path | pd.DataFrame, n_frames: int) -> None:
    """Refuse rows whose frame is outside 0..n_frames-1, naming their lines in the file
    (the table as read is sorted by frame; the file's own order gives the lines)."""
    frames = pred["frame"].to_numpy()
    if not ((frames < 0) | (frames >= n_frames)).any():
        return
    if isinstance(source, pd.DataFrame):
        where, in_file, name = "predictions", frames, "row"
    else:  # valid already, so a plain read of one column cannot fail
        where, name = str(source), "line"
        column = pd.read_csv(source, usecols=["frame"], dtype={"frame": "int64"})["frame"]
        in_file = column.to_numpy()
    late = np.flatnonzero((in_file < 0) | (in_file >= n_frames))
    first = 2 if name == "line" else 0  # line 1 is the header
    shown = ", ".join(f"{name} {i + first} (frame {int(in_file[i])})" for i in late[:5])
    more = f" and {len(late) - 5} more" if len(late) > 5 else ""
    raise UserInputError(
        f"{where}: {len(late)} row(s) with frames outside the dataset's "
        f"0..{n_frames - 1}: {shown}{more}"
    )


def summary_row(
    name: str,
    score: Score,
    run: RunResult | None = None,
    protocol: str | None = None,
    suite: str | None = None,
) -> dict[str, Any]:
    """One row of summary.csv: the run's name, its protocol and suite (``run``'s when not
    given; None: not recorded, no suite), the headline numbers and, when the run was made
    here, frames per second and real-time factor of ``step`` (NaN otherwise)."""
    return {
        "run": name,
        "protocol": protocol if protocol is not None else (run.protocol if run else None),
        "suite": suite if suite is not None else (run.suite if run else None),
        **score.summary(),
        "fps": run.frames_per_second if run else float("nan"),
        "real_time_factor": run.real_time_factor if run else float("nan"),
    }


def combined_summary(scores: Sequence[Score]) -> dict[str, float]:
    """Several sequences as one, each metric that combines (`Metric.combinable`) as
    TrackEval combines: CLEAR, Identity and HOTA counts summed and scores recomputed; RMSE
    pooled over every matched frame."""
    metrics = [m for m in scores[0].metrics if m.combinable]
    return {
        k: v
        for m in metrics
        for k, v in m.combined_summary([s.results[m.name] for s in scores]).items()
    }


def write_score(
    score: Score,
    out_dir: str | Path,
    name: str,
    run: RunResult | None = None,
    protocol: str | None = None,
    suite: str | None = None,
) -> None:
    """``results.json`` (every field, with ``protocol`` and ``suite`` beside them) and
    ``summary.csv`` (headline numbers), atomically. ``protocol``, ``suite``: ``run``'s
    when not given; None in results.json when not known (predictions made elsewhere)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    row = summary_row(name, score, run, protocol, suite)
    facts = {**score.facts(), "protocol": row["protocol"], "suite": row["suite"]}
    blob = json.dumps(facts, indent=1, sort_keys=True, allow_nan=True) + "\n"
    atomic_write_bytes(out / "results.json", blob.encode())
    write_summary([row], out / "summary.csv")


def write_failure(
    out_dir: str | Path,
    tracker: str,
    dataset: str | Path,
    message: str,
    protocol: str | None = None,
    suite: str | None = None,
) -> None:
    """``failure.json``: the run of ``tracker`` on ``dataset`` under ``protocol`` (in
    ``suite``) failed with ``message``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    facts = {
        "tracker": tracker,
        "dataset": str(dataset),
        "protocol": protocol,
        "suite": suite,
        "status": "failed",
        "message": message,
    }
    atomic_write_bytes(out / "failure.json", (json.dumps(facts, indent=1) + "\n").encode())


def write_summary(rows: list[dict[str, Any]], path: str | Path) -> None:
    """Rows of headline numbers as a CSV, atomically."""
    table = pd.DataFrame(rows).to_csv(index=False, lineterminator="\n")
    atomic_write_bytes(Path(path), table.encode())


def check_output_folder(path: str | Path) -> None:
    """Refuse an output folder that is a file, or lies under one (its nearest existing
    ancestor must be a folder)."""
    p = Path(path)
    for here in (p, *p.parents):
        if here.exists() or here.is_symlink():
            if not here.is_dir():
                what = "is" if here == p else f"lies under {here}, which is"
                raise UserInputError(
                    f"{p}: the output folder {what} not a folder (a file or a broken link)"
                )
            return


def run_tracker_command(
    command: str,
    view: Path,
    out_dir: Path,
    timeout_s: float | None,
    dataset: str | Path | None = None,
) -> Path:
    """Run an out-of-process tracker on a public view (`mhbench.protocol.public_view`):
    ``command`` with ``{dataset}`` (the view's path) and ``{output}`` (the predictions.csv
    it must write, in a fresh temporary folder that is also its working folder) filled in,
    within ``timeout_s`` seconds (None: no limit), in the environment of
    `mhbench.protocol.tracker_environment` (no variable naming ``dataset``, the folder the
    view was made from). Copies the predictions to ``out_dir/predictions.csv`` and
    returns that path."""
    import tempfile

    from mhbench.protocol import tracker_environment

    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="mhbench-work-") as work:
        output = Path(work) / "predictions.csv"
        argv = [part.format(dataset=str(view), output=str(output)) for part in shlex.split(command)]
        env = tracker_environment(dataset if dataset is not None else view, work)
        try:
            proc = subprocess.run(
                argv,
                capture_output=True,
                text=True,
                timeout=timeout_s,
                check=False,
                cwd=work,
                env=env,
            )
        except subprocess.TimeoutExpired:
            raise MhbenchError(
                f"tracker command timed out after {timeout_s:g} s: {command}"
            ) from None
        except OSError as exc:
            raise MhbenchError(f"tracker command could not start ({exc}): {command}") from None
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
            raise MhbenchError(
                f"tracker command exited with status {proc.returncode}: {command}\n"
                + "\n".join(tail)
            )
        if not output.is_file():
            raise MhbenchError(f"tracker command wrote nothing at {{output}}: {command}")
        atomic_write_bytes(out_dir / "predictions.csv", output.read_bytes())
    return out_dir / "predictions.csv"


RESULT_FILES = (*RUN_FILES, "results.json", "summary.csv", "failure.json")
"""What `evaluate_run` writes into a run folder (and removes first): the harness's run
files, then `write_score`'s and `write_failure`'s."""


@dataclass(frozen=True)
class RunOutcome:
    """One tracker run on one dataset, scored, or why it failed.

    ``name``: the dataset folder's name, ``dataset``: its path; ``run``: the harness's
    facts (None for a ``--tracker-cmd`` and for most failures); ``row``: the run's
    summary.csv row (``run``, ``status``, ``protocol``, ``suite``, then the headline
    numbers, or ``error``).
    """

    name: str
    dataset: Path
    status: Literal["ok", "failed"]
    score: Score | None
    run: RunResult | None
    error: str | None
    row: dict[str, Any]


@dataclass(frozen=True)
class RunConfig:
    """One tracker configuration and how its runs are made and scored (what `evaluate_run`
    and `evaluate_runs` take; checked when made, `UserInputError` otherwise).

    Exactly one of ``tracker`` (a registered name, built with ``params``) and
    ``tracker_cmd`` (``'CMD {dataset} {output}'``). ``protocol``: what the tracker sees.
    ``timeout_s``: seconds allowed to the tracker per dataset (a registered one then runs
    in a child process); 0 or None: no limit, and a registered tracker runs in this
    process. ``threshold_m``: matching distance, metres. ``suite``: the suite the runs
    belong to (recorded; None for a plain eval). ``truth``: a sealed dataset's truth
    bundle, or a folder of bundles named after the datasets (`score_predictions`).
    """

    tracker: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    tracker_cmd: str | None = None
    protocol: str = "initial"
    timeout_s: float | None = 3600.0
    threshold_m: float = 0.5
    suite: str | None = None
    truth: str | Path | None = None

    def __post_init__(self) -> None:
        if (self.tracker is None) == (self.tracker_cmd is None):
            raise UserInputError("give exactly one of a tracker name and a tracker command")
        if self.timeout_s is not None and self.timeout_s < 0:
            raise UserInputError(f"timeout must be >= 0 seconds, got {self.timeout_s:g}")
        check_threshold(self.threshold_m)


def evaluate_run(
    dataset: str | Path, out_dir: str | Path, config: RunConfig, *, progress: bool = True
) -> RunOutcome:
    """Run ``config``'s tracker on ``dataset``'s public view under its protocol and score
    it, into the run folder ``out_dir`` (predictions.csv, run.json, results.json,
    summary.csv; or failure.json), first removing what an earlier run left there
    (`RESULT_FILES`). ``progress``: the harness's progress bar on a terminal's stderr.

    A failing run (tracker, command or scoring) is returned with ``status`` ``"failed"``,
    not raised; an output folder that cannot be one raises `UserInputError`.
    """
    from mhbench.export.importer import dataset_folder

    dataset, out = Path(dataset), Path(out_dir)
    protocol, suite = config.protocol, config.suite
    _clear_run_folder(out)
    run = None
    try:
        with dataset_folder(dataset) as root:
            run, predictions = _run(root, out, config, progress)
            score = score_predictions(root, predictions, config.threshold_m, truth=config.truth)
        if root != dataset:  # a layout folder, converted into a temporary dataset
            run, score = _relabel(run, score, dataset, out)
    except MhbenchError as exc:
        name = config.tracker or config.tracker_cmd or ""
        write_failure(out, name, dataset, str(exc), protocol, suite)
        row = {"run": dataset.name, "status": "failed", "protocol": protocol, "suite": suite}
        failed = {**row, "error": str(exc)}
        return RunOutcome(dataset.name, dataset, "failed", None, run, str(exc), failed)
    write_score(score, out, config.tracker or "tracker-cmd", run, protocol, suite)
    row = {
        "run": dataset.name,
        "status": "ok",
        **summary_row(dataset.name, score, run, protocol, suite),
    }
    return RunOutcome(dataset.name, dataset, "ok", score, run, None, row)


def _relabel(
    run: RunResult | None, score: Score, dataset: Path, out: Path
) -> tuple[RunResult | None, Score]:
    """The run and score of a converted layout folder, naming the folder instead of the
    temporary dataset they were made on (in run.json too)."""
    if run is not None:
        run = replace(run, dataset=str(dataset))
        facts = json.loads((out / "run.json").read_text(encoding="utf-8"))
        facts["dataset"] = str(dataset)
        atomic_write_bytes(out / "run.json", (json.dumps(facts, indent=1) + "\n").encode())
    return run, replace(score, dataset=str(dataset))


def _run(
    dataset: Path, out: Path, config: RunConfig, progress: bool
) -> tuple[RunResult | None, Path]:
    """`evaluate_run`'s tracker run on an mhbench dataset folder: the harness's facts (None
    for a command) and the predictions file."""
    from mhbench.dataset.truth import open_truth
    from mhbench.protocol import check_protocol, public_view

    protocol, suite = config.protocol, config.suite
    run = None
    # a damaged dataset before an hour of tracking
    open_truth(config.truth, Dataset.open(dataset))
    if config.tracker is not None:
        from mhbench import harness
        from mhbench.registry import load_tracker

        instance = load_tracker(config.tracker, **config.params)
        limit = config.timeout_s
        if limit:
            run = harness.run_tracker_isolated(
                instance, dataset, out, limit, progress=progress, protocol=protocol, suite=suite
            )
        else:
            run = harness.run_tracker(
                instance, dataset, out, progress=progress, protocol=protocol, suite=suite
            )
        predictions = out / "predictions.csv"
    else:
        assert config.tracker_cmd is not None  # exactly one of the two (RunConfig)
        check_protocol(protocol, None, "tracker-cmd")
        with public_view(dataset, protocol) as view:
            predictions = run_tracker_command(
                config.tracker_cmd, view, out, config.timeout_s or None, dataset=dataset
            )
    return run, predictions


@dataclass(frozen=True)
class EvalReport:
    """Runs of one tracker configuration (``config``) over several datasets (what
    `evaluate_runs` did).

    ``outcomes``: one per dataset, in order; ``combined``: the summary.csv row of the
    scored runs as one sequence (`combined_summary`; None with fewer than two);
    ``seconds``: wall time spent running and scoring (not producing the datasets);
    ``summary``, ``report``: the ``summary.csv`` and report ``index.html`` written (None:
    not written)."""

    output: Path
    config: RunConfig
    outcomes: tuple[RunOutcome, ...]
    combined: dict[str, Any] | None
    seconds: float
    summary: Path | None
    report: Path | None

    @property
    def failed(self) -> tuple[RunOutcome, ...]:
        """The runs that failed, in order."""
        return tuple(o for o in self.outcomes if o.status != "ok")


@dataclass(frozen=True)
class _RunTask:
    """One `evaluate_run` as an executor's task (`evaluate_runs`): ``dataset`` and ``out``
    as the driver names them; a remote task runs in the driver's folder ``cwd`` (which a
    shared file system gives every node), so relative paths and commands mean the same."""

    index: int
    dataset: Path
    out: Path
    config: RunConfig
    cwd: Path
    remote: bool
    progress: bool


@dataclass(frozen=True)
class _RunDone:
    """A `_RunTask`'s outcome, its seconds, and (remote) its run folder's files by path."""

    outcome: RunOutcome
    seconds: float
    files: dict[str, bytes]


def _run_task(task: _RunTask, report: Report) -> _RunDone:
    """`evaluate_run` of ``task``: into its run folder when local; when remote, into a
    temporary folder of the node whose files come back to the driver (Ray's object store)."""
    t0 = time.perf_counter()
    if not task.remote:
        outcome = evaluate_run(task.dataset, task.out, task.config, progress=task.progress)
        return _RunDone(outcome, time.perf_counter() - t0, {})
    with (
        tempfile.TemporaryDirectory(prefix="mhbench-eval-") as tmp,
        contextlib.chdir(task.cwd),
    ):
        outcome = evaluate_run(task.dataset, Path(tmp), task.config, progress=False)
        files = {
            p.relative_to(tmp).as_posix(): p.read_bytes()
            for p in sorted(Path(tmp).rglob("*"))
            if p.is_file()
        }
    return _RunDone(outcome, time.perf_counter() - t0, files)


def _clear_run_folder(out: Path) -> None:
    """Refuse ``out`` where it cannot be a run folder; remove what an earlier run left."""
    check_output_folder(out)
    for stale in RESULT_FILES:
        (out / stale).unlink(missing_ok=True)


def _write_run_folder(out: Path, files: dict[str, bytes]) -> None:
    """A remote run's files, written by the driver into ``out`` (each atomically), in
    place of what an earlier run left there."""
    _clear_run_folder(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, blob in files.items():
        atomic_write_bytes(out / name, blob)


def evaluate_runs(
    datasets: Iterable[str | Path],
    output: str | Path,
    config: RunConfig,
    *,
    executor: Executor | None = None,
    summary: bool = True,
    report: bool = True,
    progress: bool = True,
    on_run: Callable[[RunOutcome], None] | None = None,
) -> EvalReport:
    """`evaluate_run` of ``config`` on each of ``datasets``, into ``output/<dataset name>/``
    (what ``mhbench eval`` and `mhbench.suite.run_suite` do), then ``output/summary.csv``
    (a row per run and, with two or more scored, their combination) when ``summary``,
    and the HTML report in ``output/report/`` when ``report`` and a run was scored.

    The runs are ``executor``'s tasks (default: one at a time in this process, with the
    harness's progress bar when ``progress``); a remote executor's runs come back as
    files the driver writes, so a run folder holds what a local run writes (its clock's
    fields aside, which differ between any two runs).
    ``datasets`` is read one at a time as the runs go, so a caller may produce each
    dataset just before its run; ``on_run`` is called with each outcome as it comes (the
    caller's display; in the order runs finish). A failed run is in the report
    (``failed``), not raised.
    """
    output = Path(output)
    runner = executor if executor is not None else LocalExecutor(1)
    alone = isinstance(runner, LocalExecutor) and runner.workers == 1

    def tasks() -> Iterator[_RunTask]:
        for i, ds in enumerate(datasets):
            out = output / Path(ds).name
            check_output_folder(out)  # before the run, wherever it goes
            yield _RunTask(i, Path(ds), out, config, Path.cwd(), runner.remote, progress and alone)

    done: dict[int, RunOutcome] = {}
    seconds = 0.0
    for finished in runner.map(_run_task, tasks()):
        if finished.error is not None:  # not a failed run: the output folder cannot be one
            raise finished.error
        assert finished.value is not None
        result, task = finished.value, finished.task
        if task.remote:
            _write_run_folder(task.out, result.files)
        seconds += result.seconds
        done[task.index] = result.outcome
        if on_run is not None:
            on_run(result.outcome)
    outcomes = [done[i] for i in sorted(done)]
    scores = [o.score for o in outcomes if o.score is not None]
    combined = None
    if len(scores) > 1:
        head = {"run": "combined", "status": "ok", "protocol": config.protocol}
        combined = {**head, "suite": config.suite, **combined_summary(scores)}
    rows = [o.row for o in outcomes] + ([combined] if combined else [])
    summary_csv = output / "summary.csv" if summary and rows else None
    if summary_csv is not None:
        write_summary(rows, summary_csv)
    site = None
    if report and scores:
        from mhbench.reports import write_run_report

        site = write_run_report(output)
    return EvalReport(output, config, tuple(outcomes), combined, seconds, summary_csv, site)
