"""Reference tracker, occlusion test (§3.1.3, Eq. 1-3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.errors import UserInputError
from mhbench.trackers.reference.occlusion import (
    REGIONS,
    OcclusionConfig,
    bounding_rects,
    box_vertices,
    occlusion_test,
    project_vertices,
    raster_convex,
)

F, W, H = 100.0, 160, 120


def axis_camera() -> Camera:
    """A camera at the origin looking along world +z (R = I): a box's +-z faces face it."""
    K = np.array([[F, 0.0, (W - 1) / 2], [0.0, F, (H - 1) / 2], [0.0, 0.0, 1.0]])
    return Camera(K=K, dist=(), R=np.eye(3), t=np.zeros(3), width=W, height=H, name="axis")


def room_camera(position, name="room") -> Camera:
    K = np.array([[F, 0.0, (W - 1) / 2], [0.0, F, (H - 1) / 2], [0.0, 0.0, 1.0]])
    return Camera.look_at(position, (0.0, 0.0, 0.9), K=K, width=W, height=H, name=name)


def test_box_vertices_without_and_with_yaw():
    v = box_vertices([[1.0, 2.0, 0.9]], [0.4, 0.2, 1.8])[0]  # width 0.4, depth 0.2
    assert v.shape == (8, 3)
    # yaw 0: depth along x, width along y; vertex j has signs (bit0, bit1, bit2)
    np.testing.assert_allclose(v[0], [0.9, 1.8, 0.0])
    np.testing.assert_allclose(v[7], [1.1, 2.2, 1.8])
    np.testing.assert_allclose(v[1], [1.1, 1.8, 0.0])
    turned = box_vertices([[1.0, 2.0, 0.9]], [0.4, 0.2, 1.8], yaw=[math.pi / 2])[0]
    # facing +y: depth along y, width along -x for the "across" sign
    np.testing.assert_allclose(turned[0], [1.2, 1.9, 0.0], atol=1e-12)
    np.testing.assert_allclose(turned.min(axis=0), [0.8, 1.9, 0.0], atol=1e-12)
    np.testing.assert_allclose(turned.max(axis=0), [1.2, 2.1, 1.8], atol=1e-12)


def test_projection_matches_the_camera_and_rects_bound_it():
    cams = [room_camera((4.0, 0.0, 2.5)), room_camera((0.0, -4.0, 2.5), "b")]
    v = box_vertices([[0.0, 0.0, 0.9], [0.5, 0.5, 0.9]], [0.5, 0.3, 1.8])
    uv = project_vertices(cams, v)
    assert uv.shape == (2, 2, 8, 2)
    np.testing.assert_allclose(uv[1, 0], cams[1].project(v[0]))
    r = bounding_rects(uv)
    np.testing.assert_allclose(r[0, 1], [*uv[0, 1].min(axis=0), *uv[0, 1].max(axis=0)])


def expected_front_rect(x0, x1, y0, y1, z):
    """Pixel bounds of the face z = const of an axis-aligned box seen by `axis_camera`."""
    c = (W - 1) / 2, (H - 1) / 2
    return F * x0 / z + c[0], F * y0 / z + c[1], F * x1 / z + c[0], F * y1 / z + c[1]


@pytest.mark.parametrize("region", REGIONS)
@pytest.mark.parametrize("scale", [1.0, 0.5, 0.25])
def test_box_half_hidden_behind_a_nearer_one(region, scale):
    cam = axis_camera()
    # boxes (depth along x, width along y, height along z = the viewing axis)
    far = [0.0, 0.0, 10.0]  # 1 m cube: front face at z = 9.5 spans u in 79.5 +- 10.53
    near = [-0.5, 0.0, 5.0]  # covers x in [-1, 0], front face at z = 4.5: u <= 79.5
    res = occlusion_test([cam], [far, near], [1.0, 1.0, 1.0], config=OcclusionConfig(region, scale))
    np.testing.assert_allclose(res.rects[0, 0], expected_front_rect(-0.5, 0.5, -0.5, 0.5, 9.5))
    # the far box's silhouette is split exactly at its centre column
    assert res.visible_fraction[0, 0] == pytest.approx(0.5, abs=0.6 * scale / 10.53 + 1e-9)
    assert res.visible_fraction[1, 0] == 1.0
    assert res.in_frame_fraction[:, 0] == pytest.approx([1.0, 1.0], abs=1e-6)
    assert res.order[0].tolist() == [0, 1]  # far first


def test_fully_hidden_and_order_by_distance():
    cam = axis_camera()
    centres = [[0.0, 0.0, 4.0], [0.0, 0.0, 12.0], [0.0, 0.0, 8.0]]
    res = occlusion_test([cam], centres, [1.0, 1.0, 1.0])
    assert res.order[0].tolist() == [1, 2, 0]  # 12 m, 8 m, 4 m
    np.testing.assert_allclose(res.distance[:, 0], [4.0, 12.0, 8.0])
    np.testing.assert_allclose(res.visible_fraction[:, 0], [1.0, 0.0, 0.0])
    labels = res.labels[0]
    assert labels.shape == (30, 40)
    assert set(np.unique(labels).tolist()) == {-1, 0}


def test_order_is_per_camera():
    cams = [room_camera((4.0, 0.0, 2.5), "east"), room_camera((-4.0, 0.0, 2.5), "west")]
    res = occlusion_test(cams, [[1.0, 0.0, 0.9], [-1.0, 0.0, 0.9]], [0.5, 0.3, 1.8])
    assert res.order.tolist() == [[1, 0], [0, 1]]
    # from the east camera the east box hides most of the west one, and mirrored
    assert res.visible_fraction[1, 0] < 0.5
    assert res.visible_fraction[0, 0] == 1.0 and res.visible_fraction[1, 1] == 1.0
    assert res.visible_fraction[0, 1] == pytest.approx(res.visible_fraction[1, 0])


def test_in_frame_fraction_and_behind_the_camera():
    # principal point on the right image edge (u = W - 0.5): an on-axis box is half out
    K = np.array([[F, 0.0, W - 0.5], [0.0, F, (H - 1) / 2], [0.0, 0.0, 1.0]])
    cam = Camera(K=K, dist=(), R=np.eye(3), t=np.zeros(3), width=W, height=H)
    res = occlusion_test([cam], [[0.0, 0.0, 10.0], [0.0, 0.0, -5.0]], [1.0, 1.0, 1.0])
    assert res.in_frame_fraction[0, 0] == pytest.approx(0.5, abs=1e-5)
    assert res.visible_fraction[0, 0] == 1.0  # of what is inside the image
    assert res.weight[0, 0] == pytest.approx(0.5, abs=1e-5)
    assert res.visible_fraction[1, 0] == 0.0 and res.in_frame_fraction[1, 0] == 0.0
    assert np.all(np.isnan(res.rects[1, 0]))


def test_regions_nest_for_a_tilted_view():
    cam = room_camera((3.0, 2.0, 3.0))
    areas = {}
    for region in REGIONS:
        res = occlusion_test(
            [cam], [[0.0, 0.0, 0.9]], [0.5, 0.3, 1.8], config=OcclusionConfig(region)
        )
        areas[region] = int(np.count_nonzero(res.labels[0] == 0))
    assert areas["hull"] < areas["obb"] <= areas["aabb"] * 1.2
    assert areas["hull"] < areas["aabb"]


def test_raster_convex_counts_cell_centres():
    square = np.array([[0.5, 0.5], [3.5, 0.5], [3.5, 2.5], [0.5, 2.5]])
    tri = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]])  # x + y <= 4, boundary included
    tiny = np.array([[0.2, 0.2], [0.8, 0.2], [0.5, 0.8]])  # holds no cell centre
    cover = raster_convex([square, tri, tiny], (5, 6))
    assert cover.shape == (3, 5, 6)
    expected_square = np.zeros((5, 6), dtype=bool)
    expected_square[1:3, 1:4] = True  # rows 1..2, columns 1..3
    np.testing.assert_array_equal(cover[0], expected_square)
    rows, cols = np.indices((5, 6))
    np.testing.assert_array_equal(cover[1], rows + cols <= 4)
    assert not cover[2].any()
    assert raster_convex([], (5, 6)).shape == (0, 5, 6)


def test_config_is_validated():
    with pytest.raises(UserInputError, match="occlusion region"):
        OcclusionConfig(region="circle")
    with pytest.raises(UserInputError, match="occlusion scale"):
        OcclusionConfig(scale=2.0)
