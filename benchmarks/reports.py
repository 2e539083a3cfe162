"""How long `mhbench report` takes for one run of 150 frames, 4 cameras, 5 targets.

Run: .venv/bin/python benchmarks/reports.py [--frames 150] [--repeat 3] [--results DIR ...]

Without ``--results`` it writes a synthetic dataset (the real writer, 320x240
frames with the targets drawn as boxes, occlusions in every camera, a dark
spell with two light changes), runs the ``oracle`` tracker on it through the
harness, scores it as ``mhbench eval`` does, then times the report. It prints
the wall time of ``mhbench report`` in a fresh process (imports included)
and of ``build_site`` in this process (warm), min and median over
``--repeat`` builds, each with its CPU time (the build is single-threaded,
so on a busy shared machine CPU time is the closer figure for a quiet one)
and the load average of the machine before it.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from mhbench.camera import Camera
from mhbench.dataset import (
    EVENTS,
    LIGHTING,
    NO_CAMERA,
    NO_TARGET,
    TRAJECTORIES,
    VISIBILITY,
    DatasetWriter,
)
from mhbench.reports.keyframes import box_rectangle
from mhbench.reports.palette import bgr, colour_of

W, H, FPS, N_TARGETS = 320, 240, 15.0, 5
SIZE = np.array([0.5, 0.3, 1.7])  # width, depth, height, metres
DARK = (60, 90)  # frames [start, stop) with insufficient light


def _cameras() -> list[Camera]:
    K = np.array([[260.0, 0.0, (W - 1) / 2], [0.0, 260.0, (H - 1) / 2], [0.0, 0.0, 1.0]])
    corners = [(-2.8, -2.8), (2.8, -2.8), (2.8, 2.8), (-2.8, 2.8)]
    return [
        Camera.look_at((x, y, 2.6), (0.0, 0.0, 0.8), K=K, width=W, height=H, name=f"cam{i}")
        for i, (x, y) in enumerate(corners)
    ]


def _trajectories(n_frames: int) -> pd.DataFrame:
    t = np.arange(n_frames) / FPS
    rows = []
    for k in range(N_TARGETS):
        r, w, phase = 0.6 + 0.3 * k, 0.25 + 0.05 * k, 2 * np.pi * k / N_TARGETS
        x, y = r * np.cos(w * t + phase), r * np.sin(w * t + phase)
        vx, vy = -r * w * np.sin(w * t + phase), r * w * np.cos(w * t + phase)
        yaw = np.arctan2(vy, vx)
        for f in range(n_frames):
            rows.append((f, t[f], k + 1, x[f], y[f], SIZE[2] / 2, x[f], y[f], yaw[f], vx[f], vy[f]))
    df = pd.DataFrame(rows, columns=TRAJECTORIES.column_names[:11])  # frame .. vy
    return df.assign(vz=0.0, width=SIZE[0], depth=SIZE[1], height=SIZE[2])


def _occluded(frame: int, camera: int, target: int) -> bool:
    start = 12 + 25 * (target - 1)
    return camera == (target - 1) % 4 and start <= frame < start + 10


def write_dataset(root: Path, n_frames: int) -> Path:
    """The synthetic dataset of this benchmark at ``root``."""
    import cv2

    cams = _cameras()
    traj = _trajectories(n_frames)
    ids = list(range(1, N_TARGETS + 1))
    vis, light = [], []
    with DatasetWriter(root) as w:
        w.write_scenario_yaml(
            "name: report-bench\nseed: 0\nroom: {size: [6.0, 6.0, 3.0]}\n"
            "tracking_area: {polygon: [[-2, -2], [2, -2], [2, 2], [-2, 2]]}\n"
        )
        w.write_calibration(cams)
        for c, cam in enumerate(cams):
            for f in range(n_frames):
                dark = DARK[0] <= f < DARK[1]
                image = np.full((H, W, 3), 40 if dark else 170, np.uint8)
                for row in traj[traj["frame"] == f].itertuples():
                    centre = np.array([row.x, row.y, row.z])
                    rect = box_rectangle(cam, centre, SIZE, row.yaw)
                    hidden = _occluded(f, c, row.target_id)
                    if rect is None:
                        vis.append((f, cam.name, row.target_id, 0, 0, 0.0, 0.0) + (np.nan,) * 4)
                        continue
                    x0, y0, x1, y1 = (round(v) for v in rect)
                    full = (x1 - x0 + 1) * (y1 - y0 + 1)
                    seen = full // 5 if hidden else full
                    colour = bgr(colour_of(ids, row.target_id))
                    if not hidden:
                        cv2.rectangle(image, (x0, y0), (x1, y1), colour, -1)
                    vis.append(
                        (f, cam.name, row.target_id, seen, full, 1.0, seen / full, x0, y0, x1, y1)
                    )
                w.write_frame(cam.name, f, image // 3 if dark else image)
                level = 0.1 if dark else 1.0
                condition = "insufficient" if dark else "good"
                light.append((f, cam.name, condition, level, 40.0 * level, 0.0))  # 0: no clipping
        visibility = pd.DataFrame(vis, columns=VISIBILITY.column_names)
        events = [
            ("light_change", NO_TARGET, NO_CAMERA, f, f) for f in DARK if 0 < f < n_frames
        ] + [
            ("occlusion", k, f"cam{(k - 1) % 4}", 12 + 25 * (k - 1), 21 + 25 * (k - 1))
            for k in ids
            if 21 + 25 * (k - 1) < n_frames
        ]
        w.write_table("trajectories", traj)
        w.write_table("visibility", visibility)
        w.write_table(
            "lighting",
            pd.DataFrame(light, columns=LIGHTING.column_names),
        )
        w.write_table(
            "events",
            pd.DataFrame(events, columns=EVENTS.column_names),
        )
        w.finalize(
            seed=0, fps=FPS, n_frames=n_frames, blender_version=None, mhbench_version="bench"
        )
    return root


def make_run(dataset: Path, out: Path) -> Path:
    """The oracle (noise 0.05 m, dropout 0.05, swap rate 0.01) on ``dataset``, scored."""
    from mhbench.evaluate import score_predictions, write_score
    from mhbench.harness import run_tracker
    from mhbench.trackers.oracle import OracleTracker

    tracker = OracleTracker(noise_m=0.05, dropout=0.05, swap_rate=0.01, seed=0)
    result = run_tracker(tracker, dataset, out, protocol="oracle")
    write_score(score_predictions(dataset, out / "predictions.csv"), out, "oracle", result)
    return out


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=150)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--results", type=Path, nargs="*", help="time these results instead")
    args = parser.parse_args()
    from mhbench.reports import build_site

    work = Path(tempfile.mkdtemp(prefix="mhbench-report-bench-"))
    if args.results:
        results = list(args.results)
        print(f"results: {', '.join(map(str, results))}")
    else:
        t0 = time.perf_counter()
        ds = write_dataset(work / "report-bench", args.frames)
        make_run(ds, work / "results" / "report-bench")
        results = [work / "results"]
        print(
            f"synthetic run: {args.frames} frames, 4 cameras {W}x{H}, {N_TARGETS} targets "
            f"(made in {time.perf_counter() - t0:.1f} s) in {work}"
        )
    exe = Path(sys.executable).parent / "mhbench"
    print(_load())
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    subprocess.run(
        [str(exe), "report", *map(str, results), "-o", str(work / "site-cli")],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    print(f"mhbench report, fresh process: {wall:.2f} s wall, {cpu:.2f} s CPU")
    build_site(results, work / "site-warm")  # imports and font cache
    walls, cpus = [], []
    for i in range(args.repeat):
        print(_load())
        t0, c0 = time.perf_counter(), time.process_time()
        build_site(results, work / f"site-{i}")
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    print(
        f"build_site, warm, {args.repeat} builds: wall min {min(walls):.2f} s, median "
        f"{statistics.median(walls):.2f} s; CPU min {min(cpus):.2f} s, median "
        f"{statistics.median(cpus):.2f} s"
    )


if __name__ == "__main__":
    main()
