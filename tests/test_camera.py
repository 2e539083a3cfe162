"""Tests of mhbench.camera: oracles from OpenCV, exact Blender round trips."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mhbench.camera import (
    BlenderCameraParams,
    Camera,
    from_blender,
    intrinsics_from_hfov,
    look_at_rotation,
    rodrigues,
    rotation_to_rvec,
    to_blender,
)

K0 = np.array([[812.5, 0.0, 331.25], [0.0, 790.0, 244.75], [0.0, 0.0, 1.0]])

_K5 = [-0.12, 0.05, 0.0012, -0.0008, -0.01]
_K8 = [*_K5, 0.02, -0.01, 0.004]
_K12 = [*_K8, 0.0015, -0.0007, 0.0009, 0.0004]
DIST = {
    "none": np.zeros(0),
    "5": np.array(_K5),
    "8 rational": np.array(_K8),
    "12 thin prism": np.array(_K12),
    "14 tilt": np.array([*_K12, 0.01, -0.015]),
}


def _camera(dist: np.ndarray = DIST["none"], **kwargs: object) -> Camera:
    params: dict[str, object] = {
        "K": K0,
        "width": 640,
        "height": 480,
        "dist": dist,
        "name": "cam0",
    }
    params.update(kwargs)
    return Camera.look_at([4.0, -3.0, 2.5], [0.2, 0.4, 1.0], **params)  # type: ignore[arg-type]


def _points_in_front(camera: Camera, n: int, rng: np.random.Generator) -> np.ndarray:
    """World points that project inside the image at depths 1..10 m (undistorted model)."""
    uv = rng.uniform([0.0, 0.0], [camera.width - 1, camera.height - 1], size=(n, 2))
    depth = rng.uniform(1.0, 10.0, size=n)
    x = (uv[:, 0] - camera.cx) / camera.fx
    y = (uv[:, 1] - camera.cy) / camera.fy
    x_cam = np.column_stack([x * depth, y * depth, depth])
    return (x_cam - camera.t) @ camera.R  # R^T (x - t), row-wise


# ---------------------------------------------------------------- validation


def test_arrays_are_read_only_float64_copies() -> None:
    K = K0.copy()
    cam = Camera(
        K=K,
        dist=[0.1, 0, 0, 0],
        R=np.eye(3),
        t=[[0.0], [0.0], [1.0]],
        width=64,
        height=48,
    )
    K[0, 0] = 1.0
    assert cam.fx == 812.5
    assert cam.t.shape == (3,) and cam.dist.dtype == np.float64
    for a in (cam.K, cam.dist, cam.R, cam.t):
        assert not a.flags.writeable
    assert cam == Camera(K=K0, dist=[0.1, 0, 0, 0], R=np.eye(3), t=[0, 0, 1], width=64, height=48)
    assert hash(cam) == hash(cam.with_name("camera"))
    assert cam != cam.with_name("other")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"K": np.eye(2)}, "K must be a finite 3x3"),
        ({"K": [[800, 0, 320], [0, 800, 240], [0, 0, 2]]}, "K must be"),
        (
            {"K": [[-800, 0, 320], [0, 800, 240], [0, 0, 1]]},
            "fx and fy must be positive",
        ),
        ({"dist": [0.1, 0.2, 0.3]}, "dist must be a vector of length"),
        ({"R": np.diag([1.0, 1.0, -1.0])}, "det \\+1"),
        ({"R": np.diag([1.0, 1.1, 1.0])}, "orthonormal"),
        ({"t": [0.0, 1.0]}, "t must have 3 elements"),
        ({"width": 0}, "width must be a positive int"),
        ({"height": 480.0}, "height must be a positive int"),
        ({"name": ""}, "name must be a non-empty str"),
    ],
)
def test_invalid_fields_raise(change: dict[str, object], message: str) -> None:
    fields: dict[str, object] = {
        "K": K0,
        "dist": (),
        "R": np.eye(3),
        "t": np.zeros(3),
        "width": 640,
        "height": 480,
    }
    fields.update(change)
    with pytest.raises(ValueError, match=message):
        Camera(**fields)  # type: ignore[arg-type]


def test_properties() -> None:
    cam = _camera(DIST["5"])
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (812.5, 790.0, 331.25, 244.75)
    np.testing.assert_allclose(cam.center, [4.0, -3.0, 2.5], atol=1e-12)
    np.testing.assert_allclose(cam.P, K0 @ np.column_stack([cam.R, cam.t]))
    assert cam.has_distortion and not _camera().has_distortion
    assert not _camera(np.zeros(5)).has_distortion
    np.testing.assert_allclose(rodrigues(cam.rvec), cam.R, atol=1e-15)


# ---------------------------------------------------------------- projection vs OpenCV


@pytest.mark.parametrize("dist_name", list(DIST))
def test_project_matches_cv2(dist_name: str) -> None:
    rng = np.random.default_rng(1)
    cam = _camera(DIST[dist_name])
    X = _points_in_front(cam, 500, rng)
    expected, _ = cv2.projectPoints(X, cam.rvec, cam.t, cam.K, cam.dist)
    np.testing.assert_allclose(cam.project(X), expected[:, 0], rtol=0, atol=1e-9)


def test_project_without_distortion_is_pinhole() -> None:
    rng = np.random.default_rng(2)
    cam = _camera(DIST["8 rational"])
    X = _points_in_front(cam, 50, rng)
    h = np.column_stack([X, np.ones(len(X))]) @ cam.P.T
    np.testing.assert_allclose(cam.project(X, distort=False), h[:, :2] / h[:, 2:], atol=1e-9)


def test_project_shapes_and_points_behind() -> None:
    cam = _camera()
    target = np.array([0.2, 0.4, 1.0])
    assert cam.project(target).shape == (2,)
    assert cam.to_camera(target).shape == (3,)
    behind = 2 * cam.center - target
    uv = cam.project(np.stack([target, behind]))
    assert uv.shape == (2, 2)
    assert np.all(np.isfinite(uv[0])) and np.all(np.isnan(uv[1]))
    assert cam.in_image(uv).tolist() == [True, False]
    at_origin = Camera(K=K0, dist=DIST["5"], R=np.eye(3), t=np.zeros(3), width=640, height=480)
    assert np.all(np.isnan(at_origin.project(np.array([[1.0, 2.0, 0.0], [0.0, 0.0, -1.0]]))))
    with pytest.raises(ValueError, match="shape"):
        cam.project(np.zeros((4, 2)))


def test_in_image_bounds() -> None:
    cam = _camera()
    uv = np.array(
        [
            [-0.5, -0.5],
            [639.49, 479.49],
            [639.5, 0.0],
            [0.0, 479.5],
            [-0.51, 10.0],
            [np.nan, 1.0],
        ]
    )
    assert cam.in_image(uv).tolist() == [True, True, False, False, False, False]
    assert bool(cam.in_image([320.0, 240.0]))


@pytest.mark.parametrize("dist_name", list(DIST))
def test_undistort_inverts_project_and_matches_cv2(dist_name: str) -> None:
    rng = np.random.default_rng(3)
    cam = _camera(DIST[dist_name])
    X = _points_in_front(cam, 300, rng)
    uv = cam.project(X)
    x_cam = cam.to_camera(X)
    ideal = x_cam[:, :2] / x_cam[:, 2:]
    xy = cam.undistort_pixels(uv)
    np.testing.assert_allclose(xy, ideal, atol=1e-10)
    np.testing.assert_allclose(
        cam.undistort_pixels(uv, to_pixels=True),
        cam.project(X, distort=False),
        atol=1e-7,
    )
    criteria = (cv2.TERM_CRITERIA_COUNT, 20, 0.0)
    expected = cv2.undistortPoints(uv.reshape(-1, 1, 2), cam.K, cam.dist, criteria=criteria)[:, 0]
    np.testing.assert_allclose(xy, expected, atol=1e-6)


def test_distort_normalized_then_undistort() -> None:
    cam = _camera(DIST["12 thin prism"])
    xy = np.random.default_rng(4).uniform(-0.35, 0.35, size=(100, 2))
    uv = cam._normalized_to_pixels(cam.distort_normalized(xy))
    np.testing.assert_allclose(cam.undistort_pixels(uv), xy, atol=1e-10)


# ---------------------------------------------------------------- rotations


def _random_axis(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


ANGLES = [
    0.0,
    1e-12,
    1e-8,
    1e-4,
    0.3,
    1.0,
    math.pi / 2,
    2.5,
    math.pi - 1e-3,
    math.pi - 1e-7,
    math.pi - 1e-12,
    math.pi,
]


@pytest.mark.parametrize("angle", ANGLES)
def test_rodrigues_matches_cv2(angle: float) -> None:
    rng = np.random.default_rng(5)
    for _ in range(20):
        rvec = _random_axis(rng) * angle
        expected, _ = cv2.Rodrigues(rvec)
        R = rodrigues(rvec)
        np.testing.assert_allclose(R, expected, atol=1e-14)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)


@pytest.mark.parametrize("angle", ANGLES)
def test_rotation_to_rvec_matches_cv2(angle: float) -> None:
    rng = np.random.default_rng(6)
    for _ in range(20):
        rvec = _random_axis(rng) * angle
        R = rodrigues(rvec)
        ours = rotation_to_rvec(R)
        # exact inverse, for every angle
        np.testing.assert_allclose(rodrigues(ours), R, atol=1e-14)
        cv_rvec = cv2.Rodrigues(R)[0].ravel()
        if 1e-5 < angle < math.pi - 1e-3:
            np.testing.assert_allclose(ours, rvec, atol=1e-12)
            np.testing.assert_allclose(ours, cv_rvec, atol=1e-12)
        elif angle >= math.pi - 1e-3:
            # near pi, +axis*theta and -axis*theta are (almost) the same rotation;
            # OpenCV may pick either sign there.
            assert min(np.abs(ours - cv_rvec).max(), np.abs(ours + cv_rvec).max()) < 1e-6
            assert abs(np.linalg.norm(ours) - angle) < 1e-9
        else:  # OpenCV snaps tiny angles to 0; ours keeps them
            np.testing.assert_allclose(ours, rvec, atol=1e-15)
            np.testing.assert_allclose(cv_rvec, 0.0, atol=1e-5)


def test_from_rvec() -> None:
    cam = Camera.from_rvec(
        [0.1, -0.2, 0.3], [[0.5], [0.1], [3.0]], K=K0, width=640, height=480, name="a"
    )
    np.testing.assert_allclose(cam.R, cv2.Rodrigues(np.array([0.1, -0.2, 0.3]))[0], atol=1e-15)
    np.testing.assert_allclose(cam.rvec, [0.1, -0.2, 0.3], atol=1e-15)
    assert cam.t.tolist() == [0.5, 0.1, 3.0] and cam.name == "a" and cam.dist.size == 0


# ---------------------------------------------------------------- look_at, intrinsics, scaling


@pytest.mark.parametrize(
    ("position", "target", "up"),
    [
        ([4.0, -3.0, 2.5], [0.2, 0.4, 1.0], [0, 0, 1]),
        ([0.0, 0.0, 5.0], [1.0, 0.0, 0.0], [0, 0, 1]),
        ([1.0, 2.0, 3.0], [-1.0, 0.5, 0.0], [0, 1, 1]),
        ([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], [0, 1, 0]),  # straight down
    ],
)
def test_look_at(position: list[float], target: list[float], up: list[float]) -> None:
    cam = Camera.look_at(position, target, up, K=K0, width=640, height=480)
    np.testing.assert_allclose(
        cam.project(np.array(target, dtype=float)), [cam.cx, cam.cy], atol=1e-9
    )
    np.testing.assert_allclose(cam.center, position, atol=1e-12)
    view = np.subtract(target, position) / np.linalg.norm(np.subtract(target, position))
    up_n = np.asarray(up, dtype=float) / np.linalg.norm(up)
    expected_down = -(up_n - (up_n @ view) * view)
    expected_down /= np.linalg.norm(expected_down)
    down_world = cam.R[1]  # camera +y axis in world coordinates
    np.testing.assert_allclose(down_world, expected_down, atol=1e-12)
    np.testing.assert_allclose(cam.R[2], view, atol=1e-12)
    assert np.linalg.det(cam.R) == pytest.approx(1.0, abs=1e-12)


def test_look_at_up_appears_up_in_the_image() -> None:
    cam = Camera.look_at([5.0, 0.0, 1.5], [0.0, 0.0, 1.5], K=K0, width=640, height=480)
    low, high = cam.project(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]]))
    assert high[1] < low[1]  # higher in the world = smaller row
    assert abs(high[0] - low[0]) < 1e-9
    left, right = cam.project(np.array([[0.0, -1.0, 1.5], [0.0, 1.0, 1.5]]))
    assert left[0] < right[0]  # looking along -x with z up, +y world is image right


def test_look_at_errors() -> None:
    with pytest.raises(ValueError, match="same point"):
        look_at_rotation([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="parallel"):
        Camera.look_at([0.0, 0.0, 5.0], [0.0, 0.0, 0.0], K=K0, width=640, height=480)
    with pytest.raises(ValueError, match="parallel"):
        look_at_rotation([0.0, 0.0, 0.0], [0.0, 0.0, 2.0], up=[0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="non-zero"):
        look_at_rotation([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], up=[0.0, 0.0, 0.0])


def test_intrinsics_from_hfov() -> None:
    K = intrinsics_from_hfov(math.radians(90.0), 640, 480)
    np.testing.assert_allclose(K, [[320.0, 0.0, 319.5], [0.0, 320.0, 239.5], [0.0, 0.0, 1.0]])
    cam = Camera(K=K, dist=(), R=np.eye(3), t=np.zeros(3), width=640, height=480)
    # the left and right image edges (-0.5 and W-0.5) are at +-45 degrees
    np.testing.assert_allclose(
        cam.project(np.array([[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0]]))[:, 0], [-0.5, 639.5]
    )
    with pytest.raises(ValueError):
        intrinsics_from_hfov(math.pi, 640, 480)


@pytest.mark.parametrize("factor", [0.5, 0.25, 2.0, 1.5])
def test_scaled_keeps_pixel_centres(factor: float) -> None:
    rng = np.random.default_rng(7)
    cam = _camera(DIST["5"])
    small = cam.scaled(factor)
    assert (small.width, small.height) == (round(640 * factor), round(480 * factor))
    X = _points_in_front(cam, 100, rng)
    np.testing.assert_allclose(small.project(X), (cam.project(X) + 0.5) * factor - 0.5, atol=1e-9)
    assert small.name == cam.name and np.array_equal(small.dist, cam.dist)


def test_scaled_rejects_fractional_sizes() -> None:
    with pytest.raises(ValueError, match="not a positive integer"):
        _camera().scaled(0.33)
    with pytest.raises(ValueError, match="positive"):
        _camera().scaled(0.0)


# ---------------------------------------------------------------- Blender


def _rel_close(a: np.ndarray, b: np.ndarray, rel: float = 1e-9) -> bool:
    scale = max(1.0, float(np.max(np.abs(b))))
    return bool(np.max(np.abs(a - b)) <= rel * scale)


@st.composite
def _random_cameras(draw: st.DrawFn) -> Camera:
    width = draw(st.integers(16, 4096))
    height = draw(st.integers(16, 4096))
    fx = draw(st.floats(0.3, 5.0)) * width
    fy = fx * draw(st.one_of(st.floats(0.5, 0.99), st.floats(1.01, 2.0), st.just(1.0)))
    cx = (width - 1) / 2 + draw(st.floats(-0.3, 0.3)) * width
    cy = (height - 1) / 2 + draw(st.floats(-0.3, 0.3)) * height
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    rvec = _random_axis(rng) * rng.uniform(0.0, math.pi)
    t = rng.uniform(-10.0, 10.0, size=3)
    return Camera.from_rvec(rvec, t, K=K, width=width, height=height, name="c")


@settings(max_examples=200, deadline=None)
@given(
    camera=_random_cameras(),
    fit=st.sampled_from(["HORIZONTAL", "VERTICAL"]),
    sensor=st.floats(5.0, 50.0),
)
def test_blender_round_trip(camera: Camera, fit: str, sensor: float) -> None:
    params = to_blender(camera, sensor_width_mm=sensor, sensor_fit=fit)  # type: ignore[arg-type]
    assert params.pixel_aspect_x >= 1.0 and params.pixel_aspect_y >= 1.0
    assert min(params.pixel_aspect_x, params.pixel_aspect_y) == 1.0
    assert params.sensor_fit == fit
    assert (params.resolution_x, params.resolution_y) == (camera.width, camera.height)
    back = from_blender(params, name="c")
    assert _rel_close(back.K, camera.K), (back.K, camera.K)
    assert _rel_close(back.R, camera.R)
    assert _rel_close(back.t, camera.t)
    assert back.width == camera.width and back.height == camera.height and back.dist.size == 0


def test_to_blender_hand_computed() -> None:
    K = np.array([[1000.0, 0.0, 329.5], [0.0, 800.0, 259.5], [0.0, 0.0, 1.0]])
    cam = Camera(K=K, dist=(), R=np.eye(3), t=[0.0, 0.0, 0.0], width=640, height=480)
    h = to_blender(cam, sensor_width_mm=32.0, sensor_fit="HORIZONTAL")
    assert (h.pixel_aspect_x, h.pixel_aspect_y) == (1.0, 1.25)
    assert h.lens_mm == pytest.approx(1000.0 * 32.0 / 640.0)
    assert h.shift_x == pytest.approx(-10.0 / 640.0)
    assert h.shift_y == pytest.approx(20.0 / 640.0 * 1.25)
    v = to_blender(cam, sensor_width_mm=32.0, sensor_fit="VERTICAL")
    view = 1.25 * 480
    assert v.lens_mm == pytest.approx(1000.0 * v.sensor_height_mm / view)
    assert v.lens_mm == pytest.approx(h.lens_mm)
    assert v.shift_x == pytest.approx(-10.0 / view)
    # identity OpenCV pose: Blender camera at origin looking down world +z, +y down
    M = np.array(h.matrix_world)
    np.testing.assert_allclose(M, np.diag([1.0, -1.0, -1.0, 1.0]), atol=1e-15)


def test_blender_matrix_world_places_the_camera() -> None:
    cam = _camera()
    M = np.array(to_blender(cam).matrix_world)
    np.testing.assert_allclose(M[:3, 3], cam.center, atol=1e-12)
    np.testing.assert_allclose(-M[:3, 2], cam.R[2], atol=1e-12)  # Blender looks down local -Z
    np.testing.assert_allclose(M[:3, 1], -cam.R[1], atol=1e-12)  # Blender +Y is image up


def test_blender_errors() -> None:
    skewed = Camera(
        K=[[800, 1.0, 320], [0, 800, 240], [0, 0, 1]],
        dist=(),
        R=np.eye(3),
        t=np.zeros(3),
        width=640,
        height=480,
    )
    with pytest.raises(ValueError, match="skew"):
        to_blender(skewed)
    with pytest.raises(ValueError, match="sensor_fit"):
        to_blender(_camera(), sensor_fit="AUTO")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pixel aspects"):
        BlenderCameraParams(
            lens_mm=50.0, sensor_width_mm=36.0, sensor_height_mm=24.0, sensor_fit="HORIZONTAL", shift_x=0.0,
            shift_y=0.0, resolution_x=640, resolution_y=480, pixel_aspect_x=0.5, pixel_aspect_y=1.0,
            matrix_world=np.eye(4),
        )  # fmt: skip


def test_from_blender_tolerates_float32_matrix() -> None:
    cam = _camera()
    params = to_blender(cam)
    m32 = np.array(params.matrix_world, dtype=np.float32).astype(np.float64)
    rough = BlenderCameraParams(**{**params.__dict__, "matrix_world": m32})
    back = from_blender(rough)
    np.testing.assert_allclose(back.R @ back.R.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(back.R, cam.R, atol=1e-6)
