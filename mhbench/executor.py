"""Where tasks run: local worker processes (the default) or a Ray cluster (``mhbench[ray]``).

A task is a picklable value and ``fn`` a module-level function of
``(task, report)``; the executor runs ``fn`` for every task and yields each
as it finishes. Tasks are taken from their iterable as the run goes (a caller
may produce each just before it is needed, as a suite renders its datasets).
``report(*event)`` hands an event to the driver's ``on_progress(task, *event)``
on the local executor, as it happens (in the task's driver thread). A remote
executor (Ray) cannot stream: its tasks do there what the events would have
made the driver do (a render task converts its own images) and return it.
Callers pick an executor by name (`make_executor`) and never know which runs.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from typing import ClassVar

from mhbench.errors import UserInputError

__all__ = ["EXECUTORS", "Executor", "Finished", "LocalExecutor", "make_executor"]

Report = Callable[..., None]
"""``report(*event)``: one progress event of a running task (e.g. ``frame, camera``)."""


@dataclass(frozen=True)
class Finished[T, R]:
    """One task done: its value, or the error it raised (``value`` is then None)."""

    task: T
    value: R | None = None
    error: BaseException | None = None


class Executor(ABC):
    """Runs tasks somewhere; one instance per run."""

    name: ClassVar[str]
    remote: ClassVar[bool]
    """Whether a task may run on another machine: it then sees the driver's files only
    through a shared file system, what it returns comes back through the executor, and
    ``report`` reaches no ``on_progress``."""

    @property
    @abstractmethod
    def cpus_per_task(self) -> int | None:
        """CPUs one task may use (Blender's render threads); None: all of the machine's."""

    @abstractmethod
    def map[T, R](
        self,
        fn: Callable[[T, Report], R],
        tasks: Iterable[T],
        on_progress: Callable[..., None] | None = None,
    ) -> Iterator[Finished[T, R]]:
        """Run ``fn(task, report)`` for every task; yield each as it finishes (any order)."""


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the system has one)."""
    return (
        len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    )


class LocalExecutor(Executor):
    """``workers`` tasks at once, each driven by one thread of this process (a render task
    starts its Blender worker process from there); the cores are split between them. One
    worker runs each task in the calling thread."""

    name = "local"
    remote = False

    def __init__(self, workers: int = 1) -> None:
        self.workers = max(1, workers)

    @property
    def cpus_per_task(self) -> int | None:
        return max(1, usable_cpus() // self.workers) if self.workers > 1 else None

    def map[T, R](
        self,
        fn: Callable[[T, Report], R],
        tasks: Iterable[T],
        on_progress: Callable[..., None] | None = None,
    ) -> Iterator[Finished[T, R]]:
        def reporter(task: T) -> Report:
            if on_progress is None:
                return lambda *event: None
            return lambda *event: on_progress(task, *event)

        if self.workers == 1:  # in this thread: Ctrl-C and SIGTERM reach the running task
            for task in tasks:
                try:
                    value = fn(task, reporter(task))
                except Exception as exc:
                    yield Finished(task, error=exc)
                else:
                    yield Finished(task, value)
            return
        todo = iter(tasks)
        with ThreadPoolExecutor(max_workers=self.workers) as pool:
            running: dict[Future[R], T] = {}

            def submit_next() -> None:  # the next task only when a worker is free
                for task in todo:
                    running[pool.submit(fn, task, reporter(task))] = task
                    return

            for _ in range(self.workers):
                submit_next()
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in done:
                    task = running.pop(fut)
                    try:
                        yield Finished(task, fut.result())
                    except Exception as exc:
                        yield Finished(task, error=exc)
                    submit_next()  # after the caller has had the result (a suite shows it)


EXECUTORS = ("local", "ray")


def make_executor(
    name: str, workers: int = 1, address: str | None = None, *, gpus_per_task: int = 0
) -> Executor:
    """The executor called ``name``: ``local`` (``workers`` processes, sharing the machine's
    GPUs) or ``ray`` (the cluster at ``address``, or a local one when None, each task
    asking for ``gpus_per_task`` GPUs; needs ``pip install mhbench[ray]``)."""
    if name == "local":
        if address is not None:
            raise UserInputError("--address is for --executor ray; the local executor has none")
        return LocalExecutor(workers)
    if name == "ray":
        from mhbench.ray_executor import RayExecutor  # imports ray: only when asked for

        return RayExecutor(address=address, gpus_per_task=gpus_per_task)
    raise UserInputError(f"--executor {name!r}: expected one of {', '.join(EXECUTORS)}")
