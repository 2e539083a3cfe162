"""The Ray executor (``pip install mhbench[ray]``): each task a Ray task declaring its CPUs.

Imported only by ``make_executor("ray")``. Render tasks write into the work
folder the driver names (absolute paths) and convert their images into the
dataset's staging folder beside it, so every node must see it (a shared file
system); the driver records each shard, writes the tables and the manifest
last, as a local run does. Evaluation tasks return their run folders
through Ray's object store (`mhbench.evaluate`). A task whose Blender worker fails
(`WorkerFailed`) or whose Ray worker or node dies is run again, at most
``max_retries`` more times; each failed attempt's log is kept next to the
shard's log as ``<shard>.log.1``, ``.2``, ... (the ``.log`` itself is the
last attempt's).
"""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from mhbench.errors import MhbenchError, UserInputError
from mhbench.executor import Executor, Finished, Report
from mhbench.generate.workers import WorkerFailed

try:
    import ray
except ImportError:  # pragma: no cover - depends on the installation
    raise UserInputError(
        "--executor ray needs Ray: install it with `pip install 'mhbench[ray]'`"
    ) from None

__all__ = ["RayExecutor"]


def _ignore(*event: object) -> None:
    """Ray tasks cannot stream progress to the driver (see `mhbench.executor`)."""


def _kept_logs(log: Path) -> list[Path]:
    """The kept copies of ``log``, oldest first (``.log.1``, ``.log.2``, ...)."""
    kept: list[Path] = []
    while (copy := log.with_name(f"{log.name}.{len(kept) + 1}")).exists():
        kept.append(copy)
    return kept


def _keep_failed_log(log: Path) -> None:
    shutil.copyfile(log, log.with_name(f"{log.name}.{len(_kept_logs(log)) + 1}"))


def _attempt[T, R](fn: Callable[[T, Report], R], task: T) -> R:
    """One try of ``fn(task)`` inside a Ray worker. Keeps a failed Blender worker's log,
    and, before a render task writes its own, the log a try left when it died with its Ray
    worker or node (or with its driver: a log this task's tries have not kept yet)."""
    log = getattr(task, "log", None)  # a render task's (ShardTask.log)
    if isinstance(log, Path) and log.is_file():
        kept = _kept_logs(log)
        if not kept or kept[-1].read_bytes() != log.read_bytes():
            _keep_failed_log(log)
    try:
        return fn(task, _ignore)
    except WorkerFailed as exc:
        if exc.log.is_file():
            _keep_failed_log(exc.log)
        raise


def _join(address: str | None) -> None:
    """``ray.init`` of the cluster at ``address`` (None: start a local one), its failure to
    join as one message."""
    where = f"the Ray cluster at {address}" if address else "a local Ray instance"
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    except ray.exceptions.AuthenticationError as exc:
        raise UserInputError(
            f"cannot join {where}: {exc}\nA cluster started with token authentication "
            "takes drivers with RAY_AUTH_MODE=token and its token (docs/scaling.md, Set-up)."
        ) from None
    except (ConnectionError, TimeoutError) as exc:
        raise UserInputError(f"cannot join {where}: {exc}") from None


class RayExecutor(Executor):
    """Tasks on the Ray cluster at ``address`` (joined, or a local one started, when this
    process has not called ``ray.init`` itself); ``cpus_per_task`` CPUs and
    ``gpus_per_task`` GPUs each (Ray places a task only where they are free)."""

    name = "ray"
    remote = True

    def __init__(
        self,
        address: str | None = None,
        cpus_per_task: int = 1,
        max_retries: int = 2,
        gpus_per_task: int = 0,
    ) -> None:
        if cpus_per_task < 1 or max_retries < 0 or gpus_per_task < 0:
            raise UserInputError(
                "the Ray executor needs cpus_per_task >= 1, gpus_per_task >= 0 and max_retries >= 0"
            )
        self.address, self._cpus, self.max_retries = address, cpus_per_task, max_retries
        self.gpus_per_task = gpus_per_task
        if not ray.is_initialized():
            _join(address)
        has = ray.cluster_resources()  # a task no node can take would wait for ever
        for what, want in (("CPU", cpus_per_task), ("GPU", gpus_per_task)):
            if want > has.get(what, 0):
                raise UserInputError(
                    f"each task needs {want} {what}(s) but the Ray cluster "
                    f"{address or '(local)'} has {has.get(what, 0):g} in all"
                    + (": render on the CPU or add a node with a GPU" if what == "GPU" else "")
                )

    @property
    def cpus_per_task(self) -> int | None:
        return self._cpus

    def map[T, R](
        self,
        fn: Callable[[T, Report], R],
        tasks: Iterable[T],
        on_progress: Callable[..., None] | None = None,
    ) -> Iterator[Finished[T, R]]:
        remote: Any = ray.remote(_attempt).options(**self.task_options())
        refs: dict[Any, T] = {}
        pending: list[Any] = []
        try:
            for task in tasks:  # submitted as they come; finished ones yielded meanwhile
                ref = remote.remote(fn, task)
                refs[ref] = task
                pending.append(ref)
                ready, pending = ray.wait(pending, num_returns=len(pending), timeout=0)
                for done in ready:
                    yield self._finished(refs[done], done)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                for done in ready:
                    yield self._finished(refs[done], done)
        finally:
            for ref in pending:  # the driver stopped early: do not leave tasks running
                ray.cancel(ref, force=True)

    def task_options(self) -> dict[str, Any]:
        """The options of every task: its resources and how often a failure is retried."""
        return {
            "num_cpus": self._cpus,
            "num_gpus": self.gpus_per_task,
            "max_retries": self.max_retries,
            "retry_exceptions": [WorkerFailed],
        }

    def _finished[T, R](self, task: T, ref: Any) -> Finished[T, R]:
        try:
            return Finished(task, ray.get(ref))
        except ray.exceptions.RayTaskError as exc:  # fn raised, in its last attempt
            cause = exc.cause if isinstance(exc.cause, Exception) else exc
            return Finished(task, error=cause)
        except ray.exceptions.RayError as exc:  # its worker or node died, every attempt
            why = f"Ray gave up on it after {self.max_retries + 1} attempts: {exc}"
            return Finished(task, error=MhbenchError(why))
