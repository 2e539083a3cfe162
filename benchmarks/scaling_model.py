"""A measured model of `mhbench generate` on a Ray cluster of N nodes x C cores.

Run: .venv/bin/python benchmarks/scaling_model.py [--save FILE | --measured FILE]
     [--cores 16] [--cameras 4] [--fs-gbps 10] [--nic-gbps 10] [--max-nodes 100]

Measured here (``--save`` writes them as JSON, ``--measured`` reuses such a
file and only models):

(a) tasks per second the driver sustains through `RayExecutor.map` (its
    ``ray.wait`` loop) on a local 2-CPU Ray cluster: no-op tasks, and tasks
    carrying a `ShardTask` whose job JSON is a real shard's (paper-five-targets,
    frames 0-30 of 300, 4 cameras);
(b) bytes per camera-frame: the raw EXRs (colour, index pass) and state JSON
    a worker writes for a real shard, and the dataset's PNGs, extras and
    tables, at 640x480 (paper-five-targets trimmed to ``--frames``, entries
    4 s earlier so the humans are in) and at the tests' 160x120 (smoke, one
    shard); sizes at other resolutions are scaled by the pixel count;
(c) the driver's conversion seconds per image (`Converter` timings:
    read_exr_s + write_image_s + ground_truth_s) and the worker's render
    seconds per image at one thread (a Ray task's one CPU), both from those
    shards rendered by the local executor (two slots: one render thread each);
(d) the driver's other work per shard: ``Progress.mark_done`` (sha256 of the
    shard's files, then progress.json rewritten whole, which grows with every
    shard done), timed on the shards above and on a synthetic progress.json
    of 300 shards x 120 files; sha256 throughput (the manifest hashes every
    file at the end); the finalize step.

Modelled (closed form, steady state; the assumptions are printed with the
figures): images/s as the least of what the cores render, what one driver
converts, what the shared file system and the driver's network carry and
what Ray schedules, for three ways: one driver converting every image (the
local executor's way), each task converting its shard on its node with the
raw EXRs in the shared work folder (the Ray executor), and the same with the
raw EXRs on the node's own disk (not built). Nothing here asserts.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from executor_overhead import timed
from generate import machine, render_job, table, trimmed

FRAMES_PER_SHARD = 30


# --------------------------------------------------------------------------- (a) Ray tasks


def _noop(task: Any, report: Any) -> None:
    """A task that does nothing (`Executor.map`'s ``fn(task, report)``)."""


def shard_job_bytes(n_frames: int) -> bytes:
    """The job JSON of frames 0-30 of paper-five-targets lengthened to ``n_frames``."""
    loaded = trimmed("paper-five-targets", n_frames, 0.0)
    job = render_job(loaded, Path("/shared/work/raw/frames-000000"), frames=(0, FRAMES_PER_SHARD))
    return json.dumps(job).encode("utf-8")


def ray_throughput(jobs: dict[str, bytes], counts: tuple[int, ...]) -> list[dict[str, Any]]:
    """Tasks/s of `RayExecutor.map` over ``n`` no-op tasks and ``n`` ShardTasks carrying
    each of ``jobs`` (the cluster must be up; a warm-up run starts its worker processes)."""
    from mhbench.generate.workers import ShardTask, WorkerCommand
    from mhbench.ray_executor import RayExecutor

    executor = RayExecutor()
    list(executor.map(_noop, range(50)))  # warm-up: Ray starts and imports its workers
    rows = []
    root = Path("/shared/work")
    for payload in ("none", *jobs):
        big = payload != "none" and len(jobs[payload]) > 1_000_000
        for n in counts[:1] if big else counts:  # a large job: the fewest tasks (shm space)
            if payload == "none":
                tasks: list[Any] = list(range(n))
            else:
                tasks = [
                    ShardTask(
                        f"frames-{30 * i:06d}",
                        WorkerCommand(),
                        root / "jobs" / f"{i}.json",
                        jobs[payload],
                        root / "raw" / str(i),
                        root / "logs" / f"{i}.log",
                    )
                    for i in range(n)
                ]
            t0 = time.perf_counter()
            done = sum(1 for _ in executor.map(_noop, tasks))
            wall = time.perf_counter() - t0
            assert done == n
            rows.append({"payload": payload, "n": n, "s": wall, "per_s": n / wall})
            print(f"  [ray: {n} tasks ({payload}) in {wall:.2f} s]", flush=True)
    return rows


# --------------------------------------------------------------------------- (b)-(d) shards


def _size(paths: list[Path]) -> int:
    return sum(p.stat().st_size for p in paths if p.is_file())


def measure_shard(loaded: Any, tmp: Path, label: str) -> dict[str, Any]:
    """One generate() by the local executor (the driver converting each image as it is
    reported; two worker slots, so a shard renders with one thread, as a Ray task's one
    CPU), with sizes and timings recorded."""
    from mhbench.generate import GenerateOptions, generate, pipeline
    from mhbench.generate.progress import Progress

    raw_sizes: dict[str, int] = {}
    images: list[dict[str, int]] = []
    marks: list[float] = []
    spans: dict[str, float] = {}

    def on_image(run: Any, task: Any, frame: str, camera: str) -> None:
        if frame not in ("plate", "calib") and camera != "skipped":
            exr = task.raw / camera / f"{int(frame):06d}.exr"
            images.append(
                {
                    "exr": exr.stat().st_size,
                    "ids": _size([exr.with_name(f"{exr.stem}.ids.exr")]),
                }
            )
        original_image(run, task, frame, camera)

    def settle(run: Any, done: Any) -> None:
        raw = done.task.raw
        for p in raw.rglob("*"):
            if p.is_file():
                top = p.relative_to(raw).parts[0]
                kind = top if top in ("plates", "calib", "state") else p.suffix or p.name
                if top not in ("plates", "calib", "state") and p.suffix == ".exr":
                    kind = "ids.exr" if p.name.endswith(".ids.exr") else "image.exr"
                raw_sizes[kind] = raw_sizes.get(kind, 0) + p.stat().st_size
        original_settle(run, done)

    original_image, original_settle = pipeline._Run.on_image, pipeline._Run.settle
    original_mark, original_finalize = Progress.mark_done, pipeline._finalize
    pipeline._Run.on_image = on_image
    pipeline._Run.settle = settle
    Progress.mark_done = timed(lambda t: marks.append(t[1] - t[0]), original_mark)
    pipeline._finalize = timed(lambda t: spans.update(finalize_s=t[1] - t[0]), original_finalize)
    try:
        out = Path(tempfile.mkdtemp(prefix=f"{label}-", dir=tmp))
        print(f"  [{label}: generate() ...]", flush=True)
        t0 = time.perf_counter()
        result = generate(loaded, out, GenerateOptions(workers=2))
        wall = time.perf_counter() - t0
    finally:
        pipeline._Run.on_image, pipeline._Run.settle = original_image, original_settle
        Progress.mark_done, pipeline._finalize = original_mark, original_finalize
    t = result.host_timings
    n = int(t["images"])
    cams = loaded.scenario.cameras
    w, h = cams[0].resolution
    scale = loaded.scenario.render.resolution_scale
    w, h = round(w * scale), round(h * scale)
    dataset = result.path
    by_top: dict[str, int] = {}
    for p in dataset.rglob("*"):
        if p.is_file():
            rel = p.relative_to(dataset).parts
            key = rel[0] if len(rel) > 1 else "tables and metadata"
            by_top[key] = by_top.get(key, 0) + p.stat().st_size
    pngs = sorted((dataset / "frames").rglob("*.png"))
    t0 = time.perf_counter()
    for p in pngs:
        hashlib.sha256(p.read_bytes()).hexdigest()
    sha_s = time.perf_counter() - t0
    print(f"  [{label}: {wall:.1f} s, {n} images at {w}x{h}]", flush=True)
    return {
        "label": label,
        "width": w,
        "height": h,
        "images": n,
        "frames": loaded.scenario.n_frames,
        "cameras": len(cams),
        "wall_s": wall,
        "render_s_per_image": t["render_s"] / n,
        "build_s": t["build_s"],
        "convert_s_per_image": (t["read_exr_s"] + t["write_image_s"] + t["ground_truth_s"]) / n,
        "read_exr_s_per_image": t["read_exr_s"] / n,
        "write_image_s_per_image": t["write_image_s"] / n,
        "ground_truth_s_per_image": t["ground_truth_s"] / n,
        "exr_bytes_per_image": statistics.mean(i["exr"] + i["ids"] for i in images),
        "exr_colour_bytes": statistics.mean(i["exr"] for i in images),
        "exr_ids_bytes": statistics.mean(i["ids"] for i in images),
        "raw_bytes": raw_sizes,
        "png_bytes_per_image": _size(pngs) / len(pngs),
        "dataset_bytes": by_top,
        "mark_done_s": marks,
        "finalize_s": spans.get("finalize_s", 0.0),
        "sha256_mb_per_s": _size(pngs) / 1e6 / max(sha_s, 1e-9),
    }


def progress_json_cost(shards: int, files: int, tmp: Path) -> dict[str, float]:
    """Seconds of one progress.json rewrite holding ``shards`` x ``files`` entries, and its
    bytes (what `Progress._save` writes after every shard)."""
    from mhbench.generate.progress import Progress

    p = Progress(tmp / "progress.json", "0" * 64)
    digest = "0123456789abcdef" * 4
    for s in range(shards):
        p.done[f"frames-{30 * s:06d}"] = {
            f"frames/cam{c % 4}/{30 * s + c // 4:06d}.png": digest for c in range(files)
        }
    t0 = time.perf_counter()
    reps = 5
    for _ in range(reps):
        p._save()
    return {
        "shards": shards,
        "files": files,
        "s": (time.perf_counter() - t0) / reps,
        "bytes": p.path.stat().st_size,
    }


def measure(args: argparse.Namespace) -> dict[str, Any]:
    import ray

    data: dict[str, Any] = {"machine": machine(), "ray": ray.__version__}
    data["load_before"] = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="scaling-model-") as tmpname:
        tmp = Path(tmpname)
        t0 = time.perf_counter()
        ray.init(
            address="local",
            num_cpus=2,
            include_dashboard=False,
            log_to_driver=False,
            _temp_dir=str(tmp / "ray"),
        )
        data["ray_init_s"] = time.perf_counter() - t0
        try:
            jobs = {f"job of {n} frames": shard_job_bytes(n) for n in (300, 3000)}
            data["job_bytes"] = {k: len(v) for k, v in jobs.items()}
            print(f"  [shard job JSON: {data['job_bytes']} bytes]", flush=True)
            data["throughput"] = ray_throughput(jobs, tuple(args.tasks))
            from mhbench.scenario import builtin_path, load_scenario

            data["shards"] = [
                measure_shard(load_scenario(builtin_path("smoke")), tmp, "smoke-160x120"),
                measure_shard(
                    trimmed("paper-five-targets", args.frames, 4.0), tmp, "paper-five-640x480"
                ),
            ]
        finally:
            ray.shutdown()
        data["progress_json"] = [progress_json_cost(s, 120, tmp) for s in (10, 100, 300)]
    data["load_after"] = os.getloadavg()[0]
    return data


# --------------------------------------------------------------------------- the model


def model(m: dict[str, Any], args: argparse.Namespace) -> None:
    big = max(m["shards"], key=lambda s: s["width"] * s["height"])
    per_shard = FRAMES_PER_SHARD * args.cameras  # images a shard task renders
    r = big["render_s_per_image"]  # core-seconds per image (one render thread)
    d = big["convert_s_per_image"]  # driver seconds per image, one thread
    e = big["exr_bytes_per_image"]  # raw EXR bytes a worker writes per image
    p = big["png_bytes_per_image"]  # the dataset's PNG bytes per image
    sha = big["sha256_mb_per_s"] * 1e6
    ray_rate = statistics.median(
        t["per_s"] for t in m["throughput"] if t["payload"] == "job of 300 frames"
    )
    fs, nic = args.fs_gbps * 1e9 / 8, args.nic_gbps * 1e9 / 8
    pj = max(m["progress_json"], key=lambda x: x["shards"])
    # progress.json is rewritten whole after every shard; over a job of S shards it holds
    # S/2 shards on average, so per image (F files a shard): cost per entry x S/2 x F / F
    progress = pj["s"] / (pj["shards"] * pj["files"]) * args.job_shards / 2
    hashing = p / sha  # mark_done hashes every file the shard wrote

    print("\n== measured (this machine) ==")
    rows = []
    for s in m["shards"]:
        px = s["width"] * s["height"]
        rows.append(
            (
                f"{s['label']} ({s['images']} images)",
                f"{s['render_s_per_image']:.3f}",
                f"{1000 * s['convert_s_per_image']:.1f}",
                f"{s['exr_bytes_per_image'] / 1e3:.1f}",
                f"{s['png_bytes_per_image'] / 1e3:.1f}",
                f"{s['exr_bytes_per_image'] / px:.2f}",
                f"{s['png_bytes_per_image'] / px:.2f}",
            )
        )
    table(
        rows,
        (
            "shard",
            "render s/img (1 thread)",
            "driver convert ms/img",
            "raw EXR kB/img",
            "PNG kB/img",
            "EXR B/px",
            "PNG B/px",
        ),
    )
    for s in m["shards"]:
        raw = ", ".join(f"{k} {v / 1e3:.0f} kB" for k, v in sorted(s["raw_bytes"].items()))
        ds = ", ".join(f"{k} {v / 1e3:.0f} kB" for k, v in sorted(s["dataset_bytes"].items()))
        print(f"  {s['label']}: raw folder {raw}")
        print(f"  {s['label']}: dataset {ds}")
        print(
            f"  {s['label']}: convert ms/img read EXR {1000 * s['read_exr_s_per_image']:.1f}, "
            f"write PNG {1000 * s['write_image_s_per_image']:.1f}, ground truth "
            f"{1000 * s['ground_truth_s_per_image']:.1f}; mark_done "
            f"{1000 * statistics.mean(s['mark_done_s']):.1f} ms a shard; finalize "
            f"{s['finalize_s']:.2f} s; sha256 {s['sha256_mb_per_s']:.0f} MB/s"
        )
    rows = [
        (t["payload"], str(t["n"]), f"{t['s']:.2f}", f"{t['per_s']:.0f}") for t in m["throughput"]
    ]
    print(f"  Ray tasks through RayExecutor.map on a 2-CPU local cluster (Ray {m['ray']}):")
    table(rows, ("payload", "tasks", "seconds", "tasks/s"))
    jobs = ", ".join(f"{k} {v / 1e3:.0f} kB" for k, v in m["job_bytes"].items())
    print(f"  a shard's job JSON: {jobs}; ray.init of a local cluster {m['ray_init_s']:.1f} s")
    for x in m["progress_json"]:
        print(
            f"  progress.json of {x['shards']} shards x {x['files']} files: "
            f"{x['bytes'] / 1e6:.2f} MB, rewritten in {1000 * x['s']:.0f} ms"
        )
    print(f"  load: {m['load_before']:.2f} before, {m['load_after']:.2f} after (1-minute average)")

    print(
        f"\n== model: {big['width']}x{big['height']}, {args.cameras} cameras, {args.cores} cores "
        f"a node, one task (one render thread) per core =="
    )
    print(
        "  assumed: rendering scales linearly with cores and nodes (cores like this machine's); "
        f"a shared file system of {args.fs_gbps:g} Gbit/s in all; the driver's network "
        f"{args.nic_gbps:g} Gbit/s each way; Ray's task rate as measured here; progress.json "
        f"at a {args.job_shards}-shard job; the driver's page cache holds what it wrote"
    )
    caps_driver = {  # one driver converts (the local executor's way)
        "render": lambda n: n * args.cores / r,
        "driver CPU": lambda n: 1 / (d + hashing + progress),
        "shared FS": lambda n: fs / (2 * e + p),  # EXR written and read, PNG written
        "driver network": lambda n: nic / max(e, p),  # EXR in, PNG out
        "Ray scheduling": lambda n: ray_rate * per_shard,
    }
    caps_task = {  # each task converts its shard (the Ray executor); raw in the shared folder
        "render": lambda n: n * args.cores / (r + d),
        "driver CPU": lambda n: 1 / (hashing + progress),
        "shared FS": lambda n: fs / (2 * e + 2 * p),  # EXR and PNG written and read back
        "driver network": lambda n: nic / p,  # PNGs read to hash them
        "Ray scheduling": lambda n: ray_rate * per_shard,
    }
    caps_local = {**caps_task, "shared FS": lambda n: fs / (2 * p)}  # raw on the node's disk
    shards_300 = -(-300 // FRAMES_PER_SHARD)
    nodes = [n for n in (1, 2, 3, 5, 10, 20, 50, 100, 200, 500) if n <= args.max_nodes]
    rows = []
    ways = (
        ("driver converts", caps_driver),
        ("task converts", caps_task),
        ("task converts, raw on node disk", caps_local),
    )
    for n in nodes:
        row = [str(n), str(n * args.cores)]
        for _name, caps in ways:
            at = {k: f(n) for k, f in caps.items()}
            least = min(at, key=at.__getitem__)
            row += [f"{at[least]:.1f}", least]
        one = min(
            min(n * args.cores, shards_300) / (r + d),
            *(f(n) for k, f in caps_task.items() if k != "render"),
        )
        rows.append((*row, f"{one:.1f}"))
    heads = [h for name, _ in ways for h in (f"img/s, {name}", "bound by")]
    table(rows, ("nodes", "cores", *heads, "img/s, one 300-frame generate (Ray)"))
    for name, caps in ways:
        fixed = ", ".join(f"{k} {f(1):.0f}" for k, f in caps.items() if k != "render")
        print(f"  caps, images/s, {name}: render {caps['render'](1):.1f} a node; {fixed}")
    limit = 1 / (d + hashing + progress)
    print(
        f"  the converting driver is the limit from {limit * r / args.cores:.1f} nodes on; per "
        f"image it spends {1000 * d:.1f} ms converting, {1000 * hashing:.2f} ms hashing for "
        f"progress.json and {1000 * progress:.2f} ms rewriting it"
    )
    for name, caps in ways[1:]:
        fs_nodes = caps["shared FS"](1) * (r + d) / args.cores
        print(f"  {name}: the shared FS is the limit from {fs_nodes:.0f} nodes")
    print(
        f"  one generate() of a 300-frame scenario has {shards_300} shards: at one CPU a task "
        f"it keeps at most {shards_300} cores busy ({shards_300 / r:.1f} images/s), whatever "
        "the cluster's size"
    )
    images = args.job_shards * per_shard
    print(
        f"  at the end of a {args.job_shards}-shard job ({images} images) the manifest hashes "
        f"{images * p / 1e9:.1f} GB of frames: {images * p / sha:.0f} s at {sha / 1e6:.0f} MB/s "
        f"(plus reading them over the network: {images * p / nic:.0f} s at {args.nic_gbps:g} "
        "Gbit/s)"
    )
    per_frame = m["job_bytes"]["job of 3000 frames"] / 3000
    print(
        f"  a shard's job JSON holds the whole scenario ({per_frame:.0f} B a frame): a "
        f"{args.job_shards}-shard job ships {args.job_shards * per_frame * args.job_shards * 30 / 1e9:.1f} GB "
        "of jobs from the driver"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", type=Path, help="write the measurements to this JSON file")
    parser.add_argument("--measured", type=Path, help="model from this JSON file; measure nothing")
    parser.add_argument("--frames", type=int, default=4, help="frames of paper-five-targets")
    parser.add_argument(
        "--tasks", type=int, nargs="+", default=[200, 1000], help="Ray tasks per run"
    )
    parser.add_argument("--cores", type=int, default=16, help="cores of a node (assumed)")
    parser.add_argument("--cameras", type=int, default=4, help="cameras of the scenario")
    parser.add_argument("--fs-gbps", type=float, default=10.0, help="shared FS, Gbit/s (assumed)")
    parser.add_argument(
        "--nic-gbps", type=float, default=10.0, help="driver's network, Gbit/s (assumed)"
    )
    parser.add_argument("--job-shards", type=int, default=300, help="shards of the job modelled")
    parser.add_argument("--max-nodes", type=int, default=100)
    args = parser.parse_args()
    if args.measured:
        m = json.loads(args.measured.read_text(encoding="utf-8"))
    else:
        print("mhbench scaling model: measuring on this machine")
        m = measure(args)
        if args.save:
            args.save.write_text(json.dumps(m, indent=1), encoding="utf-8")
    for k, v in m["machine"].items():
        print(f"  {k}: {v}")
    model(m, args)


if __name__ == "__main__":
    main()
