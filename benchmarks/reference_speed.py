"""Frames per second of the whole ``reference`` tracker, and where its time goes.

Run: .venv/bin/python benchmarks/reference_speed.py [--dataset DIR] [--frames N]
[--baseline REV] [--tracker NAME]

The issue's speed requirement: 4 cameras at 640x480 and 5 targets on this
two-core machine, at least 15 frames/s (real time at the scenarios' 15
fps), goal 30. The default dataset is the Workbench render of
``paper-five-targets`` (640x480, 4 cameras, 5 humans, 300 frames); every
frame is decoded into memory first, so PNG decoding is not timed, and the
tracker runs over them ``--repeats`` times (fresh ``reset`` each time; the
fastest run is reported, as the least disturbed by other processes).

Printed: the machine (cores, CPU) and how many cores other processes kept
busy during the timed runs (``/proc/stat``; above ~0.3 of the two cores the
wall figures are disturbed), wall frames/s and the real-time factor, CPU
milliseconds per frame (OpenCV's threads included), and the per-module split:
from the tracker's ``module_seconds_`` when it reports one (wall time per
module), else from a separate cProfile run (cumulative CPU time of the
tracker's top-level calls; profiling slows the run, so only the shares
count). The only pass/fail output is the ``goal met: yes/no`` lines; nothing
here asserts.

``--baseline REV`` compares the working tree's code with the commit ``REV``
in the same run: REV is checked out into a temporary ``git worktree``, one
worker process per version imports the tracker from its own tree (`_use_tree`),
decodes the same frames and runs the same ``--repeats`` passes, the two
alternating pass by pass (the first to go swaps every pass), so a load that
comes and goes touches both alike. Printed: both versions' frames/s, the
ratio, the per-module split side by side, and whether the two versions'
predictions are identical on every frame (else the largest position
difference). The worktree is removed afterwards.
"""

from __future__ import annotations

import argparse
import cProfile
import importlib.abc
import importlib.util
import json
import pstats
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from generate import Others, add_wait_quiet, goal, machine, table, wait_quiet

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_DATASET = Path("data/wb/paper-five-targets")
"""Where `mhbench generate paper-five-targets --engine workbench -o data/wb` writes it."""
GOALS_FPS = (15.0, 30.0)

# cProfile fallback: the tracker's top-level calls, as (file suffix, function) -> module name
PROFILED = {
    ("reference/tracker.py", "_watch_lighting"): "lighting",
    ("common/background.py", "apply"): "foreground",
    ("reference/preprocess.py", "__call__"): "flow",
    ("reference/appearance.py", "from_bgr"): "cues: binned image",
    ("reference/likelihood.py", "__init__"): "cues: motion integral",
    ("reference/tracker.py", "_track"): "particle filters",
    ("common/detection.py", "detect_on_floor"): "detection scan",
    ("reference/tracker.py", "_births"): "births",
}


def load(root: Path, n_frames: int) -> tuple[Any, list[Any]]:
    """The dataset's scene and its first ``n_frames`` frames (0: all), decoded."""
    from mhbench.dataset import Dataset
    from mhbench.tracker import SceneInfo

    ds = Dataset.open(root)
    frames = []
    for frame in ds.multiview_frames():
        frames.append(frame)
        if n_frames and len(frames) >= n_frames:
            break
    return SceneInfo.from_dataset(ds.root), frames


def make_tracker(name: str, params: dict[str, Any]) -> Any:
    """The registered tracker ``name`` built with ``params``."""
    from mhbench.registry import load_tracker

    return load_tracker(name, **params)


def reset(tracker: Any, scene: Any, fg_scale: float) -> None:
    """``tracker.reset(scene)``, the foreground test at ``fg_scale`` (``fg__scale``) unless
    that is 1 (then as the tracker's parameters set it)."""
    if fg_scale != 1.0:
        tracker.set_params(fg__scale=fg_scale)
    tracker.reset(scene)


def run_once(
    tracker: Any, scene: Any, frames: list[Any], fg_scale: float, keep: bool = False
) -> dict[str, Any]:
    """One pass: wall and CPU seconds of every ``step``, summed ``module_seconds_``; with
    ``keep`` also the predictions, per frame a list of ``[id, x, y, z, score]``."""
    reset(tracker, scene, fg_scale)
    modules: dict[str, float] = {}
    predictions: list[list[list[float]]] = []
    wall = cpu = 0.0
    with Others() as others:
        for frame in frames:
            w0, c0 = time.perf_counter(), time.process_time()
            out = tracker.step(frame)
            wall += time.perf_counter() - w0
            cpu += time.process_time() - c0
            for name, seconds in (getattr(tracker, "module_seconds_", None) or {}).items():
                modules[name] = modules.get(name, 0.0) + float(seconds)
            if keep:
                predictions.append([[t.target_id, t.x, t.y, t.z, t.confidence] for t in out])
    run = {"wall": wall, "cpu": cpu, "modules": modules, "others": others.cores}
    return run | ({"predictions": predictions} if keep else {})


def profiled(tracker: Any, scene: Any, frames: list[Any], fg_scale: float) -> dict[str, float]:
    """CPU seconds of the tracker's top-level calls (`PROFILED`) over one profiled pass."""
    reset(tracker, scene, fg_scale)
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    for frame in frames:
        tracker.step(frame)
    prof.disable()
    out: dict[str, float] = {}
    for (path, _line, func), row in pstats.Stats(prof).stats.items():  # type: ignore[attr-defined]
        for (suffix, name), label in PROFILED.items():
            if func == name and path.endswith(suffix):
                out[label] = out.get(label, 0.0) + row[3]  # cumulative time
    return out


# ---- two versions in one run (--baseline)


class _TreeFinder(importlib.abc.MetaPathFinder):
    """Imports the packages of ``package-dir`` (pyproject.toml) from one source tree."""

    def __init__(self, root: Path) -> None:
        setup = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
        self.dirs = {name: root / d for name, d in setup["package-dir"].items()}

    def find_spec(self, fullname: str, path: Any, target: Any = None) -> Any:
        d = self.dirs.get(fullname)
        if d is None:
            return None  # a sub-package: found in its parent's __path__, in this tree
        return importlib.util.spec_from_file_location(
            fullname, d / "__init__.py", submodule_search_locations=[str(d)]
        )


def _use_tree(root: Path) -> None:
    """Make ``import mhbench...`` load the code of the source tree ``root`` (ahead of the
    editable install, which points at the main checkout)."""
    sys.meta_path.insert(0, _TreeFinder(root))


def worker(args: argparse.Namespace) -> None:
    """A version's process for `compare`: loads the frames, says ``ready``, then runs one
    pass per ``run`` line on stdin and writes its `run_once` (predictions kept) as JSON."""
    _use_tree(args.worker)
    import mhbench

    scene, frames = load(args.dataset, args.frames)
    tracker = make_tracker(args.tracker, json.loads(args.params))
    print(json.dumps({"ready": len(frames), "code": mhbench.__file__}), flush=True)
    for line in sys.stdin:
        if line.strip() != "run":
            break
        print(json.dumps(run_once(tracker, scene, frames, args.fg_scale, keep=True)), flush=True)


class _Version:
    """One version's worker process (`worker`), and its passes."""

    def __init__(self, label: str, tree: Path, args: argparse.Namespace) -> None:
        self.label, self.runs = label, []
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", str(tree)]
        cmd += ["--dataset", str(args.dataset), "--frames", str(args.frames)]
        cmd += [
            "--tracker",
            args.tracker,
            "--params",
            args.params,
            "--fg-scale",
            str(args.fg_scale),
        ]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ready(self) -> dict[str, Any]:
        return self._reply()

    def run(self) -> dict[str, Any]:
        assert self.proc.stdin is not None
        self.proc.stdin.write("run\n")
        self.proc.stdin.flush()
        self.runs.append(self._reply())
        return self.runs[-1]

    def _reply(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        if not line:
            raise SystemExit(f"{self.label}: the worker process ended (exit {self.proc.wait()})")
        return json.loads(line)

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)

    @property
    def best(self) -> dict[str, Any]:
        return min(self.runs, key=lambda r: r["wall"])


def _git(*args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *args], check=True, capture_output=True, text=True
    ).stdout.strip()


def _differences(a: list[Any], b: list[Any]) -> str:
    """'yes', or 'no' and where two runs' predictions (per frame ``[id, x, y, z, score]``)
    first differ, with the largest position difference of the targets both report."""
    if a == b:
        return "yes"
    first = next(i for i, (fa, fb) in enumerate(zip(a, b, strict=True)) if fa != fb)
    worst, ids = 0.0, 0
    for fa, fb in zip(a, b, strict=True):
        pos_b = {t[0]: t[1:4] for t in fb}
        ids += {t[0] for t in fa} != set(pos_b)
        for t in fa:
            if t[0] in pos_b:
                worst = max(
                    worst, max(abs(u - v) for u, v in zip(t[1:4], pos_b[t[0]], strict=True))
                )
    return (
        f"no (first at frame {first}; largest position difference {100 * worst:.3f} cm; "
        f"{ids} frames with different target ids)"
    )


def compare(args: argparse.Namespace) -> None:
    """``--baseline``: this tree against commit ``args.baseline``, alternating passes."""
    rev = _git("rev-parse", "--short", args.baseline)
    head = _git("rev-parse", "--short", "HEAD")
    dirty = (
        " + uncommitted changes" if _git("status", "--porcelain", "--untracked-files=no") else ""
    )
    with tempfile.TemporaryDirectory(prefix="reference-speed-") as tmp:
        tree = Path(tmp) / "baseline"
        _git("worktree", "add", "--detach", str(tree), rev)
        try:
            versions = [
                _Version(f"this tree ({head}{dirty})", ROOT, args),
                _Version(f"baseline {rev}", tree, args),
            ]
            try:
                for v in versions:
                    print(f"  {v.label}: {v.ready()['ready']} frames loaded")
                if args.wait_quiet > 0:
                    print(
                        f"  other processes before timing: {wait_quiet(args.wait_quiet):.2f} cores"
                    )
                for i in range(max(1, args.repeats)):
                    for v in versions[:: 1 if i % 2 == 0 else -1]:
                        r = v.run()
                        print(
                            f"  pass {i + 1}, {v.label}: {len(r['predictions']) / r['wall']:.1f} "
                            f"frames/s, {1000 * r['cpu'] / len(r['predictions']):.1f} ms CPU/frame,"
                            f" other processes {r['others']:.2f} cores",
                            flush=True,
                        )
            finally:
                for v in versions:
                    v.close()
        finally:
            _git("worktree", "remove", "--force", str(tree))
    new, old = versions
    n = len(new.best["predictions"])
    fps = [n / v.best["wall"] for v in versions]
    print(f"\nbest of {len(new.runs)} passes each")
    table(
        [
            (
                v.label,
                f"{f:.1f}",
                f"{1000 * v.best['wall'] / n:.1f}",
                f"{1000 * v.best['cpu'] / n:.1f}",
                f"{v.best['others']:.2f}",
            )
            for v, f in zip(versions, fps, strict=True)
        ],
        ("version", "frames/s", "wall ms/frame", "CPU ms/frame", "other cores"),
    )
    print(f"  ratio (this tree / baseline): {fps[0] / fps[1]:.2f}")
    print(
        f"  predictions identical: {_differences(new.best['predictions'], old.best['predictions'])}"
    )
    names = sorted(
        set(new.best["modules"]) | set(old.best["modules"]),
        key=lambda k: -old.best["modules"].get(k, 0.0),
    )
    if names:
        print("\nper module, wall ms/frame (module_seconds_ of the best passes)")
        table(
            [
                (k, *(f"{1000 * v.best['modules'].get(k, 0.0) / n:.1f}" for v in (old, new)))
                for k in names
            ],
            ("module", "baseline", "this tree"),
        )
    print()
    for target in GOALS_FPS:
        goal(f"{target:g} frames/s, 4 cameras, this tree ({fps[0]:.1f})", fps[0] >= target)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", type=Path, default=DEFAULT_DATASET, help="dataset folder")
    parser.add_argument("--frames", type=int, default=0, help="first N frames only (0: all)")
    parser.add_argument("--repeats", type=int, default=2, help="timed passes; the best counts")
    parser.add_argument("--tracker", default="reference", help="registered tracker name")
    parser.add_argument(
        "--params", default="{}", help="tracker parameters as JSON, e.g. '{\"particles\": 500}'"
    )
    parser.add_argument(
        "--fg-scale",
        type=float,
        default=1.0,
        help="foreground test at this fraction of the image size (ForegroundParams.scale)",
    )
    parser.add_argument(
        "--baseline",
        metavar="REV",
        help="also time the code of git commit REV, alternating with this tree's, and "
        "compare the two versions' predictions",
    )
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)  # see `worker`
    add_wait_quiet(parser, "before timing")
    args = parser.parse_args()
    if args.worker is not None:
        worker(args)
        return

    import cv2

    print(f"{args.tracker} tracker speed benchmark")
    for k, v in machine().items():
        print(f"  {k}: {v}")
    print(f"  OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads")
    if args.baseline:
        print(f"  dataset: {args.dataset}, tracker parameters: {args.params}")
        compare(args)
        return
    scene, frames = load(args.dataset, args.frames)
    cam = scene.cameras[0]
    print(
        f"  dataset: {args.dataset} ({len(scene.cameras)} cameras, {cam.width}x{cam.height}, "
        f"{len(frames)} frames decoded up front, {scene.fps:g} fps)"
    )
    tracker = make_tracker(args.tracker, json.loads(args.params))
    if args.wait_quiet > 0:
        print(f"  other processes before timing: {wait_quiet(args.wait_quiet):.2f} cores")
    print(f"  tracker parameters: {args.params}, foreground scale {args.fg_scale:g}")
    runs = [run_once(tracker, scene, frames, args.fg_scale) for _ in range(max(1, args.repeats))]
    best = min(runs, key=lambda r: r["wall"])
    n = len(frames)
    fps = n / best["wall"]
    print(f"\nwhole tracker (best of {len(runs)} passes)")
    for i, r in enumerate(runs):
        print(
            f"  pass {i + 1}: {n / r['wall']:.1f} frames/s wall, {1000 * r['cpu'] / n:.1f} ms "
            f"CPU/frame, other processes {r['others']:.2f} cores"
        )
    print(f"  frames/s: {fps:.1f}   real-time factor: {fps / scene.fps:.2f}")
    print(
        f"  wall ms/frame: {1000 * best['wall'] / n:.1f}   CPU ms/frame: {1000 * best['cpu'] / n:.1f}"
    )
    print(f"  frames per CPU second (a quiet machine's bound): {n / best['cpu']:.1f}")
    if best["others"] > 0.3:
        print(
            f"  NOTE: other processes kept {best['others']:.1f} cores busy: wall figures disturbed"
        )

    if best["modules"]:
        split, what, total = best["modules"], "wall ms/frame (module_seconds_)", best["wall"]
    else:
        split, what = (
            profiled(tracker, scene, frames, args.fg_scale),
            "CPU ms/frame (cProfile, slowed; shares of the listed calls)",
        )
        total = sum(split.values())
    print(f"\nper module, {what}")
    rows = [
        (name, f"{1000 * s / n:.1f}", f"{100 * s / total:.0f}%")
        for name, s in sorted(split.items(), key=lambda kv: -kv[1])
    ]
    if best["modules"]:
        rest = best["wall"] - sum(split.values())
        rows.append(
            ("(outside the modules)", f"{1000 * rest / n:.1f}", f"{100 * rest / total:.0f}%")
        )
    table(rows, ("module", "ms/frame", "share"))

    print()
    for target in GOALS_FPS:
        goal(f"{target:g} frames/s, 4 cameras ({fps:.1f})", fps >= target)


if __name__ == "__main__":
    main()
