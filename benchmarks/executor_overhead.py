"""Ray against local worker processes: the wall time of one `mhbench generate` on each.

Run: .venv/bin/python benchmarks/executor_overhead.py [--frames 240] [--repeats 3]
     [--preset quick] [--cpus 2] [--wait-quiet S]

The scenario is the built-in ``smoke`` (2 cameras at 160x120, Cycles 4 spp
direct light) lengthened to ``--frames`` frames (240: 8 shards of 30 frames)
and rendered with ``--preset`` (quick: half resolution, 80x60). A Ray head
with ``--cpus`` CPUs is started once (``ray start --head --block`` with
token authentication, a temp dir of its own; its start-up is reported
apart), and the runs alternate: local (``--workers`` = ``--cpus``, one
render thread each), ray (``--executor ray --address`` of that head; one
CPU a task), local, ray, ... Every run is a fresh driver process, as a user's
``mhbench generate`` is (Ray starts the job's worker processes anew). The
goal of issue 17 is Ray's median within 5% of local's.

Where Ray's extra time goes, from a timeline each driver records (shard
tasks' start and end in the worker, the driver's conversion of every image,
the settling of each shard, the finalize step; all ``time.time()`` on this
machine): before the first task starts (connecting to the cluster, Ray
starting a worker process and importing mhbench there), between tasks (a
slot freed to the next task started), and after the last task ends
(conversion left to do and the finalize). The local executor's driver
converts each image while its shard renders; a Ray task converts its own
shard after rendering it (its span here includes that). Load: ``uptime``'s 1-minute
load average before each run and the cores other processes used during it
(all of this machine's busy CPU minus the driver with its workers and the
Ray cluster's processes). Nothing here asserts.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from generate import _busy_s, add_wait_quiet, goal, machine, table, wait_quiet

GOAL_RATIO = 1.05
"""Ray's median generate() wall time over the local executor's, at most (issue 17)."""

RESULT = "RESULT "


# --------------------------------------------------------------------------- the driver


def _timed_render(folder: Path, task: Any, report: Any) -> None:
    """`render_shard` with its start and end written to ``folder/<shard>.json`` (runs in a
    task: a driver thread locally, a Ray worker process under Ray)."""
    from mhbench.generate.workers import render_shard

    start = time.time()
    render_shard(task, report)
    end = time.time()
    (folder / f"{task.shard}.json").write_text(
        json.dumps({"start": start, "end": end, "pid": os.getpid()}), encoding="utf-8"
    )


def _timed_task(folder: Path, task: Any, report: Any) -> Any:
    """`render_and_convert` (a remote executor's task: the shard's render, then its
    conversion on the node) with its start and end written as `_timed_render` does."""
    from mhbench.generate.pipeline import render_and_convert

    start = time.time()
    done = render_and_convert(task, report)
    end = time.time()
    (folder / f"{task.render.shard}.json").write_text(
        json.dumps({"start": start, "end": end, "pid": os.getpid()}), encoding="utf-8"
    )
    return done


def timed(store: Callable[[tuple[float, float]], None], fn: Any) -> Any:
    """``fn`` that hands ``store`` its ``(start, end)`` (``time.time()``) on every call."""

    @functools.wraps(fn)
    def wrapper(*a: Any, **kw: Any) -> Any:
        t0 = time.time()
        try:
            return fn(*a, **kw)
        finally:
            store((t0, time.time()))

    return wrapper


def drive(args: argparse.Namespace) -> None:
    """One generate() with a timeline; prints ``RESULT {json}``."""
    from mhbench.generate import GenerateOptions, generate, pipeline
    from mhbench.scenario import LoadedScenario, builtin_path, load_scenario

    loaded = load_scenario(builtin_path("smoke"))
    s = loaded.scenario.model_copy(update={"duration_s": args.frames / loaded.scenario.fps})
    loaded = LoadedScenario(s, loaded.source, loaded.base_dir, loaded.variant)
    times = Path(args.out) / "times"
    times.mkdir(parents=True)
    events: dict[str, list[tuple[float, float]]] = {"image": [], "settle": [], "finalize": []}
    connect: list[float] = []

    def make_executor(*a: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        executor = original_make(*a, **kw)
        connect.append(time.perf_counter() - t0)
        return executor

    original_make = pipeline.make_executor
    pipeline.make_executor = make_executor
    pipeline.render_shard = functools.partial(_timed_render, times)
    pipeline.render_and_convert = functools.partial(_timed_task, times)
    pipeline._Run.on_image = timed(events["image"].append, pipeline._Run.on_image)
    pipeline._Run.settle = timed(events["settle"].append, pipeline._Run.settle)
    pipeline._finalize = timed(events["finalize"].append, pipeline._finalize)
    opts = GenerateOptions(
        workers=args.workers, preset=args.preset, executor=args.executor, address=args.address
    )
    start = time.time()
    result = generate(loaded, Path(args.out) / "out", opts)
    end = time.time()
    tasks = [json.loads(p.read_text()) for p in sorted(times.glob("*.json"))]
    print(
        RESULT
        + json.dumps(
            {
                "start": start,
                "end": end,
                "complete": result.complete,
                "shards": result.shards_total,
                "timings": result.host_timings,
                "connect_s": connect[0] if connect else 0.0,
                "tasks": tasks,
                "events": events,
            }
        ),
        flush=True,
    )


# --------------------------------------------------------------------------- the parent


def _tree_cpu(root: int) -> dict[int, float]:
    """CPU seconds of process ``root`` and of each live descendant, its own only (utime +
    stime from /proc, not what it reaped: a live child counts itself; empty without /proc)."""
    parent: dict[int, int] = {}
    cpu: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            text = stat.read_text()
            fields = text[text.rindex(")") + 2 :].split()
            pid = int(stat.parent.name)
            parent[pid] = int(fields[1])
            cpu[pid] = (int(fields[11]) + int(fields[12])) / tick
    children: dict[int, list[int]] = {}
    for pid, ppid in parent.items():
        children.setdefault(ppid, []).append(pid)
    out: dict[int, float] = {}
    todo = [root]
    while todo:
        pid = todo.pop()
        if pid not in out and pid in cpu:
            out[pid] = cpu[pid]
            todo.extend(children.get(pid, []))
    return out


class TreeCpu:
    """CPU seconds a process tree used over a ``with`` block, sampled every ``every`` s.

    Sampled, not read once at the end: Ray's raylet reaps its worker processes
    without adding their time to its own (a parent that ignores SIGCHLD), so a
    process's CPU is only seen while it lives (its last 0.25 s may be missed).
    """

    def __init__(self, root: int, every: float = 0.25) -> None:
        self.root, self.every = root, every
        self.first: dict[int, float] = {}
        self.last: dict[int, float] = {}

    def _sample(self, start: bool = False) -> None:
        for pid, cpu in _tree_cpu(self.root).items():
            self.first.setdefault(pid, cpu if start else 0.0)
            self.last[pid] = cpu

    def _loop(self) -> None:
        while not self._stop.wait(self.every):
            self._sample()

    def __enter__(self) -> TreeCpu:
        self._sample(start=True)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self._sample()
        self.seconds = sum(self.last[p] - self.first[p] for p in self.last)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def ray_head(cpus: int, folder: Path) -> Iterator[tuple[str, subprocess.Popen[bytes], float]]:
    """``ray start --head --block`` with ``cpus`` CPUs: (address, its process, seconds until
    it said it started). Stopped with SIGTERM to that process, which stops what it started
    (never ``ray stop``, which stops every Ray of this machine)."""
    port = _free_port()
    log = folder / "head.log"
    ray = Path(sys.executable).with_name("ray")
    t0 = time.perf_counter()
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [
                str(ray),
                "start",
                "--head",
                "--block",
                f"--num-cpus={cpus}",
                f"--port={port}",
                "--include-dashboard=false",
                "--disable-usage-stats",
                f"--temp-dir={folder}/ray",
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    try:
        while "Ray runtime started" not in log.read_text(errors="replace"):
            if proc.poll() is not None or time.perf_counter() - t0 > 120:
                raise SystemExit("ray start --head failed:\n" + log.read_text(errors="replace"))
            time.sleep(0.1)
        yield f"127.0.0.1:{port}", proc, time.perf_counter() - t0
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run_once(
    executor: str, args: argparse.Namespace, folder: Path, address: str | None, head: int
) -> dict[str, Any]:
    """One generate() in a fresh driver process: its timeline, wall times and the load."""
    wait_quiet(args.wait_quiet)
    argv = [sys.executable, __file__, "--drive", "--executor", executor, "--out", str(folder)]
    argv += ["--frames", str(args.frames), "--workers", str(args.cpus)]
    argv += ["--preset", args.preset] if args.preset else []
    argv += ["--address", address] if executor == "ray" and address else []
    load = os.getloadavg()[0]
    busy0 = _busy_s()
    before = os.times()
    t0 = time.perf_counter()
    with TreeCpu(head) as tree:
        proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = os.times()
    own = (after.children_user + after.children_system) - (
        before.children_user + before.children_system
    )
    ray_cpu = tree.seconds
    others = max(0.0, _busy_s() - busy0 - own - ray_cpu) / wall
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith(RESULT)), None)
    if proc.returncode != 0 or line is None:
        raise SystemExit(f"{executor} run failed:\n{(proc.stdout + proc.stderr)[-3000:]}")
    data = json.loads(line[len(RESULT) :])
    data.update(process_s=wall, load=load, others=others, driver_cpu=own, ray_cpu=ray_cpu)
    data.update(analyse(data, args.cpus))
    print(
        f"  [{executor}: generate() {data['wall']:.1f} s, process {wall:.1f} s; load {load:.2f}, "
        f"{others:.2f} cores busy elsewhere]",
        flush=True,
    )
    return data


def analyse(d: dict[str, Any], slots: int) -> dict[str, float]:
    """Split one run's generate() wall time: before the first task, render span, after the
    last task; per-task gaps; the driver's conversion and where it fell."""
    tasks = d["tasks"]
    starts = sorted(t["start"] for t in tasks)
    ends = sorted(t["end"] for t in tasks)
    last = ends[-1]
    gaps = [starts[k] - ends[k - slots] for k in range(slots, len(starts))]
    images = d["events"]["image"]
    convert = sum(b - a for a, b in images)
    after = sum(max(0.0, b - max(a, last)) for a, b in images)
    finalize = sum(b - a for a, b in d["events"]["finalize"])
    settle = d["events"]["settle"]
    return {
        "wall": d["end"] - d["start"],
        "to_first": starts[0] - d["start"],
        "span": last - starts[0],
        "tail": d["end"] - last,
        "gap": statistics.mean(gaps) if gaps else 0.0,
        "task_s": statistics.mean(t["end"] - t["start"] for t in tasks),
        "convert": convert,
        "convert_after": after,
        "settle_wait": statistics.mean(
            min((a for a, _ in settle if a >= t["end"] - 1e-3), default=t["end"]) - t["end"]
            for t in tasks
        ),
        "finalize": finalize,
    }


def report(runs: dict[str, list[dict[str, Any]]], args: argparse.Namespace) -> None:
    order = ("local", "ray")
    n = runs["local"][0]["shards"]
    images = runs["local"][0]["timings"].get("images", 0.0)
    print(f"\n== generate(), {n} shards, {images:.0f} images, each run a fresh driver ==")
    rows = []
    for i in range(args.repeats):
        for ex in order:
            r = runs[ex][i]
            rows.append(
                (
                    f"{i + 1}. {ex}",
                    f"{r['wall']:.2f}",
                    f"{r['process_s']:.2f}",
                    f"{r['load']:.2f}",
                    f"{r['others']:.2f}",
                    f"{r['ray_cpu']:.1f}",
                )
            )
    table(
        rows,
        ("run", "generate() s", "process s", "load 1 min", "cores elsewhere", "Ray procs CPU s"),
    )
    med = {ex: statistics.median(r["wall"] for r in runs[ex]) for ex in order}
    ratio = med["ray"] / med["local"]
    print(
        f"  median generate(): local {med['local']:.2f} s, ray {med['ray']:.2f} s; "
        f"ray / local = {ratio:.3f} ({100 * (ratio - 1):+.1f}%)"
    )
    goal(f"Ray within {100 * (GOAL_RATIO - 1):.0f}% of local ({ratio:.3f})", ratio <= GOAL_RATIO)

    print("\n== where the time goes (medians over the runs, seconds) ==")
    parts = (
        ("connect to the executor (make_executor)", "connect_s"),
        ("generate() start -> first task starts", "to_first"),
        ("first task starts -> last task ends", "span"),
        ("last task ends -> generate() returns", "tail"),
        ("  of which conversion after the last render", "convert_after"),
        ("  of which finalize (tables, manifest)", "finalize"),
        ("a shard task, start to end (mean)", "task_s"),
        ("a freed slot -> next task starts (mean)", "gap"),
        ("a task ends -> the driver settles it (mean)", "settle_wait"),
        ("driver conversion of images, summed", "convert"),
        ("generate() wall time", "wall"),
    )
    rows = []
    for label, key in parts:
        m = {ex: statistics.median(r[key] for r in runs[ex]) for ex in order}
        rows.append(
            (label, f"{m['local']:.2f}", f"{m['ray']:.2f}", f"{m['ray'] - m['local']:+.2f}")
        )
    table(rows, ("part", "local", "ray", "ray - local"))
    t = runs["local"][0]["timings"]
    if images:
        per = (t["read_exr_s"] + t["write_image_s"] + t["ground_truth_s"]) / images
        print(
            f"  conversion per image (Converter timings, first local run): {1000 * per:.1f} ms; "
            f"render per image at 1 thread: {t['render_s'] / images:.3f} s"
        )
    idle = statistics.median(r["ray_cpu"] for r in runs["local"])
    print(f"  the idle Ray cluster used {idle:.1f} CPU s during a local run (median)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=240, help="frames of smoke (30 a shard)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each executor")
    parser.add_argument(
        "--preset", choices=("quick", "paper", ""), default="quick", help="'' = as written"
    )
    parser.add_argument("--cpus", type=int, default=2, help="Ray CPUs = local --workers")
    add_wait_quiet(parser, "before each run")
    parser.add_argument("--drive", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--executor", default="local", help=argparse.SUPPRESS)
    parser.add_argument("--address", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--workers", type=int, default=2, help=argparse.SUPPRESS)
    parser.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    # Ray 2.60's `ray start --head` turns token authentication on; a driver joins it only
    # with the same mode (the token is ~/.ray/auth_token or RAY_AUTH_TOKEN).
    os.environ.setdefault("RAY_AUTH_MODE", "token")
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if args.drive:
        drive(args)
        return

    print("mhbench executor overhead: Ray against local worker processes")
    for k, v in machine().items():
        print(f"  {k}: {v}")
    import ray

    print(f"  ray: {ray.__version__}")
    print(
        f"scenario: smoke lengthened to {args.frames} frames, preset {args.preset or 'none'}; "
        f"local --workers {args.cpus} against a {args.cpus}-CPU Ray head; "
        f"{args.repeats} runs each, interleaved"
    )
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="executor-overhead-") as tmpname:
        tmp = Path(tmpname)
        with ray_head(args.cpus, tmp) as (address, head, started):
            print(f"  [ray start --head: {started:.1f} s until it said started]", flush=True)
            runs: dict[str, list[dict[str, Any]]] = {"local": [], "ray": []}
            for i in range(args.repeats):
                for ex in ("local", "ray"):
                    folder = tmp / f"{ex}-{i}"
                    runs[ex].append(run_once(ex, args, folder, address, head.pid))
                    shutil.rmtree(folder, ignore_errors=True)
        report(runs, args)
        print(f"\n  Ray head start-up (ray start --head --block): {started:.1f} s, not counted")
    print(f"\nbenchmark wall time: {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
