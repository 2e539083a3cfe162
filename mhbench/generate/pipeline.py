"""``mhbench generate``: scenario -> render shards in Blender workers -> dataset folder.

Work happens in ``<out>/.<name>.generating/``: ``dataset/`` (the dataset
being filled), ``raw/<shard>/`` (worker outputs), ``jobs/``, ``logs/``,
``progress.json`` and ``scenario.sha256``. When every shard is done the
ground-truth tables, the calibration and the manifest are written and
``dataset/`` is renamed to ``<out>/<name>``. A run that stops leaves the
work folder; ``--resume`` skips the shards whose files still match their
checksums (and only for the very same scenario); a run without it starts
clean.

Faults: a run holds ``<out>/.<name>.lock`` (an ``flock``, released by the
kernel when the process dies), so a second run into the same dataset refuses
at once. A killed run leaves its work folder, which ``--resume`` finishes
(files being written are temporaries, removed first). A full disk ends with
one :class:`~mhbench.dataset.atomic.NoSpaceError` naming the file, nothing
published, and the work folder kept for ``--resume``.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from mhbench.blender_scenes.job_types import SceneJob
from mhbench.camera import BlenderCameraParams, Camera, from_blender
from mhbench.dataset import DatasetWriter, ShardStatus, verify_dataset
from mhbench.dataset.atomic import (
    LockedError,
    NoSpaceError,
    atomic_write_bytes,
    exclusive_lock,
    fault_point,
    no_space_error,
    recover_set_aside,
    remove_temporaries,
)
from mhbench.dataset.writer import StagedFiles
from mhbench.errors import MhbenchError, UserInputError
from mhbench.executor import Finished, make_executor
from mhbench.generate.cameras import RenderCamera, render_camera
from mhbench.generate.convert import Converter, load_part_geometry
from mhbench.generate.ground_truth import (
    FrameState,
    events_table,
    frame_conditions,
    lighting_condition,
    trajectories_table,
)
from mhbench.generate.job import (
    Shard,
    light_factors,
    light_level,
    nominal_energy,
    resolved,
    scene_job,
    shard_job,
)
from mhbench.generate.lighting_calibration import (
    CALIBRATION_SCALE,
    WEIGHTS_FILE,
    clipped_fractions,
    measured_weights,
    needs_calibration,
    per_camera_levels,
    schedules_differ,
    weights_json,
)
from mhbench.generate.passes import Warp
from mhbench.generate.progress import Progress
from mhbench.generate.provenance import collect_provenance
from mhbench.generate.shards import plan_shards
from mhbench.generate.workers import ShardTask, WorkerCommand, WorkerFailed, render_shard
from mhbench.motion import frame_times, plan_tracks
from mhbench.scenario import LoadedScenario, Scenario, scenario_to_yaml

__all__ = ["PRESETS", "GenerateOptions", "GenerateResult", "generate", "planned_scenario"]

PRESETS: dict[str, dict[str, Any]] = {
    "quick": {"resolution_scale": 0.5, "samples": 4, "max_bounces": 0, "denoise": False},
    "paper": {"resolution_scale": 1.0, "samples": 16, "max_bounces": 2, "denoise": False},
}
"""Render presets: ``quick`` (half resolution, direct light; about 0.38 s per 320x240
image here) and ``paper`` (full resolution, two bounces)."""


@dataclass(frozen=True)
class GenerateOptions:
    """How to run a generation (none of this changes the dataset's bytes except
    ``preset``, ``engine`` and ``cameras``, which change the scenario itself)."""

    workers: int = 1
    frames: tuple[int, int] | None = None
    cameras: tuple[str, ...] | None = None
    engine: Literal["cycles", "workbench"] | None = None
    preset: Literal["quick", "paper"] | None = None
    resume: bool = False
    overwrite: bool = False
    blender: Path | None = None
    device: Literal["cpu", "gpu"] | None = None
    """What renders Cycles (None: the scenario's ``render.device``); not in the scenario."""
    executor: str = "local"
    """Where shards render (`mhbench.executor.make_executor`): ``local`` (``workers``
    processes) or ``ray`` (the cluster at ``address``; a local one when None)."""
    address: str | None = None


@dataclass(frozen=True)
class GenerateResult:
    """Where the dataset is, or how much is left when only some frames were asked for."""

    path: Path
    complete: bool
    shards_done: int
    shards_total: int
    seconds: float
    shards_kept: int = 0
    """Shards an interrupted run had finished whose files still matched (``--resume``)."""
    host_timings: dict[str, float] = field(default_factory=dict)
    """Seconds summed over images: host ``read_exr_s``, ``write_image_s``, ``ground_truth_s``;
    worker ``build_s``, ``state_s``, ``render_s``; and ``images`` rendered."""


def _apply_options(s: Scenario, opts: GenerateOptions) -> Scenario:
    render = s.render.model_dump()
    if opts.preset is not None:
        render.update(PRESETS[opts.preset])
    if opts.engine is not None:
        render["engine"] = opts.engine
    update: dict[str, Any] = {"render": type(s.render).model_validate(render)}
    if opts.cameras is not None:
        names = [c.name or "" for c in s.cameras]
        unknown = [c for c in opts.cameras if c not in names]
        if unknown:
            raise UserInputError(
                f"--cameras: no camera named {', '.join(unknown)} in {s.name}; it has {', '.join(names)}"
            )
        update["cameras"] = [c for c in s.cameras if c.name in opts.cameras]
    return s.model_copy(update=update)


def planned_scenario(loaded: LoadedScenario, opts: GenerateOptions) -> Scenario:
    """The scenario ``generate`` renders for ``opts`` (preset, engine and cameras applied);
    its ``content_hash()`` is the ``scenario_hash`` of the dataset it makes."""
    return _apply_options(loaded.scenario, opts)


def _plates(s: Scenario, times: np.ndarray) -> list[tuple[str, int]]:
    """One empty-scene plate per lighting condition, at the first frame that has it."""
    level = light_level(s, light_factors(s, times))
    plates: dict[str, int] = {}
    for f, value in enumerate(level):
        plates.setdefault(lighting_condition(float(value), s.outputs.lighting_thresholds), f)
    return sorted(plates.items(), key=lambda kv: kv[1])


def _read_back(raw: Path, rcs: dict[str, RenderCamera]) -> dict[str, Camera]:
    """Dataset cameras from what Blender holds (K, R, t), with the scenario's distortion."""
    out = {}
    for spec in json.loads((raw / "cameras.json").read_text(encoding="utf-8")):
        rc = rcs[spec["name"]]
        params = BlenderCameraParams(**{k: v for k, v in spec.items() if k != "name"})
        pin = from_blender(params, name=spec["name"])
        K = pin.K.copy()
        K[0, 2] += rc.camera.cx - rc.pinhole.cx
        K[1, 2] += rc.camera.cy - rc.pinhole.cy
        cam = Camera(
            K=K,
            dist=rc.camera.dist,
            R=pin.R,
            t=pin.t,
            width=rc.camera.width,
            height=rc.camera.height,
            name=spec["name"],
        )
        _check_close(cam, rc.camera)
        out[spec["name"]] = cam
    return out


def _check_close(got: Camera, want: Camera) -> None:
    """Blender must hold the camera we asked for (float32 rounding aside)."""
    if not (
        np.allclose(got.K, want.K, atol=1e-3)
        and np.allclose(got.R, want.R, atol=1e-5)
        and np.allclose(got.t, want.t, atol=1e-5)
    ):
        raise MhbenchError(
            f"camera {want.name}: Blender holds a different camera than requested "
            f"(K {got.K.tolist()} vs {want.K.tolist()}); this is a bug in the Blender conversion"
        )


@dataclass
class _Outputs:
    """What one shard's converted images gave: visibility rows, mean brightness rows and
    the dataset files written."""

    rows: list[dict] = field(default_factory=list)
    means: list[dict] = field(default_factory=list)
    files: list[str] = field(default_factory=list)


@dataclass
class _Run:
    """State shared by the shards of one generation (the driver's side)."""

    scenario: Scenario
    work: Path
    writer: DatasetWriter
    progress: Progress
    command: WorkerCommand
    scene: SceneJob
    rcs: dict[str, RenderCamera]
    warps: dict[str, Warp]
    threads: int
    advance: Callable[[int], None]
    converted: Converter | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)
    outputs: dict[str, _Outputs] = field(default_factory=dict)
    shards: dict[str, Shard] = field(default_factory=dict)
    task_timings: dict[str, float] = field(default_factory=dict)
    """Conversion seconds of the shards converted where they rendered (remote tasks)."""

    def converter(self, raw: Path) -> Converter:
        """The converter, made from the first worker's read-back cameras and part geometry."""
        with self.lock:
            if self.converted is None:
                self.converted = Converter(
                    self.scenario,
                    _read_back(raw, self.rcs),
                    self.warps,
                    self.writer,
                    load_part_geometry(raw / "parts.npz", self.scenario),
                    camera_order=list(self.rcs),
                )
            return self.converted

    def task(self, shard: Shard) -> ShardTask:
        """The render task of ``shard`` (its job JSON built here, on the driver; absolute
        paths, since a task may run in another folder or on another machine)."""
        work = self.work.absolute()
        raw = work / "raw" / shard.id
        self.shards[shard.id] = shard
        self.outputs[shard.id] = _Outputs()
        job = shard_job(self.scene, shard, raw, self.threads)
        return ShardTask(
            shard.id,
            self.command,
            work / "jobs" / f"{shard.id}.json",
            json.dumps(job).encode("utf-8"),
            raw,
            work / "logs" / f"{shard.id}.log",
        )

    def converting_task(self, shard: Shard) -> ConvertingTask:
        """The task of ``shard`` for a remote executor: its render, then its conversion on
        the node that rendered it (`render_and_convert`)."""
        return ConvertingTask(
            self.task(shard), shard, self.scenario, self.rcs, self.writer.staging.absolute()
        )

    def on_image(self, task: ShardTask, frame: str, camera: str) -> None:
        """Convert one image a worker reported (on the driver, while the shard renders:
        where the executor streams its reports)."""
        if frame in ("plate", "calib") or camera == "skipped":
            return
        _convert_image(self.converter(task.raw), task, self.outputs[task.shard], int(frame), camera)
        self.advance(1)

    def settle(self, done: Finished[Any, Any]) -> None:
        """Convert and record a shard whose render finished, or clean up after one that failed.

        When it fails, its raw files are removed, so that a resume renders it all again:
        on a full disk Blender reports a failed image write, goes on, and the worker
        renames the truncated image into place (a resume would skip it for good).
        """
        task = _render_of(done.task)
        try:
            if done.error is not None:
                raise done.error
            if isinstance(done.value, ConvertedShard):
                self._record(task, done.value)
            else:
                self._finish(task)
        except Exception as exc:
            shutil.rmtree(task.raw, ignore_errors=True)
            failed = _worker_write_failure(task.log, task.raw)
            if isinstance(failed, NoSpaceError) and not isinstance(exc, NoSpaceError):
                raise failed from exc
            raise

    def _finish(self, task: ShardTask) -> None:
        failed = _worker_write_failure(task.log, task.raw)
        if failed is not None:
            raise failed
        shard, out = self.shards[task.shard], self.outputs[task.shard]
        _check_images_there(task, shard, out.files)
        self.advance(_convert_rest(self.converter(task.raw), task, shard, out))
        _write_rows(self.work / "rows" / f"{shard.id}.json", out.rows, out.means)
        self.progress.mark_done(shard.id, self.writer.staging, out.files)

    def _record(self, task: ShardTask, done: ConvertedShard) -> None:
        """Record a shard converted where it rendered (its files are in the staging folder,
        which the driver must see)."""
        shard, out = self.shards[task.shard], done.outputs
        missing = [f for f in out.files if not (self.writer.staging / f).is_file()]
        if missing:
            raise MhbenchError(
                f"shard {shard.id}: its task converted it but {len(missing)} of its files "
                f"(first {missing[0]}) are not in {self.writer.staging}; {_SHARED}"
            )
        self.outputs[task.shard] = out
        for key, seconds in done.timings.items():  # settled on the driver's one thread
            self.task_timings[key] = self.task_timings.get(key, 0.0) + seconds
        self.advance(done.images)
        _write_rows(self.work / "rows" / f"{shard.id}.json", out.rows, out.means)
        self.progress.mark_done(shard.id, self.writer.staging, out.files)


_SHARED = (
    "every node must write into the work folder the driver reads "
    "(one shared file system, mounted at the same path)"
)


@dataclass(frozen=True)
class ConvertingTask:
    """A shard's render and its conversion, both where the task runs (a remote executor's
    task, `render_and_convert`): the driver then only records the shard's rows and files."""

    render: ShardTask
    shard: Shard
    scenario: Scenario
    rcs: dict[str, RenderCamera]
    staging: Path

    @property
    def log(self) -> Path:
        """The shard's Blender log (`ShardTask.log`: where a retry keeps a dead try's)."""
        return self.render.log


def _render_of(task: ShardTask | ConvertingTask) -> ShardTask:
    """The render part of an executor's task (all of a local one)."""
    return task.render if isinstance(task, ConvertingTask) else task


@dataclass(frozen=True)
class ConvertedShard:
    """What `render_and_convert` gives back: the shard's rows and files, the images it
    converted and the seconds per conversion step (`Converter.timings`)."""

    outputs: _Outputs
    images: int
    timings: dict[str, float]


def render_and_convert(task: ConvertingTask, report: Callable[[str, str], None]) -> ConvertedShard:
    """Render a shard and convert its images into the staging folder, on the node that
    runs the task (an `mhbench.executor.Executor` task function): each image as its worker
    reports it, as the local driver does, with the same `Converter`, so the bytes are the
    same, and the driver's CPU no longer bounds a cluster (docs/scaling.md). ``report`` is
    not called (the executor cannot stream)."""
    render, raw = task.render, task.render.raw
    out = _Outputs()
    made: list[Converter] = []

    def converter() -> Converter:  # the worker writes the cameras before its first image
        if not made:
            made.append(
                Converter(
                    task.scenario,
                    _read_back(raw, task.rcs),
                    {name: Warp.for_camera(rc) for name, rc in task.rcs.items()},
                    StagedFiles(task.staging),
                    load_part_geometry(raw / "parts.npz", task.scenario),
                    camera_order=list(task.rcs),
                )
            )
        return made[0]

    def on_image(frame: str, camera: str) -> None:
        if frame not in ("plate", "calib") and camera != "skipped":
            _convert_image(converter(), render, out, int(frame), camera)

    render_shard(render, on_image)
    failed = _worker_write_failure(render.log, raw)
    if failed is not None:
        raise failed
    _check_images_there(render, task.shard, out.files)
    _convert_rest(converter(), render, task.shard, out)
    return ConvertedShard(out, len(out.means), dict(converter().timings))


def _convert_image(conv: Converter, task: ShardTask, out: _Outputs, f: int, camera: str) -> None:
    """Convert frame ``f`` of ``camera`` into the dataset, recording it in ``out``; removes
    its raw images."""
    exr = task.raw / camera / f"{f:06d}.exr"
    vis, mean, written = conv.frame(exr, task.raw / "state" / f"{f:06d}.json", camera, f)
    out.rows.extend(vis)
    out.means.append(mean)
    out.files.extend(written)
    exr.unlink()
    exr.with_name(f"{exr.stem}.ids.exr").unlink(missing_ok=True)


def _convert_rest(conv: Converter, task: ShardTask, shard: Shard, out: _Outputs) -> int:
    """Convert the images of ``shard`` not in ``out`` yet (rendered by an earlier run, or
    by an executor that does not stream), then its plates; returns the images converted.
    The caller has checked they are there (`_check_images_there`)."""
    images, converted = 0, set(out.files)
    for cam in shard.cameras:
        for f in range(shard.start, shard.stop):
            if f"frames/{cam}/{f:06d}.png" not in converted:
                _convert_image(conv, task, out, f, cam)
                images += 1
    for cam in shard.cameras:
        for name, _frame in shard.plates:
            conv.plate(task.raw / "plates" / cam / f"{name}.exr", cam, name)
            out.files.append(f"background/{cam}/{name}.png")
    return images


def _check_images_there(task: ShardTask, shard: Shard, converted: list[str]) -> None:
    """Raise where a shard's worker finished but images of it are neither converted nor in
    its raw folder: on a cluster, a node that does not share the driver's work folder
    wrote them elsewhere."""
    done = set(converted)
    missing = [
        f"{cam}/{f:06d}"
        for cam in shard.cameras
        for f in range(shard.start, shard.stop)
        if f"frames/{cam}/{f:06d}.png" not in done
        and not (task.raw / cam / f"{f:06d}.exr").exists()
    ]
    if missing:
        raise MhbenchError(
            f"shard {shard.id}: its worker finished but {len(missing)} of its images "
            f"(first {missing[0]}) are not in {task.raw}; {_SHARED}"
        )


def _write_rows(path: Path, visibility: list[dict], means: list[dict]) -> None:
    blob = json.dumps({"visibility": visibility, "mean_v": means}, allow_nan=True)
    atomic_write_bytes(path, blob.encode("utf-8"))


def _states(work: Path, n_frames: int) -> list[FrameState]:
    found: dict[int, FrameState] = {}
    for p in sorted((work / "raw").glob("*/state/*.json")):
        f = int(p.stem)
        if f not in found:
            found[f] = FrameState.from_json(json.loads(p.read_text(encoding="utf-8")))
    missing = [f for f in range(n_frames) if f not in found]
    if missing:
        raise MhbenchError(f"internal: no scene state for frames {missing[:5]}...")
    return [found[f] for f in range(n_frames)]


def _finalize(run: _Run, shards: list[Shard], n_frames: int, blender_version: str | None) -> Path:
    s = run.scenario
    conv = run.converter(run.work / "raw" / shards[0].id)
    states = _states(run.work, n_frames)
    trajectories = trajectories_table(states, s)
    vis_rows: list[dict] = []
    mean_rows: list[dict] = []
    for shard in shards:
        data = json.loads((run.work / "rows" / f"{shard.id}.json").read_text(encoding="utf-8"))
        vis_rows += data["visibility"]
        mean_rows += data["mean_v"]
    visibility = pd.DataFrame(vis_rows)
    # The same factors as planned, from the energies Blender actually held.
    read_back = np.array(
        [
            [
                st.lights[resolved(lt.name)] / nominal_energy(lt) if nominal_energy(lt) > 0 else 0.0
                for st in states
            ]
            for lt in s.lights
        ]
    ).reshape(len(s.lights), len(states))
    cameras = list(run.rcs)
    calibrated = shards[0].calibration_scale is not None
    weights = (
        measured_weights(run.work / "raw" / shards[0].id, len(s.lights), cameras)
        if calibrated
        else None
    )
    # (frames, cameras); the weights only matter where the schedules differ.
    levels = per_camera_levels(
        s, read_back, len(cameras), weights if schedules_differ(read_back) else None
    )
    clipped = (
        clipped_fractions(run.work / "raw" / shards[0].id, cameras, read_back)
        if calibrated
        else np.full(levels.shape, np.nan)
    )
    thresholds = s.outputs.lighting_thresholds
    labels = np.array(
        [
            [
                lighting_condition(float(v), thresholds, None if np.isnan(k) else float(k))
                for v, k in zip(level_row, clip_row, strict=True)
            ]
            for level_row, clip_row in zip(levels, clipped, strict=True)
        ]
    )
    column = {name: c for c, name in enumerate(cameras)}
    lighting = pd.DataFrame(
        [
            {
                **m,
                "condition": str(labels[m["frame"], column[m["camera"]]]),
                "light_level": float(levels[m["frame"], column[m["camera"]]]),
                "clipped": float(clipped[m["frame"], column[m["camera"]]]),
            }
            for m in mean_rows
        ]
    )
    conditions = frame_conditions(labels)
    inside: dict[int, np.ndarray] = {}
    for h in s.humans:
        flags = np.zeros(n_frames, dtype=bool)
        t = trajectories[trajectories["target_id"] == h.id] if len(trajectories) else trajectories
        if len(t):
            flags[t["frame"].to_numpy()] = s.tracking_area.contains(t[["x", "y"]].to_numpy())
        inside[h.id] = flags
    events = events_table(visibility, conditions, inside, n_frames)
    w = run.writer
    if weights is not None:
        w.write_extra(WEIGHTS_FILE, weights_json(s, cameras, weights))
    if s.outputs.lighting_train_per_class:
        table = lighting_training_set(lighting, s.outputs.lighting_train_per_class, s.seed)
        w.write_extra("lighting_train.csv", table.to_csv(index=False, lineterminator="\n").encode())
    w.write_scenario_yaml(scenario_to_yaml(s))
    w.write_calibration([conv.cameras[name] for name in run.rcs])
    if s.outputs.trajectories:
        w.write_table("trajectories", trajectories)
    w.write_table("visibility", visibility)
    w.write_table("lighting", lighting)
    w.write_table("events", events)
    status = [
        ShardStatus(
            id=sh.id, cameras=sh.cameras, start_frame=sh.start, stop_frame=sh.stop, status="done"
        )
        for sh in shards
    ]
    path = w.finalize(
        seed=s.seed,
        fps=s.fps,
        n_frames=n_frames,
        blender_version=blender_version,
        scenario_hash=s.content_hash(),
        shards=status,
        initial_plate=next((name for name, frame in shards[0].plates if frame == 0), None),
        provenance=collect_provenance(run.work / "logs", s.render),
    )
    _remove_work(run.work)
    return path


def _remove_work(work: Path) -> None:
    """Remove a work folder whose dataset is published (one entry at a time: a test may
    stop the process between two, see `fault_point`)."""
    for child in sorted(work.iterdir()) if work.is_dir() else ():
        fault_point("cleanup", child)
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child, ignore_errors=True)
        else:
            child.unlink(missing_ok=True)
    shutil.rmtree(work, ignore_errors=True)


def _disk_full(exc: NoSpaceError, final: Path, work: Path) -> NoSpaceError:
    return NoSpaceError(
        exc.path,
        f"{exc}\nNothing was published at {final}; what was finished is kept in {work}. "
        "Free some space on that disk, then run the same command with --resume to finish.",
    )


_WRITE_FAILED = re.compile(
    r'Failed to write [^"\n]*"(?P<blender>[^"\n]+)"\. (?P<why>[^\n]+?)\.?$'  # Blender's image save
    rf"|\[Errno (?:{errno.ENOSPC}|{errno.EDQUOT})\] (?P<oserror>[^:\n]+): '(?P<python>[^'\n]+)'",
    re.MULTILINE,
)
_NO_SPACE_WORDS = (os.strerror(errno.ENOSPC), os.strerror(errno.EDQUOT))


def _worker_write_failure(log: Path, raw: Path) -> MhbenchError | None:
    """The first file a worker's log says it could not write (a :class:`NoSpaceError` when
    the disk was full), or None. Blender logs a failed image save and goes on."""
    try:
        text = log.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    found = _WRITE_FAILED.search(text)
    if found is None:
        if any(words in text for words in _NO_SPACE_WORDS):
            return NoSpaceError(raw)
        return None
    path = Path(found["blender"] or found["python"])
    partial = re.fullmatch(r"\.(.+)\.partial(\.[^.]+)?", path.name)  # the worker's temporaries
    if partial is not None:
        path = path.with_name(partial[1])
    why = found["why"] or found["oserror"]
    if any(words in why for words in _NO_SPACE_WORDS):
        return NoSpaceError(path)
    return MhbenchError(f"the Blender worker could not write {path} ({why}); see {log}")


def worker_timings(logs: Path) -> dict[str, float]:
    """Worker seconds summed over its ``MHBENCH-TIME`` lines: ``build_s``, ``state_s``,
    ``render_s``, and ``images`` rendered, read from the shard logs in ``logs``."""
    out = {"build_s": 0.0, "state_s": 0.0, "render_s": 0.0, "images": 0.0}
    for p in sorted(logs.glob("*.log")):
        for line in p.read_text(encoding="utf-8", errors="replace").splitlines():
            if not line.startswith("MHBENCH-TIME "):
                continue
            fields = line.split()
            kind = fields[1]
            if kind == "build":
                out["build_s"] += float(fields[2])
            elif kind == "state":
                out["state_s"] += float(fields[3])
            elif kind == "render":
                out["render_s"] += float(fields[4])
                out["images"] += 1
    return out


def lighting_training_set(lighting: pd.DataFrame, per_class: int, seed: int) -> pd.DataFrame:
    """Up to ``per_class`` images of each lighting class, chosen with the scenario seed.

    Columns ``image`` (dataset-relative PNG path), ``camera``, ``frame``,
    ``condition`` (the label), ``light_level``, ``mean_v``, ``clipped``;
    sorted by condition, frame and camera.
    """
    rng = np.random.default_rng([seed, 4_100])
    picked = []
    for _condition, group in lighting.sort_values(["frame", "camera"]).groupby(
        "condition", sort=True
    ):
        take = rng.choice(len(group), size=min(per_class, len(group)), replace=False)
        picked.append(group.iloc[np.sort(take)])
    table = pd.concat(picked) if picked else lighting.iloc[:0]
    table = table.sort_values(["condition", "frame", "camera"], kind="mergesort")
    table.insert(
        0,
        "image",
        [f"frames/{c}/{f:06d}.png" for c, f in zip(table.camera, table.frame, strict=True)],
    )
    columns = ["image", "camera", "frame", "condition", "light_level", "mean_v", "clipped"]
    return table[columns].reset_index(drop=True)


def _blender_version(work: Path) -> str | None:
    for p in (work / "logs").glob("*.log"):
        for line in p.read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("MHBENCH-BLENDER "):
                return line.split(" ", 1)[1].strip()
    return None


def generate(
    loaded: LoadedScenario,
    out_dir: Path,
    opts: GenerateOptions,
    progress_bar: Callable[[int], Any] | None = None,
) -> GenerateResult:
    """Render one scenario into ``out_dir / <name>``.

    ``progress_bar(total)`` returns a callable that advances it by n images
    (the CLI passes a rich progress bar); default: no display.
    """
    start = time.perf_counter()
    s = _apply_options(loaded.scenario, opts)
    final = out_dir / s.name
    work = out_dir / f".{s.name}.generating"
    lock = out_dir / f".{s.name}.lock"
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        with exclusive_lock(lock, str(final)):
            return _generate(loaded, s, final, work, opts, progress_bar, start)
    except LockedError as exc:
        by = f" (process {exc.pid})" if exc.pid is not None else ""
        raise MhbenchError(
            f"another mhbench generate{by} is writing {final}: it holds the lock {lock}. "
            "Wait for it to finish, or stop it and run the same command with --resume."
        ) from None
    except OSError as exc:  # a full disk, named by the write that hit it or here
        full = no_space_error(exc, work)
        if full is None:
            raise
        raise _disk_full(full, final, work) from exc


def _generate(
    loaded: LoadedScenario,
    s: Scenario,
    final: Path,
    work: Path,
    opts: GenerateOptions,
    progress_bar: Callable[[int], Any] | None,
    start: float,
) -> GenerateResult:
    recover_set_aside(final)  # a run killed while it replaced a dataset (--overwrite)
    if final.exists() and not opts.overwrite:
        if opts.resume and verify_dataset(final).ok:
            _remove_work(work)  # a run killed between its publish and its clean-up
            return GenerateResult(final, True, 0, 0, 0.0)
        raise UserInputError(f"{final} already exists; pass --overwrite to replace it")
    opts_cmd = WorkerCommand(opts.blender)
    opts_cmd.check()
    device = opts.device or s.render.device
    on_gpu = device == "gpu" and s.render.engine == "cycles"
    if on_gpu:  # before any file: no GPU, no dataset
        opts_cmd.probe_gpu()
    executor = make_executor(opts.executor, opts.workers, opts.address, gpus_per_task=int(on_gpu))
    identity = work / "scenario.sha256"
    if work.exists() and not (
        opts.resume and identity.is_file() and identity.read_text().strip() == s.content_hash()
    ):
        shutil.rmtree(work)  # start clean: not resuming, or another scenario's leftovers
    elif work.exists():
        remove_temporaries(work)  # files a killed run was writing would block the publish
    work.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(identity, (s.content_hash() + "\n").encode("utf-8"))
    progress = Progress.load(work / "progress.json", s.content_hash())
    scale = s.render.resolution_scale
    base = loaded.cameras()
    if opts.cameras is not None:
        base = [c for c in base if c.name in opts.cameras]
    cams = [c.scaled(scale) if scale != 1.0 else c for c in base]
    rcs = {c.name: render_camera(c) for c in cams}
    times = frame_times(s)
    tracks = plan_tracks(s, times)
    plates = _plates(s, times) if s.outputs.background else []
    calibrate = needs_calibration(s, light_factors(s, times))
    scene = scene_job(
        LoadedScenario(s, loaded.source, loaded.base_dir, loaded.variant),
        s.render,
        list(rcs.values()),
        tracks,
        times,
        depth=s.outputs.depth,
        device=device,
    )
    shards = plan_shards(
        list(rcs), len(times), plates, calibration_scale=CALIBRATION_SCALE if calibrate else None
    )
    writer = DatasetWriter(
        final, overwrite=opts.overwrite, staging=work / "dataset", keep_on_error=True
    )
    todo = [sh for sh in shards if not progress.verified(sh.id, writer.staging)]
    kept = len(shards) - len(todo)
    for sh in todo:
        progress.forget(sh.id)
    if opts.frames is not None:
        a, b = opts.frames
        todo = [sh for sh in todo if sh.start < b and sh.stop > a]
    total = sum((sh.stop - sh.start) * len(sh.cameras) for sh in todo)
    advance = progress_bar(total) if progress_bar else (lambda n: None)
    run = _Run(
        s,
        work,
        writer,
        progress,
        opts_cmd,
        scene,
        rcs,
        {name: Warp.for_camera(rc) for name, rc in rcs.items()},
        executor.cpus_per_task or 0,
        advance,
    )
    failures: dict[str, str] = {}
    full: NoSpaceError | None = None
    # A remote task converts its shard where it rendered it (the driver's CPU would bound a
    # cluster, docs/scaling.md); locally the driver converts each image as it is reported.
    tasks: list[Any] = [(run.converting_task if executor.remote else run.task)(sh) for sh in todo]
    fn: Callable[[Any, Any], Any] = render_and_convert if executor.remote else render_shard
    for finished in executor.map(fn, tasks, None if executor.remote else run.on_image):
        shard_id = _render_of(finished.task).shard
        try:
            run.settle(finished)
        except WorkerFailed as exc:
            failures[shard_id] = f"exit status {exc.returncode}, Blender log {exc.log}"
        except Exception as exc:  # a conversion bug must not stop the other shards
            failures[shard_id] = f"{type(exc).__name__}: {exc}"
            full = full or no_space_error(exc, work / "raw" / shard_id)
    # Every task has ended, so nothing writes: what a killed try (a Ray worker or node that
    # died) was writing is garbage the publish would refuse.
    remove_temporaries(writer.staging)
    if full is not None:
        with contextlib.suppress(OSError):  # the disk is full: progress.json may not fit
            progress.mark_failed(failures)
        raise full
    if failures:
        progress.mark_failed(failures)
        listed = "\n".join(f"  shard {sid}: {why}" for sid, why in sorted(failures.items()))
        raise MhbenchError(
            f"{len(failures)} of {len(todo)} shards failed; the others are kept in {work}:\n"
            f"{listed}\nFix the cause and run the same command with --resume to finish."
        )
    done = (
        sum(progress.verified(sh.id, writer.staging) for sh in shards)
        if opts.frames
        else len(shards)
    )
    if done < len(shards):
        return GenerateResult(work, False, done, len(shards), time.perf_counter() - start, kept)
    timings = dict(run.converted.timings) if run.converted else {}
    for key, seconds in run.task_timings.items():
        timings[key] = timings.get(key, 0.0) + seconds
    timings.update(worker_timings(work / "logs"))
    path = _finalize(run, shards, len(times), _blender_version(work))
    return GenerateResult(
        path, True, len(shards), len(shards), time.perf_counter() - start, kept, timings
    )
