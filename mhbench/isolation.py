"""A tracker in a child process that knows nothing but the public view (`run_tracker_isolated`).

The child is a fresh interpreter, ``python -m mhbench.isolation``, with no
other arguments, started in an empty temporary working folder with the
environment of `mhbench.protocol.tracker_environment` (no variable naming
the dataset). It reads the job from its stdin (``sys.path``, the pickled
tracker, the view's path), runs `mhbench.harness.track_view`, and answers
with a pickled ``("ok", Track)`` or ``("error", message)`` on its original
stdout; what the tracker prints goes to stderr. The parent kills it at the
time limit and names a signal that killed it.
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from mhbench.errors import MhbenchError

if TYPE_CHECKING:
    from mhbench.harness import Track
    from mhbench.tracker import Tracker

__all__ = ["track_in_child"]


def _how(returncode: int) -> str:
    if returncode < 0:
        return f"was killed by {signal.Signals(-returncode).name}"
    return f"exited with status {returncode}"


def track_in_child(
    tracker: Tracker, view: Path, dataset: Path, timeout_s: float, progress: bool = False
) -> Track:
    """`mhbench.harness.track_view` of ``tracker`` on ``view`` in a child process, within
    ``timeout_s`` seconds. ``dataset`` is only used to keep its path out of the child's
    environment. Raises `TrackerFailed` (tracker raised, timed out, process died)."""
    from mhbench.harness import TrackerFailed, tracker_label
    from mhbench.protocol import tracker_environment

    label = tracker_label(tracker)
    job = pickle.dumps(
        {
            "sys_path": [p for p in sys.path if os.path.isabs(p)],
            "tracker": pickle.dumps(tracker),
            "view": str(view),
            "progress": progress,
        }
    )
    with tempfile.TemporaryDirectory(prefix="mhbench-work-") as work:
        proc = subprocess.Popen(
            [sys.executable, "-m", "mhbench.isolation"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            cwd=work,
            env=tracker_environment(dataset, work),
        )
        try:
            answer, _ = proc.communicate(job, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            raise TrackerFailed(
                f"tracker {label!r} timed out after {timeout_s:g} s (killed)"
            ) from None
        finally:
            if proc.poll() is None:  # interrupted: never leave the child behind
                proc.kill()
                proc.wait()
    try:
        status, value = pickle.loads(answer)
    except Exception:  # no answer, or half of one: the process died first
        raise TrackerFailed(f"tracker {label!r} process {_how(proc.returncode)}") from None
    if status != "ok":
        raise TrackerFailed(value)
    return value


def _main() -> None:
    """The child's side (see the module docstring)."""
    answer_to = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # the tracker's prints go to stderr, not into the answer
    job = pickle.load(sys.stdin.buffer)
    sys.path[:] = job["sys_path"]
    try:
        from mhbench.harness import track_view

        tracker = pickle.loads(job["tracker"])
        answer: tuple[str, object] = ("ok", track_view(tracker, job["view"], job["progress"]))
    except BaseException as exc:  # reported to the parent, which raises it there
        message = str(exc) if isinstance(exc, MhbenchError) else f"{type(exc).__name__}: {exc}"
        answer = ("error", message)
    answer_to.write(pickle.dumps(answer))
    answer_to.close()


if __name__ == "__main__":
    _main()
