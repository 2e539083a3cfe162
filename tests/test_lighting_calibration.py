"""Per-camera lighting labels from measured light weights, without Blender: the level and
label maths, the skip rule, the Workbench rule, reading calibration renders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mhbench.errors import MhbenchError
from mhbench.generate.ground_truth import frame_conditions, lighting_condition
from mhbench.generate.job import light_factors, light_level, shard_job
from mhbench.generate.lighting_calibration import (
    calibration_path,
    camera_levels,
    measured_weights,
    needs_calibration,
    per_camera_levels,
    weights_json,
)
from mhbench.generate.shards import plan_shards
from mhbench.scenario import builtin_path, load_scenario
from mhbench.scenario.motion import frame_times
from mhbench.scenario.render import LightingThresholds

# Two lights, three cameras: camera 0 sees light 0 once and light 1 three times as
# strongly; camera 1 only light 1; camera 2 no light at all.
WEIGHTS = np.array([[1.0, 0.0, 0.0], [3.0, 2.0, 0.0]])
# Frame 0: light 0 at 2x, light 1 nominal; frame 1: light 0 off, light 1 at 0.2x.
FACTORS = np.array([[2.0, 0.0], [1.0, 0.2]])


def test_level_is_the_weighted_factor_over_the_nominal_weight() -> None:
    levels = camera_levels(WEIGHTS, FACTORS)
    assert levels.shape == (2, 3)
    # camera 0: (2*1 + 1*3) / 4 = 1.25 and (0*1 + 0.2*3) / 4 = 0.15
    # camera 1: (1*2) / 2 = 1 and (0.2*2) / 2 = 0.2; camera 2 sees nothing: 0
    np.testing.assert_allclose(levels, [[1.25, 1.0, 0.0], [0.15, 0.2, 0.0]])


def test_labels_per_camera_and_the_frame_majority() -> None:
    thresholds = LightingThresholds(insufficient_below=0.3, saturated_above=1.1)
    levels = camera_levels(WEIGHTS, FACTORS)
    labels = np.array([[lighting_condition(float(v), thresholds) for v in row] for row in levels])
    assert labels.tolist() == [
        ["saturated", "good", "insufficient"],
        ["insufficient", "insufficient", "insufficient"],
    ]
    # a three-way tie goes to a label other than good, alphabetically first
    assert frame_conditions(labels) == ["insufficient", "insufficient"]
    assert frame_conditions(np.array([["good", "good", "saturated"]])) == ["good"]
    assert frame_conditions(np.array([["good", "saturated"], ["saturated", "good"]])) == [
        "saturated",
        "saturated",
    ]


def test_nominal_levels_without_weights_are_the_frame_level_in_every_camera() -> None:
    s = load_scenario(builtin_path("lighting-train")).scenario
    factors = light_factors(s, frame_times(s))[:, :10]
    levels = per_camera_levels(s, factors, 4, None)
    assert levels.shape == (10, 4)
    for c in range(4):
        assert (levels[:, c] == light_level(s, factors)).all()  # today's numbers exactly


def test_calibration_only_when_weights_can_change_a_level() -> None:
    def needs(name: str, **render: str) -> bool:
        s = load_scenario(builtin_path(name)).scenario
        if render:
            s = s.model_copy(update={"render": s.render.model_copy(update=render)})
        return needs_calibration(s, light_factors(s, frame_times(s)))

    assert not needs("smoke")  # constant lights
    assert not needs("paper-lighting-fusion")  # every panel dims the same way
    assert needs("paper-light-change")  # two panels switch off, two only dim
    assert needs("lighting-train")  # independent random levels
    assert not needs("lighting-train", engine="workbench")  # ignores scene lights
    s = load_scenario(builtin_path("lighting-train")).scenario
    one = s.model_copy(update={"lights": s.lights[:1]})
    assert not needs_calibration(one, light_factors(one, frame_times(one)))


def test_identical_rows_give_the_row_as_level() -> None:
    row = np.array([0.1, 1.0, 4.0])
    levels = camera_levels(WEIGHTS[:, :2], np.vstack([row, row]))
    np.testing.assert_allclose(levels, np.column_stack([row, row]))


def test_only_the_first_shard_calibrates(tmp_path: Path) -> None:
    shards = plan_shards(["cam0"], 70, [("good", 0)], calibration_scale=4)
    assert [s.calibration_scale for s in shards] == [4, None, None]
    job = {"render": {}, "cameras": []}
    assert shard_job(job, shards[0], tmp_path, 1)["shard"]["calibration"] == {"scale": 4}
    assert shard_job(job, shards[1], tmp_path, 1)["shard"]["calibration"] is None
    assert plan_shards(["cam0"], 10, [])[0].calibration_scale is None


def _write_exr(path: Path, rgb: np.ndarray) -> None:
    import OpenEXR

    path.parent.mkdir(parents=True, exist_ok=True)
    channels = {
        f"ViewLayer.Combined.{c}": np.ascontiguousarray(rgb[..., k]) for k, c in enumerate("RGB")
    }
    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def test_weights_are_the_mean_of_max_rgb_of_each_render(tmp_path: Path) -> None:
    rgb = np.zeros((2, 2, 3), np.float32)
    rgb[0, 0] = (0.2, 0.8, 0.1)  # max 0.8
    rgb[1, 1] = (0.4, 0.0, 0.0)  # max 0.4
    _write_exr(calibration_path(tmp_path, "a", 0), rgb)
    _write_exr(calibration_path(tmp_path, "a", 1), 2 * rgb)
    _write_exr(calibration_path(tmp_path, "b", 0), np.zeros_like(rgb))
    _write_exr(calibration_path(tmp_path, "b", 1), rgb[..., ::-1].copy())
    w = measured_weights(tmp_path, 2, ["a", "b"])
    np.testing.assert_allclose(w, [[0.3, 0.0], [0.6, 0.3]], rtol=1e-6)
    with pytest.raises(MhbenchError, match=r"calib/c/0\.exr is missing"):
        measured_weights(tmp_path, 2, ["a", "c"])


def test_weights_file_names_lights_and_cameras() -> None:
    s = load_scenario(builtin_path("paper-light-change")).scenario
    w = np.arange(8.0).reshape(4, 2) / 10
    doc = json.loads(weights_json(s, ["cam0", "cam1"], w))
    assert doc["cameras"] == ["cam0", "cam1"]
    assert [lt["name"] for lt in doc["lights"]] == [lt.name for lt in s.lights]
    assert doc["lights"][3]["weights"] == [0.6, 0.7]
    assert weights_json(s, ["cam0", "cam1"], w) == weights_json(s, ["cam0", "cam1"], w.copy())
