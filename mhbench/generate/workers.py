"""Launch Blender workers: the ``bpy`` wheel in this Python, or a user's Blender executable."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mhbench.dataset.atomic import atomic_write_bytes, no_space_error
from mhbench.errors import MhbenchError, UserInputError

__all__ = ["ShardTask", "WorkerCommand", "WorkerFailed", "render_shard", "run_worker"]

PROGRESS_PREFIX = "MHBENCH-PROGRESS "
GPU_PREFIX = "MHBENCH-GPU "
PROBE_GPU = "--probe-gpu"
"""The worker's argument that only probes for a GPU (blender_scenes/worker.py)."""


class WorkerFailed(MhbenchError):
    """A worker exited with an error; ``log`` holds its Blender output."""

    def __init__(self, shard: str, returncode: int, log: Path) -> None:
        self.shard, self.returncode, self.log = shard, returncode, log
        super().__init__(
            f"shard {shard}: the Blender worker exited with status {returncode}; see {log}"
        )

    def __reduce__(self) -> tuple[type[WorkerFailed], tuple[str, int, Path]]:
        return (WorkerFailed, (self.shard, self.returncode, self.log))  # Ray pickles it


@dataclass(frozen=True)
class WorkerCommand:
    """How to start a worker: under this Python's ``bpy``, or ``blender`` at a path."""

    blender: Path | None = None

    def check(self) -> None:
        """Fail early, with one clear message, when no Blender is available."""
        if self.blender is not None:
            if not self.blender.is_file():
                raise UserInputError(f"--blender {self.blender}: no such file")
            return
        if importlib.util.find_spec("bpy") is None:
            raise UserInputError(
                "rendering needs Blender: bpy is not installed in this Python. Install it with "
                "`pip install bpy==5.3.0` (it needs Python 3.13), or pass --blender "
                "/path/to/blender to use a Blender executable (for example a GPU build)."
            )

    def argv(self, job: Path | str) -> list[str]:
        """The command line that renders ``job`` (or, given ``"--probe-gpu"``, probes)."""
        if self.blender is None:
            return [sys.executable, "-m", "mhbench.blender_scenes.worker", str(job)]
        worker = Path(__file__).resolve().parent.parent.parent / "blender_scenes" / "worker.py"
        if not worker.is_file():  # installed wheel: mhbench/blender_scenes/worker.py
            import mhbench.blender_scenes

            worker = Path(mhbench.blender_scenes.__file__).with_name("worker.py")
        return [
            str(self.blender),
            "--background",
            "--factory-startup",
            "--python-exit-code",
            "3",
            "--python",
            str(worker),
            "--",
            str(job),
        ]

    def probe_gpu(self) -> dict[str, Any]:
        """The GPU that ``render.device gpu`` renders on, found by a worker that renders
        nothing (1.1 s with the bpy wheel on a two-core machine): ``{"backend": "OPTIX",
        "devices": [names], "tried": [[backend, why], ...], "blender": version}``. Raises
        `UserInputError` naming every backend Blender looked for when there is none."""
        proc = subprocess.run(
            self.argv(PROBE_GPU),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            check=False,
        )
        lines = proc.stdout.splitlines()
        found = [json.loads(ln[len(GPU_PREFIX) :]) for ln in lines if ln.startswith(GPU_PREFIX)]
        if not found:
            raise MhbenchError(
                f"--device gpu: the Blender worker probing for a GPU exited with status "
                f"{proc.returncode} and reported nothing:\n" + "\n".join(lines[-20:])
            )
        gpu: dict[str, Any] = found[-1]
        if gpu["backend"] is None:
            tried = ", ".join(f"{b}: {why}" for b, why in gpu["tried"])
            said = [
                ln.split("|", 1)[-1].strip().removeprefix("WARNING ")
                for ln in lines
                if "initialization failed" in ln  # Blender's CUDA/HIP loaders (CUEW, HIPEW)
            ]
            raise UserInputError(
                f"--device gpu: Blender {gpu['blender']} found no GPU to render Cycles on "
                f"(looked for {tried})"
                + (f"; Blender said: {'; '.join(said)}" if said else "")
                + ". Render with --device cpu, or on a machine with an NVIDIA (OptiX, CUDA), "
                "AMD (HIP), Intel (oneAPI) or Apple (Metal) GPU and its driver."
            )
        return gpu


def _lines(proc: subprocess.Popen[str], log: Path) -> Iterator[str]:
    assert proc.stdout is not None
    try:
        with log.open("w", encoding="utf-8") as f:
            for line in proc.stdout:
                f.write(line)
                f.flush()
                yield line
    except OSError as exc:  # the log's disk is full: say which file could not be written
        full = no_space_error(exc, log)
        if full is None:
            raise
        raise full from exc


def run_worker(
    command: WorkerCommand,
    job: Path,
    log: Path,
    shard: str,
    on_progress: Callable[[str, str], None],
) -> None:
    """Run one worker to completion; ``on_progress(frame, camera)`` for every image it reports.

    Raises `WorkerFailed` (with the log path) when the worker exits non-zero.
    """
    proc = subprocess.Popen(
        command.argv(job),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL,
        text=True,
        bufsize=1,
    )
    try:
        for line in _lines(proc, log):
            if line.startswith(PROGRESS_PREFIX):
                frame, camera = line[len(PROGRESS_PREFIX) :].split()
                on_progress(frame, camera)
    finally:
        if proc.poll() is None and sys.exc_info()[0] is not None:
            proc.kill()
        proc.wait()
    if proc.returncode != 0:
        raise WorkerFailed(shard, proc.returncode, log)


@dataclass(frozen=True)
class ShardTask:
    """One shard's render, everything a worker needs (picklable: a Ray task carries it).

    The paths are in the work folder, which every machine that runs a task must see.
    """

    shard: str
    command: WorkerCommand
    job: Path
    job_json: bytes
    raw: Path
    log: Path


def render_shard(task: ShardTask, report: Callable[[str, str], None]) -> None:
    """Write the shard's job and run its worker; ``report(frame, camera)`` for every image
    (an `mhbench.executor.Executor` task function)."""
    task.raw.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(task.job, task.job_json)
    task.log.parent.mkdir(exist_ok=True)
    run_worker(task.command, task.job, task.log, task.shard, report)
