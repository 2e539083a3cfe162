"""End to end: the lighting calibration renders measure each light's weight and the clipped
share of the view per camera, and images are labelled from their own camera's."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from mhbench.dataset import Dataset, verify_dataset
from mhbench.generate import GenerateOptions, generate
from mhbench.scenario import load_scenario

pytestmark = pytest.mark.e2e
pytest.importorskip("bpy")

# Two cameras back to back in the middle of the room. `single` and `double` sit at
# the same spot, `double` at twice the power; `boxed` is shut inside a crate; `spot`
# lights only the west wall, and goes to 20x at frame 1: a quarter of the west view clips
# then, so `saturated` is set to start at a fifth.
SCENE = """\
extends: smoke
name: calib
fps: 2
duration_s: 1.0
cameras:
  - name: west
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 105.3, fy: 104.9, cx: 80.6, cy: 60.2}
    extrinsics: {type: look_at, position: [0.5, 0.0, 1.5], look_at: [-3.0, 0.0, 1.2]}
  - name: east
    resolution: [160, 120]
    intrinsics: {type: pinhole, fx: 104.7, fy: 105.2, cx: 79.3, cy: 59.6}
    extrinsics: {type: look_at, position: [-0.5, 0.0, 1.5], look_at: [3.0, 0.0, 1.2]}
lights:
  - {type: point, name: single, position: [0.0, 0.0, 2.5], power_w: 100}
  - {type: point, name: double, position: [0.0, 0.0, 2.5], power_w: 200}
  - {type: point, name: boxed, position: [2.0, 2.0, 0.3], radius_m: 0.02, power_w: 300}
  - {type: spot, name: spot, position: [0.0, 0.0, 2.9], look_at: [-3.0, 0.0, 1.0],
     spot_angle_deg: 40, power_w: 400, schedule: [{type: saturate, at_s: 0.5, factor: 20}]}
occluders:
  - {type: box, name: crate, position: [2.0, 2.0], size: [0.8, 0.8, 0.8]}
humans:
  - id: 1
    body: {type: box}
    appearance: {upper: "#b22222", lower: "#1f2f5f"}
    motion: {type: path, waypoints: [{position: [0.0, -1.5]}, {position: [0.0, -1.0]}]}
render: {samples: 2}
outputs: {lighting_thresholds: {saturated_clipped: 0.2}}
"""


def test_weights_are_measured_and_labels_follow_each_camera(tmp_path: Path) -> None:
    (tmp_path / "calib.yaml").write_text(SCENE, encoding="utf-8")
    loaded = load_scenario(tmp_path / "calib.yaml")
    path = generate(loaded, tmp_path / "a", GenerateOptions()).path
    assert verify_dataset(path).ok
    doc = json.loads((path / "extras" / "lighting_weights.json").read_text(encoding="utf-8"))
    assert doc["cameras"] == ["west", "east"]
    w = {lt["name"]: lt["weights"] for lt in doc["lights"]}
    for c in range(2):
        assert w["single"][c] > 0.01
        assert w["double"][c] == pytest.approx(2 * w["single"][c], rel=0.05)
        assert w["boxed"][c] < 1e-3 * w["single"][c]
    assert w["spot"][0] > 0.3 * w["single"][0]  # the west wall is in view
    assert w["spot"][1] < 1e-3 * w["single"][1]  # the east camera never sees its light

    light = Dataset.open(path).lighting().set_index(["frame", "camera"])
    total = {c: sum(w[name][c] for name in w) for c in range(2)}
    assert light.loc[(0, "west"), "light_level"] == pytest.approx(1.0)
    assert light.loc[(1, "west"), "light_level"] == pytest.approx(
        (total[0] + 19 * w["spot"][0]) / total[0]
    )
    assert light.loc[(1, "east"), "light_level"] == pytest.approx(1.0, abs=1e-3)
    assert light.loc[(1, "west"), "clipped"] > 0.2
    assert light.loc[(0, "west"), "clipped"] < 0.05
    assert (light.loc[(slice(None), "east"), "clipped"] < 0.01).all()
    for (frame, camera), row in light.iterrows():  # the empty scene clips where the frame does
        v = cv2.imread(str(path / "frames" / camera / f"{frame:06d}.png")).max(axis=2)
        assert row["clipped"] == pytest.approx(np.mean(v == 255), abs=0.05), (frame, camera)
    assert light.loc[(1, "west"), "condition"] == "saturated"
    assert light.loc[(0, "west"), "condition"] == "good"
    assert light.loc[(1, "east"), "condition"] == "good"
    assert light.loc[(1, "west"), "mean_v"] > light.loc[(0, "west"), "mean_v"] + 10

    again = generate(loaded, tmp_path / "b", GenerateOptions()).path  # deterministic
    for rel in ("extras/lighting_weights.json", "ground_truth/lighting.csv", "manifest.json"):
        assert (again / rel).read_bytes() == (path / rel).read_bytes(), rel
