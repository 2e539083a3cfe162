"""End to end: render tiny scenes with Blender for real and check the ground truth is exact."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from mot_reader import MOTMETRICS_WARNING, assert_perfect, loadtxt, score_ground_truth
from mvdet_reader import DIGITS, assert_foot_in_box, imagecoord, read_mvdet

from mhbench.dataset import Dataset, verify_dataset
from mhbench.errors import MhbenchError
from mhbench.export import export_dataset
from mhbench.export.mot import BENCHMARK, SPLIT
from mhbench.generate import GenerateOptions, generate
from mhbench.scenario import builtin_path, load_scenario

pytestmark = pytest.mark.e2e
pytest.importorskip("bpy")

ZERO_ERROR = Path(__file__).parent / "scenarios" / "good" / "zero-error.yaml"


def _files(root: Path) -> dict[str, bytes]:
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


@pytest.fixture(scope="module")
def zero_error(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("zero-error")
    result = generate(load_scenario(ZERO_ERROR), out, GenerateOptions(workers=1))
    assert result.complete
    return result.path


def test_generated_dataset_verifies(zero_error: Path) -> None:
    report = verify_dataset(zero_error)
    assert report.ok, str(report)
    ds = Dataset.open(zero_error)
    assert ds.n_frames == 9 and [c.name for c in ds.cameras] == ["cam0", "cam1", "cam2"]
    assert len(ds.trajectories()) == 2 * 9


def _box_outline(row) -> np.ndarray:
    """Points along the 12 edges of a target's box (dense, so distortion bends them right)."""
    c, s = np.cos(row.yaw), np.sin(row.yaw)
    dx, dy = row.depth / 2, row.width / 2
    corners = []
    for ex, ey in ((dx, dy), (dx, -dy), (-dx, -dy), (-dx, dy)):
        x = row.foot_x + c * ex - s * ey
        y = row.foot_y + s * ex + c * ey
        corners += [(x, y, 0.0), (x, y, row.height)]
    corners = np.array(corners)
    t = np.linspace(0, 1, 40)[:, None]
    return np.concatenate([a + t * (b - a) for a in corners for b in corners])


def test_instance_masks_match_the_projected_box_model(zero_error: Path) -> None:
    ds = Dataset.open(zero_error)
    traj = ds.trajectories().set_index(["frame", "target_id"])
    vis = ds.visibility()
    full = vis[(vis.visible_fraction > 0.999) & (vis.in_frame_fraction == 1.0)]
    assert len(full) >= 20
    worst = 0.0
    for row in full.itertuples():
        cam = ds.camera(row.camera)
        mask = cv2.imread(
            str(zero_error / f"extras/instances/{row.camera}/{row.frame:06d}.png"),
            cv2.IMREAD_UNCHANGED,
        )
        ys, xs = np.nonzero(mask == row.target_id + 1)
        t = traj.loc[(row.frame, row.target_id)]
        uv = cam.project(_box_outline(t))
        model = (uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max())
        # The mask's pixels are squares: its bbox spans their outer edges.
        got = (xs.min() - 0.5, ys.min() - 0.5, xs.max() + 0.5, ys.max() + 0.5)
        worst = max(worst, *(abs(a - b) for a, b in zip(got, model, strict=True)))
        # The projected centre of the box lies inside the target's mask.
        u, v = cam.project(np.array([t.x, t.y, t.z]))
        assert mask[round(v), round(u)] == row.target_id + 1
    assert worst <= 1.0, f"mask bbox differs from the projected box by {worst:.2f} px"


MARKER_WINDOW = 6
"""Half-size (px) of the window a marker is measured in (markers are 1-3 px in radius)."""


def _marker_light(image: np.ndarray, u: float, v: float) -> tuple[np.ndarray, float] | None:
    """The centroid (u, v) and weight of the marker light in a BGR ``image`` around its
    expected spot ``(u, v)``: linear red (proportional to how much of a pixel the marker
    covers) above the window's median; None where the window leaves the image."""
    r, cu, cv_ = MARKER_WINDOW, round(u), round(v)
    if not (r <= cu < image.shape[1] - r and r <= cv_ < image.shape[0] - r):
        return None
    red = image[cv_ - r : cv_ + r + 1, cu - r : cu + r + 1, 2].astype(np.float64) / 255.0
    linear = np.where(red <= 0.04045, red / 12.92, ((red + 0.055) / 1.055) ** 2.4)
    w = np.clip(linear - np.median(linear), 0, None)
    ys, xs = np.mgrid[cv_ - r : cv_ + r + 1, cu - r : cu + r + 1]
    return np.array([(w * xs).sum(), (w * ys).sum()]) / max(w.sum(), 1e-12), float(w.sum())


def _near_human(mask: np.ndarray, u: float, v: float, margin: int = 0) -> bool:
    """A human of the instance ``mask`` in the marker window around ``(u, v)``, widened
    by ``margin`` px."""
    r, cu, cv_ = MARKER_WINDOW + margin, round(u), round(v)
    return bool(mask[max(cv_ - r, 0) : cv_ + r + 1, max(cu - r, 0) : cu + r + 1].any())


def test_markers_render_where_calibration_projects_them(zero_error: Path) -> None:
    ds = Dataset.open(zero_error)
    markers = load_scenario(ZERO_ERROR).scenario.markers
    errors = []
    for cam in ds.cameras:
        image = ds.read_frame(cam.name, 0)
        humans = cv2.imread(
            str(zero_error / f"extras/instances/{cam.name}/000000.png"), cv2.IMREAD_UNCHANGED
        )
        for m in markers:
            u, v = cam.project(np.array(m.position))
            light = _marker_light(image, u, v)
            if light is None or _near_human(humans, u, v):
                continue  # outside, or behind or next to a human in this view
            centroid, weight = light
            assert weight > 2, f"{cam.name}: no marker at ({u:.1f}, {v:.1f})"
            errors.append(float(np.hypot(*(centroid - (u, v)))))
    assert len(errors) >= 5
    assert max(errors) <= 0.5, errors


@pytest.mark.filterwarnings(MOTMETRICS_WARNING)
def test_export_of_the_render_reads_as_the_loaders_read_it(
    zero_error: Path, tmp_path: Path
) -> None:
    """Issue 16: the rendered zero-error dataset (cam2 distorted) exported to WILDTRACK and
    MultiviewX (--grid auto) reads back by MVDet's rules (tests/mvdet_reader.py): names,
    counts, units, grid ids, the markers' light in the undistorted frames where K and the
    extrinsics alone project them, every annotated foot projected so in its box in every
    view where the target is visible, -1 where not, gt.txt; and to
    MOTChallenge, read by py-motmetrics and scored by TrackEval 1.3.0 as perfect."""
    ds = Dataset.open(zero_error)
    cameras, n = ds.cameras, ds.n_frames
    markers = load_scenario(ZERO_ERROR).scenario.markers
    traj = ds.trajectories().set_index(["frame", "target_id"])
    vis = ds.visibility().set_index(["frame", "camera", "target_id"])
    for layout, unit, names in (("wildtrack", 100.0, "CVLab"), ("multiviewx", 1.0, "Camera")):
        out = export_dataset(zero_error, layout, tmp_path / layout, grid="auto")
        got = read_mvdet(out, layout)
        info, shift = got["info"], np.array(got["info"]["world_shift_m"])
        image_digits, annotation_digits = DIGITS[layout]
        assert sorted(os.listdir(out / "Image_subsets")) == ["C1", "C2", "C3"]
        errors, moved = [], 0.0
        for c, cam in enumerate(cameras):
            assert [p.name for p in got["images"][c].values()] == [
                f"{f:0{image_digits}d}.png" for f in range(n)
            ]
            np.testing.assert_allclose(got["K"][c], cam.K, rtol=0, atol=1e-12)
            centre = -got["Rt"][c][:, :3].T @ got["Rt"][c][:, 3]  # export units
            np.testing.assert_allclose(centre, (cam.center - shift) * unit, atol=1e-4 * unit)
            # the frames are undistorted: each marker's light is where K [R|t] alone puts it
            image = cv2.imread(str(got["images"][c][0]))
            assert image.shape == (cam.height, cam.width, 3)
            humans = cv2.imread(
                str(zero_error / f"extras/instances/{cam.name}/000000.png"), cv2.IMREAD_UNCHANGED
            )
            for m in markers:
                rendered = cam.project(np.array(m.position))  # with the lens distortion
                p = got["K"][c] @ got["Rt"][c] @ [*(np.array(m.position) - shift) * unit, 1.0]
                uv, shifted = p[:2] / p[2], float(np.linalg.norm(rendered - p[:2] / p[2]))
                light = _marker_light(image, *uv)
                if light is None or _near_human(humans, *rendered, margin=math.ceil(shifted)):
                    continue  # the mask is of the rendered frame: its window, widened
                errors.append(float(np.linalg.norm(light[0] - uv)))
                moved = max(moved, shifted)
        assert len(errors) >= 5 and max(errors) <= 0.5, errors
        assert moved > 2.0, "cam2's distortion must move a marker"
        assert sorted(got["annotations"]) == list(range(n))
        assert sorted(os.listdir(out / "annotations_positions")) == [
            f"{f:0{annotation_digits}d}.json" for f in range(n)
        ]
        assert got["names"] == [f"{names}{i}" for i in (1, 2, 3)]
        assert (info["unit"], info["units_per_metre"]) == (("cm", 100) if unit == 100 else ("m", 1))
        assert info["grid"]["chosen"].startswith("auto") and info["grid"]["cell_m"] == 0.025
        assert info["left_out_off_grid"] == 0
        assert [c["resampled"] for c in info["cameras"]] == [False, False, True]
        if layout == "multiviewx":
            assert info["grid"]["origin_m"] == [0.0, 0.0], "MultiviewX has no grid offset"
        boxes = 0
        for f, people in got["annotations"].items():
            assert [p["personID"] for p in people] == [1, 7], f
            for p in people:
                row = traj.loc[(f, p["personID"])]
                foot = got["floor"](p["positionID"])  # export units
                true = (np.array([row.foot_x, row.foot_y]) - shift[:2]) * unit
                assert np.all(np.abs(foot - true) <= 0.0125 * unit + 1e-9), (layout, f, p)
                assert [v["viewNum"] for v in p["views"]] == [0, 1, 2]
                for c, cam in enumerate(cameras):
                    box, what = p["views"][c], (layout, f, p["personID"], cam.name)
                    visible = vis.loc[(f, cam.name, p["personID"]), "visible_px"] > 0
                    assert got["seen"](p, c) == visible, what
                    if not visible:
                        assert [box[k] for k in ("xmin", "ymin", "xmax", "ymax")] == [-1] * 4
                        continue
                    uv = imagecoord(foot, got["K"][c], got["Rt"][c])
                    assert_foot_in_box(box, uv, cam.width, cam.height, what)
                    boxes += 1
        assert boxes == int((vis["visible_px"] > 0).sum()) >= 40
        np.testing.assert_array_equal(np.loadtxt(out / "gt.txt", dtype=np.int64), got["gt"])
        assert len(got["gt"]) == 2 * n  # both targets seen in every frame

    out = export_dataset(zero_error, "mot", tmp_path / "mot")
    gt_folder = out / "gt" / "mot_challenge"
    seqs = [f"zero-error-{c.name}" for c in cameras]
    lines = 0
    for cam, seq in zip(cameras, seqs, strict=True):
        gt = loadtxt(gt_folder / f"{BENCHMARK}-{SPLIT}" / seq / "gt" / "gt.txt")
        rows = vis.xs(cam.name, level="camera")
        rows = rows[(rows["in_frame_fraction"] > 0) | (rows["visible_px"] > 0)]
        assert sorted(gt.index) == sorted((f + 1, t + 1) for f, t in rows.index), seq
        assert (gt["ClassId"] == 1).all() and (gt["X"] >= 0).all() and (gt["Y"] >= 0).all()
        assert (gt["X"] + gt["Width"] <= cam.width).all() and (
            gt["Y"] + gt["Height"] <= cam.height
        ).all()
        lines += len(gt)
    data, scores = score_ground_truth(gt_folder, tmp_path / "trackers", seqs)
    assert data.seq_list == seqs and data.seq_lengths == dict.fromkeys(seqs, n)
    assert_perfect(scores, seqs)
    assert scores["COMBINED_SEQ"]["pedestrian"]["CLEAR"]["CLR_TP"] == lines == 3 * 2 * n


LONG = (
    "extends: smoke\nname: long\nduration_s: 5\n"
    "cameras:\n"
    "  - name: cam0\n    resolution: [40, 30]\n"
    "    intrinsics: {type: pinhole, fx: 26.3, fy: 26.2, cx: 20.1, cy: 14.8}\n"
    "    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "  - name: cam1\n    resolution: [40, 30]\n"
    "    intrinsics: {type: pinhole, fx: 25.7, fy: 26.9, cx: 19.4, cy: 15.3}\n"
    "    distortion: [-0.2, 0.04, 0.0, 0.0, 0.0]\n"
    "    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "render: {samples: 2, sensor_noise: {sigma: 2.0}}\n"
)
"""75 frames (3 shards) of two tiny cameras, one distorted, with sensor noise."""


@pytest.fixture(scope="module")
def long_scenario(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("long")
    path = folder / "long.yaml"
    path.write_text(LONG, encoding="utf-8")
    result = generate(load_scenario(path), folder / "one-worker", GenerateOptions(workers=1))
    assert result.complete and result.shards_total == 3
    return path, result.path


def test_same_result_with_more_workers(long_scenario: tuple[Path, Path], tmp_path: Path) -> None:
    path, reference = long_scenario
    result = generate(load_scenario(path), tmp_path, GenerateOptions(workers=2))
    assert _files(result.path) == _files(reference)


def test_resume_after_sigkill_gives_the_same_bytes(
    long_scenario: tuple[Path, Path], tmp_path: Path
) -> None:
    path, reference = long_scenario
    cmd = [sys.executable, "-m", "mhbench.cli", "generate", str(path), "-o", str(tmp_path)]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    progress = tmp_path / ".long.generating" / "progress.json"
    deadline = time.monotonic() + 120
    while not progress.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the run finished before it could be interrupted"
    os.killpg(proc.pid, signal.SIGKILL)  # the generator and its Blender workers
    proc.wait()
    assert not (tmp_path / "long").exists()
    out = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, check=True)
    assert "kept 1 of 3 shards" in out.stdout or "kept 2 of 3 shards" in out.stdout, out.stdout
    assert _files(tmp_path / "long") == _files(reference)
    assert not (tmp_path / ".long.generating").exists()


@pytest.fixture(scope="module")
def smoke(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("smoke")
    return generate(load_scenario(builtin_path("smoke")), out, GenerateOptions()).path


def test_full_silhouette_agrees_with_a_solo_render(smoke: Path, tmp_path: Path) -> None:
    both = Dataset.open(smoke).visibility()
    smoke = load_scenario(builtin_path("smoke"))
    for keep in smoke.scenario.humans:
        solo_scenario = smoke.scenario.model_copy(
            update={"humans": [keep], "name": f"solo-{keep.id}"}
        )
        solo_loaded = type(smoke)(solo_scenario, smoke.source, smoke.base_dir)
        solo = Dataset.open(
            generate(solo_loaded, tmp_path / "solo", GenerateOptions()).path
        ).visibility()
        merged = both[both.target_id == keep.id].merge(
            solo, on=["frame", "camera", "target_id"], suffixes=("", "_solo")
        )
        assert len(merged) == 2 * 15
        rel = np.abs(merged.visible_px_solo - merged.full_px) / merged.full_px
        assert rel.max() <= 0.02, rel.describe()


def test_workbench_preview_has_the_same_ground_truth(smoke: Path, tmp_path: Path) -> None:
    result = generate(
        load_scenario(builtin_path("smoke")), tmp_path, GenerateOptions(engine="workbench")
    )
    assert verify_dataset(result.path).ok
    cycles, preview = Dataset.open(smoke), Dataset.open(result.path)
    a, b = cycles.visibility(), preview.visibility()
    assert (a[["frame", "camera", "target_id"]] == b[["frame", "camera", "target_id"]]).all().all()
    for column in ("visible_px", "full_px"):  # one pass index per pixel in both engines
        rel = np.abs(a[column] - b[column]) / a["full_px"]
        assert rel.max() <= 0.03, column
    assert (cycles.trajectories() == preview.trajectories()).all().all()
    assert not np.array_equal(cycles.read_frame("cam0", 3), preview.read_frame("cam0", 3))


def test_light_changes_show_in_mean_v_and_labels(tmp_path: Path) -> None:
    scenario = tmp_path / "light.yaml"
    scenario.write_text(
        "extends: paper-light-change\nname: light\n"
        "cameras:\n  - name: cam0\n    resolution: [80, 60]\n"
        "    intrinsics: {type: pinhole, fx: 52.6, fy: 52.4, cx: 40.1, cy: 29.8}\n"
        "    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
        "render: {samples: 2}\noutputs: {background: false}\n",
        encoding="utf-8",
    )
    ds = Dataset.open(generate(load_scenario(scenario), tmp_path, GenerateOptions(workers=2)).path)
    light = ds.lighting().set_index("frame")
    cond = light["condition"]
    # Switch-off 5-7 s and over-exposure 11-13 s at 15 fps.
    expected = np.array(["good"] * 300, dtype=object)
    expected[75:105] = "insufficient"
    expected[165:195] = "saturated"
    assert (cond.to_numpy() == expected).all()
    v = light["mean_v"]
    assert v[75] < 0.5 * v[74] and v[105] > 2 * v[104]
    assert v[165] > 1.2 * v[164] and v[195] < v[194] / 1.2
    changes = ds.events().query("kind == 'light_change'")["start_frame"].tolist()
    assert changes == [75, 105, 165, 195]


def test_frames_option_renders_part_then_resume_finishes(
    long_scenario: tuple[Path, Path], tmp_path: Path
) -> None:
    path, reference = long_scenario
    loaded = load_scenario(path)
    part = generate(loaded, tmp_path, GenerateOptions(frames=(0, 30)))
    assert not part.complete and (part.shards_done, part.shards_total) == (1, 3)
    assert not (tmp_path / "long").exists()
    # what a SIGKILL in the middle of a write leaves behind: atomic_path's temporaries
    staging = tmp_path / ".long.generating" / "dataset"
    (staging / "frames" / "cam0" / ".000031.tmp-1a2b3c4d.png").write_bytes(b"\x89PNG half")
    (staging / ".scenario.tmp-0badf00d.yaml").write_text("name: lo")
    rest = generate(loaded, tmp_path, GenerateOptions(resume=True))
    assert rest.complete and rest.shards_kept == 1
    assert _files(rest.path) == _files(reference)


def test_a_crashing_worker_fails_its_shard_only(
    long_scenario: tuple[Path, Path], tmp_path: Path
) -> None:
    path, reference = long_scenario
    # A stand-in "Blender executable": runs the real worker script by path (as
    # `blender --python worker.py -- JOB` would), but crashes on the middle shard.
    blender = tmp_path / "blender"
    blender.write_text(
        "#!/bin/sh\n"
        "for last; do :; done\n"
        'case "$last" in *frames-000030*) echo "simulated crash" >&2; exit 3;; esac\n'
        'while [ "$1" != "--python" ]; do shift; done\n'
        f'exec {sys.executable} "$2" -- "$last"\n',
        encoding="utf-8",
    )
    blender.chmod(0o755)
    loaded = load_scenario(path)
    with pytest.raises(MhbenchError) as info:
        generate(loaded, tmp_path, GenerateOptions(workers=2, blender=blender))
    message = str(info.value)
    assert "1 of 3 shards failed" in message and "frames-000030: exit status 3" in message
    log = tmp_path / ".long.generating" / "logs" / "frames-000030.log"
    assert f"Blender log {log}" in message and "simulated crash" in log.read_text()
    assert "--resume" in message
    progress = json.loads((tmp_path / ".long.generating" / "progress.json").read_text())
    assert sorted(progress["done"]) == ["frames-000000", "frames-000060"]
    assert list(progress["failed"]) == ["frames-000030"]
    result = generate(loaded, tmp_path, GenerateOptions(resume=True))
    assert result.shards_kept == 2
    assert _files(result.path) == _files(reference)


@pytest.mark.filterwarnings(MOTMETRICS_WARNING)
def test_export_of_the_builtin_smoke_reads_as_the_loaders_read_it(
    smoke: Path, tmp_path: Path
) -> None:
    """Issue 16, on a built-in scenario: the rendered smoke dataset in each format, read by
    the loaders' rules: every annotated foot in its box in every view where the person is
    visible, -1 boxes elsewhere, MVDet's gt.txt; the MOT export scored perfect by
    TrackEval 1.3.0 and read by py-motmetrics."""
    ds = Dataset.open(smoke)
    vis = ds.visibility().set_index(["frame", "camera", "target_id"])
    for layout in ("wildtrack", "multiviewx"):
        got = read_mvdet(export_dataset(smoke, layout, tmp_path / layout), layout)
        assert sorted(got["annotations"]) == list(range(ds.n_frames))
        boxes = 0
        for f, people in got["annotations"].items():
            for p in people:
                for c, cam in enumerate(ds.cameras):
                    box, what = p["views"][c], (layout, f, p["personID"], cam.name)
                    if vis.loc[(f, cam.name, p["personID"]), "visible_px"] == 0:
                        assert [box[k] for k in ("xmin", "ymin", "xmax", "ymax")] == [-1] * 4
                        continue
                    uv = imagecoord(got["floor"](p["positionID"]), got["K"][c], got["Rt"][c])
                    assert_foot_in_box(box, uv, cam.width, cam.height, what)
                    boxes += 1
        assert boxes == int((vis["visible_px"] > 0).sum()) > 0, layout
        gt_txt = np.loadtxt(tmp_path / layout / "gt.txt", dtype=np.int64).reshape(-1, 3)
        np.testing.assert_array_equal(gt_txt, got["gt"])
    gt_folder = export_dataset(smoke, "mot", tmp_path / "mot") / "gt" / "mot_challenge"
    seqs = [f"smoke-{c.name}" for c in ds.cameras]
    lines = sum(
        len(loadtxt(gt_folder / f"{BENCHMARK}-{SPLIT}" / s / "gt" / "gt.txt")) for s in seqs
    )
    data, scores = score_ground_truth(gt_folder, tmp_path / "trackers", seqs)
    assert data.seq_lengths == dict.fromkeys(seqs, ds.n_frames)
    assert_perfect(scores, seqs)
    assert scores["COMBINED_SEQ"]["pedestrian"]["CLEAR"]["CLR_TP"] == lines > 0


def test_smoke_renders_and_verifies(smoke: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mhbench.cli import main

    assert main(["verify", str(smoke)]) == 0
    assert capsys.readouterr().out.strip() == f"ok: {smoke}"
    ds = Dataset.open(smoke)
    assert (ds.n_frames, len(ds.cameras), len(ds.trajectories())) == (15, 2, 30)
    assert sorted(p.stem for p in (smoke / "background" / "cam0").iterdir()) == ["good"]


def test_depth_is_the_distance_along_the_optical_axis(zero_error: Path) -> None:
    import OpenEXR

    ds = Dataset.open(zero_error)
    markers = load_scenario(ZERO_ERROR).scenario.markers
    checked = 0
    for cam in ds.cameras[:2]:  # pinhole cameras: no resampling of the depth
        with OpenEXR.File(str(zero_error / f"extras/depth/{cam.name}/000000.exr")) as f:
            depth = f.channels()["Z"].pixels
        assert depth.shape == (cam.height, cam.width)
        for m in markers:
            centre = np.array(m.position)
            u, v = cam.project(centre)
            if not (0 <= u < cam.width and 0 <= v < cam.height):
                continue
            z = cam.to_camera(centre)[2]
            got = depth[round(v), round(u)]
            if got < z - 2 * m.radius_m or got > z:  # another surface (a human) in front
                continue
            assert abs(got - (z - m.radius_m)) < 0.02, (cam.name, got, z)
            checked += 1
    assert checked >= 2


def test_textures_and_mannequins_render(tmp_path: Path) -> None:
    """Image textures (floor and a human) and a walking mannequin go through Blender."""
    texture = np.zeros((64, 64, 3), dtype=np.uint8)
    texture[::8] = 255
    texture[:, ::8] = (0, 0, 255)
    cv2.imwrite(str(tmp_path / "grid.png"), texture)
    scenario = tmp_path / "textured.yaml"
    scenario.write_text(
        "extends: smoke\nname: textured\nduration_s: 0.2\n"
        "room: {floor: {type: texture, path: grid.png, tile_m: 0.5}}\n"
        "humans:\n"
        "  - id: 1\n    body: {type: mannequin}\n    appearance: {texture: grid.png}\n"
        "    motion: {type: path, waypoints: [{position: [-0.5, 0]}, {position: [0.5, 0]}]}\n"
        "render: {samples: 2}\n",
        encoding="utf-8",
    )
    ds = Dataset.open(generate(load_scenario(scenario), tmp_path / "out", GenerateOptions()).path)
    frame = ds.read_frame("cam0", 2).astype(np.int32)
    red_lines = (frame[..., 2] > 100) & (frame[..., 0] < 60)  # the texture's red grid
    assert red_lines.sum() > 100
    vis = ds.visibility()
    assert (vis["visible_px"] > 100).all()


def test_resume_never_mixes_in_another_scenarios_work(
    long_scenario: tuple[Path, Path], tmp_path: Path
) -> None:
    path, _ = long_scenario
    loaded = load_scenario(path)
    generate(loaded, tmp_path, GenerateOptions(frames=(0, 30)))
    changed = type(loaded)(
        loaded.scenario.model_copy(update={"seed": 99}), loaded.source, loaded.base_dir
    )
    result = generate(changed, tmp_path, GenerateOptions(resume=True, frames=(0, 30)))
    assert result.shards_kept == 0  # the first run's shard was for another scenario


def test_a_sweep_writes_one_dataset_per_variant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mhbench.cli import main

    scenario = tmp_path / "sweep.yaml"
    scenario.write_text(
        LONG.replace("duration_s: 5", "duration_s: 0.4") + "sweep: {n_humans: [1, 2]}\n",
        encoding="utf-8",
    )
    assert main(["generate", str(scenario), "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "wrote" in out and out.count("wrote") == 2
    for name, n in (("long-n1", 1), ("long-n2", 2)):
        ds = Dataset.open(tmp_path / "out" / name)
        assert ds.trajectories()["target_id"].nunique() == n


CROWD = (
    "extends: smoke\nname: crowd\nduration_s: 12\n"
    "cameras:\n"
    "  - name: cam0\n    resolution: [48, 36]\n"
    "    intrinsics: {type: pinhole, fx: 31.6, fy: 31.5, cx: 24.2, cy: 18.1}\n"
    "    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "  - name: cam1\n    resolution: [48, 36]\n"
    "    intrinsics: {type: pinhole, fx: 31.4, fy: 31.6, cx: 23.8, cy: 17.9}\n"
    "    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "humans:\n"
    + "".join(
        f"  - {{id: {i}, body: {{type: box}}, appearance: {{upper: '{c}', lower: '#3b3b3b'}},"
        " motion: {type: wander, speed_mps: 1.0}}\n"
        for i, c in ((1, "#b22222"), (2, "#2e8b57"), (3, "#4169e1"))
    )
    + "render: {engine: workbench}\n"
)
"""Three boxes wandering for 180 frames past two tiny cameras: occlusions and many samples."""


@pytest.fixture(scope="module")
def crowd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("crowd")
    (folder / "crowd.yaml").write_text(CROWD, encoding="utf-8")
    return generate(load_scenario(folder / "crowd.yaml"), folder, GenerateOptions()).path


def test_oracle_with_5cm_noise_scores_as_it_should(crowd: Path, tmp_path: Path) -> None:
    from mhbench.cli import main

    args = ["eval", str(crowd), "--tracker", "oracle", "--param", "noise_m=0.05", "--no-report"]
    assert main([*args, "-o", str(tmp_path)]) == 0
    results = json.loads((tmp_path / crowd.name / "results.json").read_text())
    overall = results["axis_errors"]["overall"]
    assert overall["x"]["n"] == 540  # 180 frames x 3 targets
    for axis in "xyz":
        assert abs(overall[axis]["std"] - 0.05) < 0.005, (axis, overall[axis]["std"])
    assert results["clear"]["mota"] > 0.99


def test_occlusion_events_are_the_union_of_the_per_camera_intervals(crowd: Path) -> None:
    from mhbench.metrics import occlusion_events

    ds = Dataset.open(crowd)
    per_camera = ds.events().query("kind == 'occlusion'")
    assert len(per_camera) > 0
    expected = set()
    for target, rows in per_camera.groupby("target_id"):
        frames = set()
        for a, b in zip(rows["start_frame"], rows["end_frame"], strict=True):
            frames |= set(range(a, b + 1))
        expected |= {(int(target), f) for f in frames}
    got = {(t, f) for t, a, b, _ in occlusion_events(ds.visibility()) for f in range(a, b + 1)}
    assert got == expected
