"""Tests of the dataset folder format: writer, reader, verifier (no Blender)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tiny_dataset import (
    CAMERA_NAMES,
    FPS,
    N_FRAMES,
    SCENARIO_TEXT,
    H,
    W,
    make_cameras,
    make_image,
    make_tables,
    write_dataset,
)

from mhbench.dataset import (
    EVENTS,
    FORMAT_VERSION,
    LIGHTING,
    NO_CAMERA,
    NO_TARGET,
    PREDICTIONS,
    TABLES,
    TRAJECTORIES,
    VISIBILITY,
    Dataset,
    DatasetWriter,
    MultiViewFrame,
    read_predictions,
    verify_dataset,
    write_predictions,
)
from mhbench.dataset.atomic import AtomicDirectory, atomic_path, atomic_write_bytes
from mhbench.dataset.tableio import format_csv, parse_csv, validate_dataframe
from mhbench.errors import MhbenchError, UserInputError


@pytest.fixture
def dataset_root(tmp_path: Path) -> Path:
    root = tmp_path / "ds"
    write_dataset(root)
    return root


def all_files(root: Path) -> dict[str, bytes]:
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


# ----------------------------------------------------------------- round trip


def test_round_trip_tables(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    written = write_dataset(root)
    ds = Dataset.open(root)
    for name, getter in [
        ("trajectories", ds.trajectories),
        ("visibility", ds.visibility),
        ("lighting", ds.lighting),
        ("events", ds.events),
    ]:
        table = getter()
        schema = TABLES[name]
        assert list(table.columns) == list(schema.column_names)
        assert {c: str(t) for c, t in table.dtypes.items()} == schema.dtypes
        pd.testing.assert_frame_equal(table, written[name])
        # rows come back sorted by the key, whatever order they were given in
        assert table.equals(
            table.sort_values(list(schema.key), kind="mergesort", ignore_index=True)
        )
    # floats survive exactly, NaN included
    source = make_tables()["trajectories"].sort_values(["frame", "target_id"], ignore_index=True)
    assert np.array_equal(ds.trajectories()["yaw"].to_numpy(), source["yaw"].to_numpy())
    vis = ds.visibility()
    assert vis["bbox_x0"].isna().sum() == 1
    events = ds.events()
    assert events.loc[events.kind == "light_change", "target_id"].tolist() == [NO_TARGET]
    assert events.loc[events.kind == "light_change", "camera"].tolist() == [NO_CAMERA]


def test_round_trip_frames_and_cameras(dataset_root: Path) -> None:
    ds = Dataset.open(dataset_root)
    assert ds.fps == FPS and ds.n_frames == N_FRAMES
    assert ds.camera_names == CAMERA_NAMES
    assert list(ds.cameras) == make_cameras()
    assert ds.camera("cam1") == make_cameras()[1]
    for c, cam in enumerate(CAMERA_NAMES):
        assert ds.frame_path(cam, 2) == dataset_root / "frames" / cam / "000002.png"
        for f, image in enumerate(ds.frames(cam)):
            assert image.dtype == np.uint8 and image.shape == (H, W, 3)
            assert np.array_equal(image, make_image(c, f))
        assert np.array_equal(ds.background(cam, "on"), make_image(c, 50))
        assert ds.background_states(cam) == ("off", "on")
    views = list(ds.multiview_frames())
    assert [v.index for v in views] == [0, 1, 2]
    assert [v.time for v in views] == [0.0, 0.1, 0.2]
    assert all(isinstance(v, MultiViewFrame) and v.camera_names == CAMERA_NAMES for v in views)
    assert np.array_equal(views[1].images["cam1"], make_image(1, 1))
    assert [v.index for v in ds.multiview_frames(start=1, stop=2)] == [1]


def test_manifest_contents(dataset_root: Path) -> None:
    manifest = json.loads((dataset_root / "manifest.json").read_text())
    assert FORMAT_VERSION == "1.3"  # what this reader reads; a CPU dataset is written as 1.2
    assert manifest["format_version"] == "1.2"
    assert manifest["initial_plate"] == "on" and manifest["sealed"] is False
    assert manifest["cameras"] == list(CAMERA_NAMES)
    assert manifest["fps"] == FPS and manifest["n_frames"] == N_FRAMES and manifest["seed"] == 7
    assert list(manifest["files"]) == sorted(manifest["files"])
    assert set(manifest["files"]) == set(all_files(dataset_root)) - {"manifest.json"}
    assert "frames/cam1/000002.png" in manifest["files"]


def test_csv_text_conventions(dataset_root: Path) -> None:
    text = (dataset_root / "ground_truth" / "events.csv").read_bytes()
    assert b"\r" not in text
    assert text.decode().splitlines() == [
        "kind,target_id,camera,start_frame,end_frame",
        "entry,1,,0,0",
        "occlusion,2,cam1,1,1",
        "light_change,-1,,2,2",
    ]
    vis = (dataset_root / "ground_truth" / "visibility.csv").read_text().splitlines()
    assert "1,cam1,2,0,50,1.0,0.0,nan,nan,nan,nan" in vis
    traj = (dataset_root / "ground_truth" / "trajectories.csv").read_text().splitlines()
    assert traj[1].startswith("0,0.0,1,1.0,-0.2,")


def test_import_does_not_load_cv2() -> None:
    import subprocess

    code = "import sys, mhbench.dataset; print('cv2' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ---------------------------------------------------------------- determinism


def test_same_data_gives_identical_bytes(tmp_path: Path) -> None:
    write_dataset(tmp_path / "a")
    write_dataset(tmp_path / "b")
    a, b = all_files(tmp_path / "a"), all_files(tmp_path / "b")
    assert sorted(a) == sorted(b)
    for rel in a:
        assert a[rel] == b[rel], rel


# ----------------------------------------------------------------- atomicity


def test_failed_frame_encoding_leaves_no_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    w = DatasetWriter(tmp_path / "ds")
    w.write_frame("cam0", 0, make_image(0, 0))
    before = w.frame_path("cam0", 0).read_bytes()

    def broken_encoder(image: np.ndarray, what: str = "") -> bytes:
        raise RuntimeError("encoder died")

    monkeypatch.setattr("mhbench.dataset.writer.encode_png", broken_encoder)
    with pytest.raises(RuntimeError, match="encoder died"):
        w.write_frame("cam0", 1, make_image(0, 1))
    with pytest.raises(RuntimeError, match="encoder died"):
        w.write_frame("cam0", 0, make_image(0, 5))
    folder = w.staging / "frames" / "cam0"
    assert sorted(p.name for p in folder.iterdir()) == ["000000.png"]  # no partial, no temp file
    assert w.frame_path("cam0", 0).read_bytes() == before  # the old file is intact
    w.abort()
    assert not w.staging.exists() and not (tmp_path / "ds").exists()


def test_failed_table_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    w = DatasetWriter(tmp_path / "ds")

    def broken_format(schema: object, table: pd.DataFrame) -> bytes:
        raise MemoryError("formatting died")

    monkeypatch.setattr("mhbench.dataset.writer.format_csv", broken_format)
    with pytest.raises(MemoryError):
        w.write_table("lighting", make_tables()["lighting"])
    gt = w.staging / "ground_truth"
    assert list(gt.iterdir()) == []
    w.abort()


def test_atomic_write_interrupted_midway(tmp_path: Path) -> None:
    target = tmp_path / "file.bin"
    target.write_bytes(b"old")
    with pytest.raises(OSError), atomic_path(target) as tmp:
        with open(tmp, "wb") as f:
            f.write(b"half of the new")
        raise OSError("disk gone")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.bin"]
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"


def test_exception_in_writer_block_publishes_nothing(tmp_path: Path) -> None:
    with (
        pytest.raises(ValueError, match="generator bug"),
        DatasetWriter(tmp_path / "ds") as w,
    ):
        w.write_scenario_yaml(SCENARIO_TEXT)
        w.write_frame("cam0", 0, make_image(0, 0))
        raise ValueError("generator bug")
    assert list(tmp_path.iterdir()) == []


def test_leaving_block_without_finalize_raises(tmp_path: Path) -> None:
    with (
        pytest.raises(MhbenchError, match="without finalize"),
        DatasetWriter(tmp_path / "ds") as w,
    ):
        w.write_scenario_yaml(SCENARIO_TEXT)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("keep", [False, True])
def test_an_interrupt_in_the_block_removes_the_staging_folder_unless_it_resumes(
    tmp_path: Path, keep: bool
) -> None:
    staging = tmp_path / "work" / "dataset"
    with (
        pytest.raises(KeyboardInterrupt),
        DatasetWriter(tmp_path / "ds", staging=staging, keep_on_error=keep) as w,
    ):
        w.write_scenario_yaml(SCENARIO_TEXT)
        raise KeyboardInterrupt  # Ctrl-C, or SIGTERM as the CLI raises it
    assert not (tmp_path / "ds").exists()
    assert (staging / "scenario.yaml").is_file() is keep
    with (
        pytest.raises(KeyboardInterrupt),
        AtomicDirectory(tmp_path / "site", staging=tmp_path / "site-work", keep_on_error=keep) as d,
    ):
        (d.path / "index.html").write_text("half a site")
        raise KeyboardInterrupt
    assert not (tmp_path / "site").exists()
    assert (tmp_path / "site-work" / "index.html").is_file() is keep


def test_finalize_refuses_incomplete_dataset(tmp_path: Path) -> None:
    with pytest.raises(UserInputError) as info, DatasetWriter(tmp_path / "ds") as w:
        w.write_scenario_yaml(SCENARIO_TEXT)
        w.write_calibration(make_cameras())
        for c, cam in enumerate(CAMERA_NAMES):
            for f in range(N_FRAMES - (c == 1)):  # cam1 lacks its last frame
                w.write_frame(cam, f, make_image(c, f))
        for name, df in make_tables().items():
            if name != "events":
                w.write_table(name, df)
        w.finalize(seed=7, fps=FPS, n_frames=N_FRAMES)
    message = str(info.value)
    assert "nothing was published" in message
    assert "frames/cam1: 1 frame(s) missing: 000002" in message
    assert "ground_truth/events.csv: required table events is missing" in message
    assert list(tmp_path.iterdir()) == []


def test_overwrite_rules(tmp_path: Path, dataset_root: Path) -> None:
    with pytest.raises(UserInputError, match="already exists"):
        DatasetWriter(dataset_root)
    write_dataset_over = DatasetWriter(dataset_root, overwrite=True)
    write_dataset_over.abort()
    assert verify_dataset(dataset_root).ok  # aborting left the old dataset alone
    other = tmp_path / "not_a_dataset"
    other.mkdir()
    (other / "precious.txt").write_text("keep me")
    with pytest.raises(UserInputError, match="not an mhbench dataset"):
        DatasetWriter(other, overwrite=True)


def test_overwrite_replaces_whole_dataset(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    write_dataset(root)
    (root / "extras").mkdir()
    (root / "extras" / "stale.bin").write_bytes(b"x")  # not in the new dataset
    with DatasetWriter(root, overwrite=True) as w:
        w.write_scenario_yaml(SCENARIO_TEXT)
        w.write_calibration(make_cameras())
        for c, cam in enumerate(CAMERA_NAMES):
            for f in range(N_FRAMES):
                w.write_frame(cam, f, make_image(c, f))
        for name, df in make_tables().items():
            w.write_table(name, df)
        w.finalize(seed=8, fps=FPS, n_frames=N_FRAMES)
    assert not (root / "extras").exists() and not (root / "background").exists()
    assert Dataset.open(root).manifest.seed == 8
    assert verify_dataset(root).ok
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ds"]


# ------------------------------------------------------------------- verify


def test_verify_good_dataset(dataset_root: Path) -> None:
    report = verify_dataset(dataset_root)
    assert report.ok, str(report)
    assert report.problems == ()


def test_verify_reports_every_problem(dataset_root: Path) -> None:
    frame = dataset_root / "frames" / "cam1" / "000001.png"
    data = bytearray(frame.read_bytes())
    data[-20] ^= 0xFF
    frame.write_bytes(bytes(data))
    (dataset_root / "ground_truth" / "events.csv").unlink()
    lighting = dataset_root / "ground_truth" / "lighting.csv"
    lighting.write_text(lighting.read_text().replace("mean_v", "mean_value", 1))

    report = verify_dataset(dataset_root)
    assert not report.ok
    text = [str(p) for p in report.problems]
    by_path: dict[str, list[str]] = {}
    for p in report.problems:
        by_path.setdefault(p.path, []).append(p.message)
    # the corrupted frame
    assert any(
        "differs from" in m and "changed after" in m for m in by_path["frames/cam1/000001.png"]
    ), text
    assert any("a damaged PNG" in m for m in by_path["frames/cam1/000001.png"]), text
    # the missing table
    assert "required table events is missing" in by_path["ground_truth/events.csv"], text
    assert "listed in manifest.json but missing" in by_path["ground_truth/events.csv"], text
    # the wrong column name
    lighting_msgs = by_path["ground_truth/lighting.csv"]
    assert any("missing column 'mean_v'" in m for m in lighting_msgs), text
    assert any("unexpected column 'mean_value'" in m for m in lighting_msgs), text
    assert len(report.problems) == 7, text  # + lighting.csv's own sha256 mismatch


def test_verify_reports_values_frames_and_extra_files(dataset_root: Path) -> None:
    vis = dataset_root / "ground_truth" / "visibility.csv"
    lines = vis.read_text().splitlines()
    lines[3] = lines[3].replace(",1.0,0.8,", ",1.0,1.5,")
    lines[4] = "x" + lines[4]
    vis.write_text("\n".join(lines) + "\n")
    light = dataset_root / "ground_truth" / "lighting.csv"
    light.write_text(light.read_text().replace("insufficient", "dim", 1))
    (dataset_root / "frames" / "cam0" / "000001.png").unlink()
    (dataset_root / "frames" / "cam0" / "000007.png").write_bytes(b"not a png")
    (dataset_root / "notes.txt").write_text("hello")

    report = verify_dataset(dataset_root)
    text = "\n".join(str(p) for p in report.problems)
    assert (
        "ground_truth/visibility.csv: line 4, column visible_fraction: 1.5 is outside the allowed range [0, 1]"
        in text
    )
    assert "ground_truth/visibility.csv: line 5, column frame: 'x0' is not an integer" in text
    assert (
        "ground_truth/lighting.csv: line 6, column condition: 'dim' is not one of insufficient|good|saturated"
        in text
    )
    assert "frames/cam0: 1 frame(s) missing: 000001 (expected 000000.png to 000002.png)" in text
    assert "frames/cam0: 1 frame(s) beyond n_frames = 3: 000007" in text
    assert "frames/cam0/000007.png: not a PNG file" in text
    assert "frames/cam0/000007.png: present but not listed in manifest.json" in text
    assert "notes.txt: not part of the dataset format" in text


def test_verify_cross_table_checks(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    write_dataset(root)
    traj = root / "ground_truth" / "trajectories.csv"
    lines = traj.read_text().splitlines()
    lines[1] = lines[1].replace("0,0.0,1,", "0,0.5,1,", 1)
    traj.write_text("\n".join(lines) + "\n")
    light = root / "ground_truth" / "lighting.csv"
    light.write_text("\n".join(light.read_text().splitlines()[:-1]) + "\n")
    report = verify_dataset(root, check_hashes=False)
    text = "\n".join(str(p) for p in report.problems)
    assert "line 2: frame=0, time=0.5 breaks the rule time == frame / fps" in text
    assert "ground_truth/lighting.csv: 1 row(s) missing, first: (frame=2, camera='cam1')" in text


def test_verify_not_a_dataset(tmp_path: Path) -> None:
    report = verify_dataset(tmp_path)
    text = "\n".join(str(p) for p in report.problems)
    assert "manifest.json: missing" in text
    assert "calibration.json: missing" in text
    assert "ground_truth/trajectories.csv: required table trajectories is missing" in text
    assert not verify_dataset(tmp_path / "nope").ok


# ------------------------------------------------------------ bad table values


@pytest.mark.parametrize(
    ("table", "column", "value", "expected"),
    [
        (
            "visibility",
            "visible_fraction",
            1.5,
            "1.5 is outside the allowed range [0, 1]",
        ),
        (
            "lighting",
            "condition",
            "dim",
            "'dim' is not one of insufficient|good|saturated",
        ),
        ("trajectories", "frame", 1.5, "1.5 is not an integer"),
        ("trajectories", "frame", "1", "'1' (str) is not an integer"),
        ("trajectories", "height", 0.0, "0.0 is outside the allowed range > 0"),
        ("trajectories", "x", math.nan, "missing value (nan)"),
        ("lighting", "mean_v", 256.0, "256.0 is outside the allowed range [0, 255]"),
        (
            "events",
            "kind",
            "teleport",
            "'teleport' is not one of occlusion|light_change|entry|exit",
        ),
        ("events", "camera", None, "missing value; write '' where it does not apply"),
        ("visibility", "camera", "", "empty value"),
        ("visibility", "target_id", -1, "-1 is outside the allowed range >= 0"),
    ],
)
def test_write_table_refuses_bad_value(
    tmp_path: Path, table: str, column: str, value: object, expected: str
) -> None:
    df = make_tables()[table]
    df[column] = df[column].astype(object)
    df.loc[1, column] = value
    w = DatasetWriter(tmp_path / "ds")
    with pytest.raises(UserInputError) as info:
        w.write_table(table, df)
    message = str(info.value)
    assert f"table {table} (ground_truth/{table}.csv)" in message
    assert f"row 1, column {column}: {expected}" in message
    assert not (w.staging / "ground_truth" / f"{table}.csv").exists()
    w.abort()


def test_write_table_lists_every_problem(tmp_path: Path) -> None:
    df = make_tables()["visibility"]
    df.loc[0, "visible_px"] = 60  # > full_px
    df.loc[2, "bbox_x1"] = math.nan  # partly nan bbox
    df = df.rename(columns={"full_px": "full"})
    w = DatasetWriter(tmp_path / "ds")
    with pytest.raises(UserInputError) as info:
        w.write_table("visibility", df)
    message = str(info.value)
    assert "missing column 'full_px'" in message
    assert "unexpected column 'full'" in message
    assert "row 2: bbox_x0=3.0, bbox_y0=4.0, bbox_x1=nan, bbox_y1=20.25 breaks the rule" in message
    w.abort()


def test_row_rules(tmp_path: Path) -> None:
    w = DatasetWriter(tmp_path / "ds")
    events = make_tables()["events"]
    events.loc[0, "target_id"] = 3  # a light change with a target
    events.loc[1, "start_frame"] = 5  # starts after it ends
    with pytest.raises(UserInputError) as info:
        w.write_table("events", events)
    message = str(info.value)
    assert (
        "row 0: kind='light_change', target_id=3 breaks the rule target_id is -1 exactly when kind is light_change"
        in message
    )
    assert "row 1: start_frame=5, end_frame=1 breaks the rule start_frame <= end_frame" in message
    vis = make_tables()["visibility"]
    vis = pd.concat([vis, vis.iloc[[3]]], ignore_index=True)
    with pytest.raises(
        UserInputError,
        match=r"row 12: duplicate key \(frame=0, camera='cam1', target_id=2\), first seen at row 3",
    ):
        w.write_table("visibility", vis)
    with pytest.raises(UserInputError, match="unknown table 'predictions'"):
        w.write_table("predictions", vis)
    w.abort()


def test_schemas_are_consistent() -> None:
    for schema in [*TABLES.values()]:
        assert set(schema.key) <= set(schema.column_names)
        for rule in schema.rules:
            assert set(rule.columns) <= set(schema.column_names)
    assert TRAJECTORIES.column_names == (
        "frame",
        "time",
        "target_id",
        "x",
        "y",
        "z",
        "foot_x",
        "foot_y",
        "yaw",
        "vx",
        "vy",
        "vz",
        "width",
        "depth",
        "height",
    )
    assert VISIBILITY.key == ("frame", "camera", "target_id")
    assert LIGHTING.column("condition").choices == ("insufficient", "good", "saturated")
    assert EVENTS.column("target_id").minimum == NO_TARGET


def test_format_doc_matches_schemas() -> None:
    doc = (Path(__file__).parents[1] / "docs" / "dataset-format.md").read_text()
    for schema in [*TABLES.values(), PREDICTIONS]:
        heading = "### " + schema.relpath
        assert heading in doc, heading
        section = doc.split(heading, 1)[1].split("\n#", 1)[0]
        rows = [line.split("|") for line in section.splitlines() if line.startswith("| `")]
        documented = [(r[1].strip().strip("`"), r[2].strip(), r[3].strip()) for r in rows]
        declared = [(c.name, c.kind, c.unit) for c in schema.columns]
        assert documented == declared, schema.name
        assert ", ".join(schema.key) in section, schema.name


def test_predictions_round_trip(tmp_path: Path) -> None:
    df = pd.DataFrame(
        {
            "frame": [1, 0],
            "target_id": [5, 5],
            "x": [0.1, 0.2],
            "y": [1.0, 2.0],
            "z": [0.9, 0.9],
        }
    )
    written = write_predictions(df, tmp_path / "predictions.csv")
    assert written["frame"].tolist() == [0, 1]
    pd.testing.assert_frame_equal(read_predictions(tmp_path / "predictions.csv"), written)
    (tmp_path / "p2.csv").write_text("target_id,frame,x,y,z,confidence\n1,0,0.5,0.5,1e-3,0.9\n")
    read = read_predictions(tmp_path / "p2.csv")
    assert list(read.columns) == ["frame", "target_id", "x", "y", "z", "confidence"]
    assert read["z"].tolist() == [0.001]
    (tmp_path / "bad.csv").write_text("frame,target_id,x,y\n0,1,2.0,oops\n")
    with pytest.raises(UserInputError) as info:
        read_predictions(tmp_path / "bad.csv")
    message = str(info.value)
    assert "bad.csv" in message and "missing column 'z'" in message
    assert "line 2, column y: 'oops' is not a number" in message


# ---------------------------------------------------------------------- open


def test_open_refuses_folder_without_manifest(tmp_path: Path) -> None:
    (tmp_path / "frames").mkdir()
    with pytest.raises(UserInputError, match=r"is not an mhbench dataset: no manifest.json"):
        Dataset.open(tmp_path)
    with pytest.raises(UserInputError, match="no such dataset folder"):
        Dataset.open(tmp_path / "missing")


def test_open_refuses_other_major_version(dataset_root: Path) -> None:
    path = dataset_root / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["format_version"] = "2.0"
    manifest["something_new"] = True
    path.write_text(json.dumps(manifest))
    with pytest.raises(UserInputError) as info:
        Dataset.open(dataset_root)
    message = str(info.value)
    assert "manifest.json" in message
    assert "format_version 2.0 is not supported" in message and "reads format 1.x" in message
    report = verify_dataset(dataset_root)
    assert any("format_version 2.0 is not supported" in p.message for p in report.problems)


PROVENANCE = {
    "engine": "cycles",
    "deterministic": False,
    "renders": [{"kernel": "avx2", "bvh": "embree", "cpu_avx2": True}],
    "cpus": 2,
    "machine": "x86_64",
    "system": "Linux",
    "cpu": "a CPU",
    "python": "3.13.0",
    "numpy": "2.0.0",
}


def test_open_accepts_newer_minor_version(dataset_root: Path) -> None:
    path = dataset_root / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest["format_version"] = "1.4"
    manifest["future_field"] = "ignored"
    manifest["shards"] = [{**manifest["shards"][0], "future": 1}] if manifest["shards"] else []
    manifest["provenance"] = {**PROVENANCE, "future": {"a": 1}}
    manifest["provenance"]["renders"] = [{**PROVENANCE["renders"][0], "watts": 300}]
    path.write_text(json.dumps(manifest))
    read = Dataset.open(dataset_root).manifest  # unknown fields of a newer minor, at any depth
    assert read.format_version == "1.4" and read.provenance is not None
    assert read.provenance.renders[0].kernel == "avx2"
    manifest["format_version"] = "1.0"
    path.write_text(json.dumps(manifest))
    with pytest.raises(UserInputError, match="future_field"):
        Dataset.open(dataset_root)


def test_reader_errors(dataset_root: Path) -> None:
    ds = Dataset.open(dataset_root)
    with pytest.raises(UserInputError, match="no camera 'cam9'; cameras are cam0, cam1"):
        ds.read_frame("cam9", 0)
    with pytest.raises(UserInputError, match=r"frame 3 is out of range 0\.\.2"):
        ds.read_frame("cam0", 3)
    with pytest.raises(UserInputError, match=r"states available: off, on"):
        ds.background("cam0", "dim")
    (dataset_root / "frames" / "cam0" / "000000.png").write_bytes(b"\x89PNG\r\n\x1a\ngarbage")
    with pytest.raises(UserInputError, match="corrupt"):
        ds.read_frame("cam0", 0)


def test_writer_input_errors(tmp_path: Path) -> None:
    w = DatasetWriter(tmp_path / "ds")
    with pytest.raises(UserInputError, match=r"expected an \(H, W, 3\) uint8 BGR image"):
        w.write_frame("cam0", 0, np.zeros((H, W), np.uint8))
    with pytest.raises(UserInputError, match="expected an int"):
        w.write_frame("cam0", 1.0, make_image(0, 0))  # type: ignore[arg-type]
    with pytest.raises(UserInputError, match="invalid camera name 'cam 0'"):
        w.write_frame("cam 0", 0, make_image(0, 0))
    with pytest.raises(UserInputError, match="not a PNG"):
        w.write_frame("cam0", 0, b"GIF89a")
    with pytest.raises(UserInputError, match="expected a YAML mapping"):
        w.write_scenario_yaml("- a\n- b\n")
    with pytest.raises(UserInputError, match="not a relative POSIX path"):
        w.write_extra("../escape.bin", b"")
    png = w.frame_path("cam0", 0)
    assert png.parent.is_dir() and png.is_relative_to(w.staging)
    w.abort()


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=20))
def test_floats_round_trip_exactly(values: list[float]) -> None:
    df = pd.DataFrame(
        {
            "frame": range(len(values)),
            "target_id": 0,
            "x": values,
            "y": values[::-1],
            "z": 0.0,
        }
    )
    table, problems = validate_dataframe(PREDICTIONS, df)
    assert table is not None and not problems
    data = format_csv(PREDICTIONS, table)
    back, problems = parse_csv(PREDICTIONS, data)
    assert back is not None and not problems
    assert back["x"].tolist() == values  # exact, -0.0 == 0.0 aside
    assert np.array_equal(np.signbit(back["x"].to_numpy()), np.signbit(np.array(values)))
    assert format_csv(PREDICTIONS, back) == data


def test_a_table_without_rows_or_columns_is_written_with_its_header(tmp_path: Path) -> None:
    """A scene without humans has no trajectory or visibility rows at all."""
    w = DatasetWriter(tmp_path / "ds")
    table = w.write_table("trajectories", pd.DataFrame())
    assert len(table) == 0
    header = (w.staging / "ground_truth" / "trajectories.csv").read_text().splitlines()
    assert header == [",".join(TABLES["trajectories"].column_names)]
    with pytest.raises(UserInputError, match="missing column"):  # columns but not these: refused
        w.write_table("trajectories", pd.DataFrame({"frame": []}))
    w.abort()


def test_frame_condition_is_the_majority_with_ties_to_a_bad_light() -> None:
    from mhbench.dataset.tables import frame_condition

    assert frame_condition(["good", "good", "saturated"]) == "good"
    assert frame_condition(["good", "saturated"]) == "saturated"  # tie: not good
    assert frame_condition(["insufficient", "saturated", "good", "good"]) == "good"
    assert frame_condition(["saturated", "insufficient"]) == "insufficient"  # then alphabetical
    with pytest.raises(ValueError, match="no labels"):
        frame_condition([])


@pytest.mark.parametrize(
    ("initial", "expected"),
    [(None, "initial_plate is missing"), ("dusk", "initial_plate 'dusk' names no background")],
)
def test_initial_plate_must_name_a_plate(
    tmp_path: Path, initial: str | None, expected: str
) -> None:
    with pytest.raises(UserInputError, match=expected):
        write_dataset(tmp_path / "ds", initial_plate=initial)
    assert not (tmp_path / "ds").exists()


def test_remove_temporaries_deletes_only_half_written_files(tmp_path: Path) -> None:
    from mhbench.dataset.atomic import atomic_write_bytes, remove_temporaries

    atomic_write_bytes(tmp_path / "frames" / "cam0" / "000001.png", b"done")
    atomic_write_bytes(tmp_path / "scenario.yaml", b"done")
    (tmp_path / "frames" / "cam0" / ".000002.tmp-1a2b3c4d.png").write_bytes(b"half")
    (tmp_path / ".scenario.tmp-0badf00d.yaml").write_bytes(b"half")
    (tmp_path / ".manifest.tmp-12345678.json").write_bytes(b"half")
    (tmp_path / "extras").mkdir()
    (tmp_path / "extras" / "notes.tmp-1a2b3c4d.txt").write_bytes(b"a user's file")  # no dot
    removed = remove_temporaries(tmp_path)
    assert removed == [
        ".manifest.tmp-12345678.json",
        ".scenario.tmp-0badf00d.yaml",
        "frames/cam0/.000002.tmp-1a2b3c4d.png",
    ]
    left = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert left == ["extras/notes.tmp-1a2b3c4d.txt", "frames/cam0/000001.png", "scenario.yaml"]
