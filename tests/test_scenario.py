"""Scenario DSL: built-ins, resolution, extends, sweeps, light schedules, calibration files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from mhbench.calibration import write_opencv_yaml
from mhbench.camera import Camera
from mhbench.cli import main
from mhbench.scenario import (
    ScenarioError,
    builtin_names,
    builtin_path,
    load_scenario,
    load_scenarios,
    scenario_json_schema,
    scenario_to_yaml,
)
from mhbench.scenario.lights import power_factor

PAPER = {
    "paper-five-targets",
    "paper-lab-three",
    "paper-identical-pair",
    "paper-lighting-fusion",
    "paper-light-change",
    "paper-robot",
    "lighting-train",
    "smoke",
}


DATASET_SHAPED = {"wildtrack-like": (7, 20), "multiviewx-like": (6, 40)}
"""Built-ins shaped like WILDTRACK and MultiviewX (issue 16): cameras, people."""

MACHINES = {"verifier-train", "robot-corner", "robot-long-arm", "box-trolley"}
MACHINES |= {"robot-two-arms", "cart-crossing"}
"""Built-ins with machines in view, for the person verifier (issue 18)."""


def test_builtins_are_the_papers_experiments_and_the_dataset_shapes() -> None:
    assert set(builtin_names()) == PAPER | set(DATASET_SHAPED) | MACHINES


@pytest.mark.parametrize("name", sorted(DATASET_SHAPED))
def test_dataset_shaped_builtins(name: str) -> None:
    """Stock MVDet's camera count and 1920x1080, over the points of its stock grid
    (tests/test_export.py exports them with --grid)."""
    from mhbench.export.grid import STOCK_GRIDS

    loaded = load_scenario(builtin_path(name))
    s = loaded.scenario
    n_cameras, n_people = DATASET_SHAPED[name]
    assert len(s.cameras) == n_cameras and len(s.humans) == n_people
    assert all(c.resolution == (1920, 1080) for c in s.cameras)
    grid = STOCK_GRIDS[name.removesuffix("-like")]
    (x0, x1), (y0, y1) = grid.extent
    area = np.array(s.tracking_area.polygon)
    assert np.all((area >= (x0, y0)) & (area < (x1, y1)))
    assert np.ptp(area, axis=0) == pytest.approx(grid.cell * np.array([grid.nx - 1, grid.ny - 1]))
    for cam in loaded.cameras():  # around the area, above head height, looking at it
        centre = np.asarray(grid.origin) + grid.cell * np.array([grid.nx, grid.ny]) / 2
        assert cam.center[2] >= 5.0
        u, v = cam.project(np.array([*centre, 0.0]))
        assert 0 <= u < 1920 and 0 <= v < 1080, (cam.name, u, v)


@pytest.mark.parametrize("name", sorted(PAPER | set(DATASET_SHAPED) | MACHINES))
def test_builtin_validates_and_round_trips(name: str, tmp_path: Path) -> None:
    loaded = load_scenario(builtin_path(name))
    s = loaded.scenario
    assert s.name == name
    jsonschema.validate(s.resolved_dict(), scenario_json_schema())
    # The resolved YAML (a dataset's scenario.yaml) loads back to the same scenario.
    text = scenario_to_yaml(s)
    again = load_scenario(tmp_path / "resolved.yaml", text=text).scenario
    assert again == s
    assert again.content_hash() == s.content_hash()
    assert scenario_to_yaml(again) == text


def test_validate_command_accepts_every_builtin(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", *sorted(PAPER | set(DATASET_SHAPED) | MACHINES)]) == 0
    out = capsys.readouterr().out
    assert out.count("ok: ") == len(PAPER) + len(DATASET_SHAPED) + len(MACHINES)
    assert "ok: smoke: smoke (15 frames at 15 fps, 2 cameras, 2 humans)" in out


def test_paper_lab_matches_the_paper() -> None:
    s = load_scenario(builtin_path("paper-five-targets")).scenario
    assert s.room.size[:2] == (6.0, 6.0)
    assert s.fps == 15 and len(s.cameras) == 4
    assert all(c.resolution == (640, 480) for c in s.cameras)
    assert len(s.humans) == 5
    assert min(h.motion.enter_at_s for h in s.humans) >= 1.0
    cams = load_scenario(builtin_path("paper-five-targets")).cameras()
    for cam in cams:  # high in the corners, looking at the centre
        assert cam.center[2] > 2.0 and abs(cam.center[0]) > 2.5 and abs(cam.center[1]) > 2.5
        u = cam.project(np.array([0.0, 0.0, 0.9]))
        assert np.allclose(u, [cam.cx, cam.cy], atol=1e-9)
    twins = load_scenario(builtin_path("paper-identical-pair")).scenario.humans
    assert twins[1].appearance.same_as == twins[0].id


def test_defaults_are_filled_in() -> None:
    s = load_scenario(builtin_path("smoke")).scenario
    assert s.n_frames == 15
    assert next(f.size for f in s.room.furniture) == (1.6, 0.8, 0.75)
    assert all(light.name for light in s.lights)
    assert s.render.engine == "cycles" and s.render.samples == 4


def test_scenario_without_lights_gets_ceiling_panels(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(
        "name: bare\nduration_s: 2\ncameras:\n  - name: c\n    intrinsics: {type: fov, hfov_deg: 60}\n"
        "    extrinsics: {type: look_at, position: [2, 2, 2], look_at: [0, 0, 1]}\n",
        encoding="utf-8",
    )
    s = load_scenario(p).scenario
    assert [lt.type for lt in s.lights] == ["area"] * 4
    assert len({lt.name for lt in s.lights}) == 4
    assert s.n_frames == 30


def test_extends_merges_mappings_and_replaces_lists(tmp_path: Path) -> None:
    p = tmp_path / "child.yaml"
    p.write_text(
        "extends: paper-lab\nname: child\nfps: 10\nroom: {size: [6, 6, 3.5]}\n"
        "humans:\n  - id: 4\n    motion: {type: stand, position: [0, 0]}\n",
        encoding="utf-8",
    )
    s = load_scenario(p).scenario
    assert s.fps == 10 and s.room.size == (6.0, 6.0, 3.5)
    assert s.room.floor.type == "checker"  # merged from the base
    assert [h.id for h in s.humans] == [4]
    assert len(s.cameras) == 4


def test_extends_a_file_next_to_it_and_detects_cycles(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("extends: b.yaml\nname: a\n", encoding="utf-8")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\nname: b\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match="forms a cycle"):
        load_scenarios(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text("extends: smoke\nseed: 3\n", encoding="utf-8")
    s = load_scenario(tmp_path / "a.yaml").scenario
    assert (s.name, s.seed, len(s.cameras)) == ("a", 3, 2)


def test_sweep_expands_the_grid(tmp_path: Path) -> None:
    p = tmp_path / "sweep.yaml"
    p.write_text(
        "extends: paper-five-targets\nname: crowd\n"
        "sweep:\n  n_humans: [1, 3, 5]\n  grid: {'lights[*].power_w': [100, 800]}\n",
        encoding="utf-8",
    )
    loaded = load_scenarios(p)
    assert [ls.scenario.name for ls in loaded] == [
        "crowd-n1-power_w100",
        "crowd-n1-power_w800",
        "crowd-n3-power_w100",
        "crowd-n3-power_w800",
        "crowd-n5-power_w100",
        "crowd-n5-power_w800",
    ]
    third = loaded[2]
    assert len(third.scenario.humans) == 3
    assert {lt.power_w for lt in third.scenario.lights} == {100.0}
    assert third.variant == {"n_humans": 3, "lights[*].power_w": 100}
    assert third.scenario.sweep is None or "sweep" not in third.scenario.resolved_dict()


def test_sweep_over_seeds_and_a_bad_path(tmp_path: Path) -> None:
    p = tmp_path / "seeds.yaml"
    p.write_text("extends: smoke\nname: s\nsweep: {seeds: [1, 2], grid: {render.samples: [8]}}\n")
    loaded = load_scenarios(p)
    assert [(ls.scenario.seed, ls.scenario.render.samples) for ls in loaded] == [(1, 8), (2, 8)]
    p.write_text("extends: smoke\nname: s\nsweep: {grid: {'humans[7].body.height_m': [1.8]}}\n")
    with pytest.raises(ScenarioError, match=r"index 7 is out of range"):
        load_scenarios(p)


def test_sweep_variant_errors_name_the_variant(tmp_path: Path) -> None:
    p = tmp_path / "sweep.yaml"
    p.write_text("extends: smoke\nname: s\nsweep: {grid: {fps: [15, -1]}}\n")
    with pytest.raises(ScenarioError) as info:
        load_scenarios(p)
    assert (
        "sweep.yaml:3:16: fps: expected a value greater than 0.0, got -1 (in the sweep variant fps=-1)."
        in str(info.value)
    )


def _factors(schedule: list[dict], times: list[float], duration: float = 20.0) -> np.ndarray:
    from mhbench.scenario.lights import PointLight

    light = PointLight.model_validate({"position": (0, 0, 2), "schedule": schedule})
    rng = np.random.default_rng(0)
    return power_factor(light.schedule, duration, np.array(times), rng)


def test_light_presets_give_the_expected_factors() -> None:
    off = _factors([{"type": "switch_off", "at_s": 5, "until_s": 7}], [0, 4.99, 5, 6.9, 7, 10])
    assert off.tolist() == [1, 1, 0, 0, 1, 1]
    dim = _factors([{"type": "dim", "at_s": 2, "to": 0.2, "over_s": 2}], [1, 2, 3, 4, 9])
    assert np.allclose(dim, [1, 1, 0.6, 0.2, 0.2])
    sat = _factors([{"type": "saturate", "at_s": 1, "factor": 5, "until_s": 2}], [0.5, 1.5, 2.5])
    assert sat.tolist() == [1, 5, 1]
    flick = _factors(
        [{"type": "flicker", "start_s": 1, "end_s": 2, "rate_hz": 2, "low": 0.1}],
        [0.9, 1.0, 1.2, 1.25, 1.5, 1.8, 2.0, 3.0],
    )
    assert flick.tolist() == [1, 0.1, 0.1, 1, 0.1, 1, 1, 1]
    lin = _factors(
        [{"type": "keyframe", "time_s": 2, "factor": 3.0, "interpolation": "linear"}], [0, 1, 2, 5]
    )
    assert np.allclose(lin, [1, 2, 3, 3])
    step = _factors(
        [{"type": "keyframe", "time_s": 2, "factor": 3.0, "interpolation": "step"}], [1.9, 2]
    )
    assert step.tolist() == [1, 3]
    on = _factors([{"type": "switch_on", "at_s": 3}], [0, 2.9, 3, 4])
    assert on.tolist() == [0, 0, 1, 1]


def test_random_levels_are_seeded_and_bounded() -> None:
    sched = [{"type": "random_levels", "every_s": 0.5, "low": 0.01, "high": 10}]
    t = np.arange(0, 20, 0.25)
    a, b = _factors(sched, t), _factors(sched, t)
    assert np.array_equal(a, b)
    assert a.min() >= 0.01 and a.max() <= 10
    assert len(np.unique(a)) == 40  # a new level every 0.5 s


def test_camera_from_an_opencv_file(tmp_path: Path) -> None:
    K = np.array([[500.0, 0, 330.2], [0, 498.0, 241.1], [0, 0, 1]])
    cam = Camera.look_at(
        (2.5, -2.5, 2.4),
        (0, 0, 1),
        K=K,
        width=640,
        height=480,
        dist=(0.01, -0.02, 0.001, 0.0005, 0.003),
        name="lab-cam",
    )
    (tmp_path / "calib").mkdir()
    write_opencv_yaml(cam, tmp_path / "calib" / "cam.yml")
    p = tmp_path / "s.yaml"
    p.write_text(
        "extends: smoke\nname: from-file\ncameras:\n  - {from_file: calib/cam.yml, name: real}\n"
    )
    loaded = load_scenario(p)
    got = loaded.cameras()[0]
    assert got.name == "real"
    np.testing.assert_allclose(got.K, cam.K)
    np.testing.assert_allclose(got.R, cam.R, atol=1e-12)
    np.testing.assert_allclose(got.dist, cam.dist)
    # The self-contained form needs no calibration file any more.
    text = scenario_to_yaml(loaded.self_contained())
    again = load_scenario(tmp_path / "elsewhere" / "s.yaml", text=text)
    np.testing.assert_allclose(again.cameras()[0].P, got.P, atol=1e-12)


def test_calibration_file_camera_outside_the_room(tmp_path: Path) -> None:
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    cam = Camera.look_at((8, 0, 2), (0, 0, 1), K=K, width=640, height=480)
    write_opencv_yaml(cam, tmp_path / "far.yml")
    p = tmp_path / "s.yaml"
    p.write_text("extends: smoke\nname: far\ncameras:\n  - {from_file: far.yml}\n")
    with pytest.raises(
        ScenarioError, match=r"s.yaml:4:6: cameras\[0\].from_file: the camera centre"
    ):
        load_scenarios(p)


def test_textures_must_exist_inside_the_folder(tmp_path: Path) -> None:
    (tmp_path / "tex").mkdir()
    (tmp_path / "tex" / "floor.png").write_bytes(b"\x89PNG")
    outside = tmp_path.parent / f"{tmp_path.name}-outside.png"
    outside.write_bytes(b"\x89PNG")
    (tmp_path / "tex" / "link.png").symlink_to(outside)
    p = tmp_path / "s.yaml"
    p.write_text("extends: smoke\nname: t\nroom: {floor: {type: texture, path: tex/floor.png}}\n")
    assert load_scenario(p).scenario.room.floor.path == "tex/floor.png"
    p.write_text("extends: smoke\nname: t\nroom: {floor: {type: texture, path: tex/link.png}}\n")
    with pytest.raises(ScenarioError, match="resolves outside the scenario's folder"):
        load_scenarios(p)
    p.write_text("extends: smoke\nname: t\nroom: {floor: {type: texture, path: tex/none.png}}\n")
    with pytest.raises(ScenarioError, match=r"file 'tex/none\.png' not found"):
        load_scenarios(p)


def test_follow_cycle_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text(
        "extends: smoke\nname: c\nhumans:\n"
        "  - {id: 1, motion: {type: follow, target: 2}}\n"
        "  - {id: 2, motion: {type: side_by_side, partner: 1}}\n"
    )
    with pytest.raises(ScenarioError, match=r"cycle \(1 -> 2 -> 1\)"):
        load_scenarios(p)


def test_scenario_loading_needs_no_blender_or_opencv() -> None:
    code = (
        "import sys; from mhbench.scenario import load_scenario, builtin_path;"
        "load_scenario(builtin_path('paper-robot')).cameras();"
        "print(sorted(m for m in ('bpy', 'cv2', 'matplotlib', 'sklearn') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_schema_command_prints_the_json_schema(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["title"] == "mhbench scenario"
    assert schema["additionalProperties"] is False
    props = schema["properties"]
    assert "unit" not in props  # units live in descriptions
    assert "seconds" in props["duration_s"]["description"].lower()
    jsonschema.Draft202012Validator.check_schema(schema)


def test_scenarios_command_lists_and_shows(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in PAPER)
    assert main(["scenarios", "show", "smoke"]) == 0
    assert capsys.readouterr().out == builtin_path("smoke").read_text(encoding="utf-8")
    assert main(["scenarios", "show", "smoke", "--resolved"]) == 0
    assert "samples: 4" in capsys.readouterr().out


def test_tracking_area_contains_points_of_a_non_convex_polygon() -> None:
    from mhbench.scenario.room import TrackingArea

    area = TrackingArea(polygon=[(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])  # an L
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5], [1.5, 1.5], [2.5, 0.5], [-0.1, 1.0]])
    assert area.contains(pts).tolist() == [True, True, True, False, False, False]
    assert area.contains((0.5, 1.5)) is True
