"""The ``occupancy-kalman`` baseline: registry, conformance kit, synthetic known answers, end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_trackers_common import lab_cameras, plate, render_people

from mhbench.errors import UserInputError
from mhbench.registry import load_tracker, tracker_entries
from mhbench.testing import check_tracker
from mhbench.tracker import MultiViewFrame, SceneInfo
from mhbench.trackers.occupancy_kalman import OccupancyKalmanTracker

FPS = 15.0
AREA = ((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0))
SOLID = {"explain_scale": 1.6}
"""The synthetic people are solid boxes, fuller than a rendered person: a detection explains
a box as wide as theirs (the default, tuned on renders, leaves slivers of two people crossing
0.6 m apart that pass as a third)."""


def crossing(n_frames: int = 45) -> np.ndarray:
    """(n_frames, 2, 2) floor positions of two people walking through each other's path at 1 m/s."""
    t = np.arange(n_frames)[:, None] / FPS
    a = np.hstack([-1.5 + t, -0.3 + 0.0 * t])  # west to east
    b = np.hstack([1.5 - t, 0.3 + 0.0 * t])  # east to west, 0.6 m beside
    return np.stack([a, b], axis=1)


def synthetic(
    paths: np.ndarray, plates: bool = True
) -> tuple[SceneInfo, list[MultiViewFrame], tuple]:
    cams = lab_cameras()
    backgrounds = {c.name: plate(c) for c in cams}
    scene = SceneInfo(
        cameras=cams,
        fps=FPS,
        tracking_area=AREA,
        backgrounds={k: {"good": v} for k, v in backgrounds.items()} if plates else {},
    )
    frames = [
        MultiViewFrame(
            i,
            i / FPS,
            {
                c.name: render_people(c, backgrounds[c.name], [tuple(p) for p in paths[i]])
                for c in cams
            },
        )
        for i in range(len(paths))
    ]
    return scene, frames, cams


def _run(tracker: OccupancyKalmanTracker, scene: SceneInfo, frames: list) -> list[list]:
    tracker.reset(scene)
    return [tracker.step(f) for f in frames]


def test_it_is_registered_like_any_plugin() -> None:
    entry = tracker_entries()["occupancy-kalman"]
    assert entry.cls is OccupancyKalmanTracker and entry.error is None
    assert load_tracker("occupancy-kalman", gate_m=0.9).get_params()["gate_m"] == 0.9


def test_it_passes_the_conformance_kit() -> None:
    scene, frames, _ = synthetic(crossing(12))
    check_tracker(lambda: OccupancyKalmanTracker(**SOLID), scene, frames)


def test_two_crossing_people_keep_their_ids() -> None:
    paths = crossing()
    scene, frames, _ = synthetic(paths)
    tracker = OccupancyKalmanTracker(**SOLID)
    out = _run(tracker, scene, frames)
    assert all(len(o) == 0 for o in out[:2])  # confirmed after n_init = 3 hits
    ids_of = {}
    for i, targets in enumerate(out[2:], start=2):
        assert len(targets) == 2, f"frame {i}: {targets}"
        for t in targets:
            d = np.hypot(*(paths[i] - (t.x, t.y)).T)
            person = int(np.argmin(d))
            assert d[person] < 0.2, f"frame {i}: {t} is {d[person]:.2f} m from person {person}"
            assert ids_of.setdefault(t.target_id, person) == person, f"frame {i}: id swap"
            assert t.z == pytest.approx(tracker.box_height_m / 2)
    assert sorted(ids_of) == [0, 1]


def test_without_plates_it_learns_the_background_from_the_first_frames() -> None:
    empty = np.full((20, 2, 2), 9.0)  # people far outside every view for 20 frames
    paths = np.concatenate([empty, crossing(25)])
    scene, frames, _ = synthetic(paths, plates=False)
    out = _run(OccupancyKalmanTracker(n_median_frames=10, **SOLID), scene, frames)
    assert all(o == [] for o in out[:20])
    assert [len(o) for o in out[-10:]] == [2] * 10


def test_a_target_that_leaves_is_dropped_after_max_misses() -> None:
    paths = crossing(30)
    paths[15:, 1] = 9.0  # the second person vanishes at frame 15
    scene, frames, _ = synthetic(paths)
    out = _run(OccupancyKalmanTracker(max_misses=4, **SOLID), scene, frames)
    assert [len(o) for o in out[14:22]] == [2, 2, 2, 2, 2, 1, 1, 1]  # coasts 4 frames, then gone


def test_a_light_change_without_a_plate_makes_no_targets() -> None:
    paths = crossing(24)
    scene, frames, _ = synthetic(paths)
    for i in (12, 13, 14):  # every camera darker than its only plate: mostly "foreground"
        images = {k: (v * 0.45).astype(np.uint8) for k, v in frames[i].images.items()}
        frames[i] = MultiViewFrame(i, i / FPS, images)
    out = _run(OccupancyKalmanTracker(**SOLID), scene, frames)
    assert [len(o) for o in out[2:]] == [2] * 22  # the two tracks coast through, nothing is born
    assert {t.target_id for o in out[2:] for t in o} == {0, 1}


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"occupancy_threshold": 0.0}, "occupancy_threshold"),
        ({"min_cameras": 0}, "min_cameras"),
        ({"gate_m": -1.0}, "gate_m"),
        ({"explain_scale": 0.0}, "explain_scale"),
        ({"max_foreground": 0.0}, "max_foreground"),
        ({"fg_blur_px": 4}, "blur_px"),
    ],
)
def test_bad_parameters_fail_at_reset(params: dict, message: str) -> None:
    scene, _, _ = synthetic(crossing(1))
    with pytest.raises(UserInputError, match=message):
        OccupancyKalmanTracker(**params).reset(scene)


def test_a_scene_without_tracking_area_is_a_user_error() -> None:
    scene, frames, cams = synthetic(crossing(1))
    bare = SceneInfo(cameras=cams, fps=FPS, tracking_area=())
    with pytest.raises(UserInputError, match="tracking_area"):
        OccupancyKalmanTracker().reset(bare)
    tracker = OccupancyKalmanTracker()
    tracker.reset(scene)
    with pytest.raises(UserInputError, match="no image of camera"):
        tracker.step(MultiViewFrame(0, 0.0, {"cam0": frames[0].images["cam0"]}))


# ---- end to end: render a small scene, evaluate through the CLI


def _lab_camera_yaml(i: int, x: float, y: float) -> str:
    return (
        f"  - name: cam{i}\n    resolution: [160, 120]\n"
        f"    intrinsics: {{type: pinhole, fx: {105 + 0.3 * i}, fy: {105.2 - 0.2 * i}, "
        f"cx: {80.1 + 0.2 * i}, cy: {59.8 - 0.3 * i}}}\n"
        f"    extrinsics: {{type: look_at, position: [{x}, {y}, 2.6], look_at: [0.0, 0.0, 0.9]}}\n"
    )


E2E_SCENARIO = "extends: smoke\nname: okal-e2e\ncameras:\n" + "".join(
    _lab_camera_yaml(i, x, y)
    for i, (x, y) in enumerate(((-2.8, -2.8), (2.8, -2.8), (2.8, 2.8), (-2.8, 2.8)))
)
"""`smoke` (two people crossing, 15 frames) seen by the four corner cameras of the lab at 160x120."""


@pytest.mark.e2e
def test_generate_then_eval_with_both_baselines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("bpy")
    from mhbench.cli import main

    scenario = tmp_path / "okal-e2e.yaml"
    scenario.write_text(E2E_SCENARIO, encoding="utf-8")
    assert main(["generate", str(scenario), "-o", str(tmp_path / "data")]) == 0
    dataset = tmp_path / "data" / "okal-e2e"
    for tracker in ("occupancy-kalman", "oracle"):
        out = tmp_path / tracker
        assert (
            main(["eval", str(dataset), "--tracker", tracker, "--no-report", "-o", str(out)]) == 0
        )
        assert (out / "okal-e2e" / "results.json").is_file()
        summary = pd.read_csv(out / "okal-e2e" / "summary.csv")
        assert list(summary["run"]) == [tracker]
    mota = float(pd.read_csv(tmp_path / "occupancy-kalman" / "okal-e2e" / "summary.csv")["MOTA"][0])
    # Measured 0.867 here: every target tracked from its third frame on (n_init = 3), 4 of 30 missed.
    assert mota > 0.7, capsys.readouterr().out
