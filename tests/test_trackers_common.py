"""The vision pieces shared by trackers: background, floor grid, occupancy, detection, Kalman, association.

Known answers on synthetic inputs. `lab_cameras` and `render_people` also
serve tests/test_occupancy_kalman.py: four corner cameras like the paper's
lab and frames in which people are flat-coloured boxes painted far to near.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import cv2
import numpy as np
import pytest

from mhbench.camera import Camera
from mhbench.errors import UserInputError
from mhbench.trackers.common import (
    BackgroundModel,
    BoxModel,
    ConstantVelocityKalman,
    FloorGrid,
    ForegroundParams,
    associate,
    detect_on_floor,
    foreground_mask,
    occupancy,
    project_grid,
)
from mhbench.trackers.common.occupancy import OccupancyCounts

SQUARE = ((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0))
PERSON = BoxModel(
    width_m=0.4, depth_m=0.25, height_m=1.75
)  # a box as slim as a person's silhouette
COLOURS = ((40, 40, 200), (200, 90, 30), (40, 190, 60), (30, 200, 220), (160, 40, 160))


def lab_cameras(width: int = 160, height: int = 120) -> tuple[Camera, ...]:
    """Four cameras high in the corners of a 6 x 6 m room, looking at its centre."""
    f = 105.0 * width / 160
    K = np.array([[f, 0.0, (width - 1) / 2], [0.0, f, (height - 1) / 2], [0.0, 0.0, 1.0]])
    corners = ((-2.8, -2.8), (2.8, -2.8), (2.8, 2.8), (-2.8, 2.8))
    return tuple(
        Camera.look_at(
            (x, y, 2.6), (0.0, 0.0, 0.9), K=K, width=width, height=height, name=f"cam{i}"
        )
        for i, (x, y) in enumerate(corners)
    )


def plate(camera: Camera, level: int = 120) -> np.ndarray:
    """An empty-scene image: a grey floor with a seeded, smooth texture, (H, W, 3) uint8."""
    rng = np.random.default_rng(list(camera.name.encode()))
    noise = cv2.GaussianBlur(rng.normal(0, 12, (camera.height, camera.width)), (0, 0), 3)
    grey = np.clip(level + noise, 0, 255)
    return np.repeat(grey[..., None], 3, axis=2).astype(np.uint8)


def render_people(
    camera: Camera, background: np.ndarray, people: Sequence[tuple[float, float]]
) -> np.ndarray:
    """``background`` with a flat-coloured box ``PERSON`` at each floor point, far ones first."""
    image = background.copy()
    centres = [np.array([x, y, PERSON.centre_z]) for x, y in people]
    order = np.argsort([-camera.to_camera(c)[2] for c in centres], kind="stable")
    for i in order:
        uv = camera.project(PERSON.vertices([people[i]])[0])
        if not np.isfinite(uv).all():
            continue  # behind the camera
        hull = cv2.convexHull(np.round(uv).astype(np.int32))
        cv2.fillConvexPoly(image, hull, COLOURS[i % len(COLOURS)])
    return image


# ---- floor grid


def test_grid_over_a_square_has_the_expected_cells() -> None:
    grid = FloorGrid.over(SQUARE, 0.5)
    steps = np.arange(-1.75, 1.76, 0.5)
    want = np.array([(x, y) for y in steps for x in steps])  # row by row: y, then x
    assert len(grid) == 64
    np.testing.assert_allclose(grid.centres, want, atol=1e-12)
    grown = FloorGrid.over(SQUARE, 0.5, margin_m=0.5)
    assert len(grown) == 100 and grown.centres.min() == pytest.approx(-2.25)


def test_grid_keeps_the_cells_inside_a_triangle() -> None:
    triangle = ((0.0, 0.0), (2.0, 0.0), (0.0, 2.0))
    grid = FloorGrid.over(triangle, 0.5)
    x, y = grid.centres.T
    assert len(grid) == 6  # centres (0.25 + 0.5 i, 0.25 + 0.5 j) with i + j <= 2
    assert np.all(x + y < 2.0) and np.all(x > 0) and np.all(y > 0)


@pytest.mark.parametrize(
    ("polygon", "cell", "margin", "message"),
    [
        (SQUARE[:2], 0.5, 0.0, "tracking_area"),
        (SQUARE, 0.0, 0.0, "cell_m"),
        (SQUARE, 0.5, -1.0, "margin_m"),
    ],
)
def test_bad_grid_input_is_a_user_error(polygon, cell, margin, message) -> None:
    with pytest.raises(UserInputError, match=message):
        FloorGrid.over(polygon, cell, margin)


def _down_camera(**kw: object) -> Camera:
    """A camera 5 m above the origin looking straight down: world x -> u, world y -> -v."""
    K = np.array([[100.0, 0.0, 49.5], [0.0, 100.0, 39.5], [0.0, 0.0, 1.0]])
    return Camera.look_at(
        (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), K=K, width=100, height=80, **kw
    )


def test_box_projects_onto_the_expected_rectangle() -> None:
    grid = FloorGrid(centres=np.array([[0.0, 0.0], [0.4, -0.2], [2.4, 0.0]]), cell_m=0.1)
    box = BoxModel(width_m=0.5, depth_m=0.5, height_m=1.0)
    proj = project_grid(grid, box, [_down_camera()])
    # The top face (1 m up, 4 m from the camera) is the widest: half-size 100 * 0.25 / 4 = 6.25 px.
    # Centre cell: u, v in [43.25, 55.75] x [33.25, 45.75]: pixel centres 44..55, 34..45.
    assert proj.rects[0, 0].tolist() == [44, 34, 56, 46]
    # (0.4, -0.2): u spans [49.5 + 100 * 0.15 / 5, 49.5 + 100 * 0.65 / 4] = [52.5, 65.75] (the
    # near edge from the floor, the far one from the top); v = 39.5 + 100 * [-0.05, 0.45] / 4.
    assert proj.rects[1, 0].tolist() == [53, 39, 66, 51]
    assert proj.visible[:2, 0].all() and proj.in_view[:2, 0] == pytest.approx([1.0, 1.0])
    # x = 2.4: u in [103.25, 115.75] at the top, [92.5, 102.5] at the floor: 7 of 23 columns in view.
    assert proj.rects[2, 0].tolist()[::2] == [93, 100]
    assert 0.0 < proj.in_view[2, 0] < 0.5 and not proj.visible[2, 0]
    assert proj.area_px[0, 0] == 12 * 12


def test_projection_uses_the_lens_distortion_and_drops_boxes_behind() -> None:
    dist = np.array([-0.25, 0.08, 0.001, -0.002, 0.0])
    cam = _down_camera(dist=dist)
    grid = FloorGrid.over(SQUARE, 0.4)
    box = BoxModel()
    proj = project_grid(grid, box, [cam], min_in_view=0.0)
    verts = box.vertices(grid.centres).reshape(-1, 3)
    rvec, _ = cv2.Rodrigues(cam.R)
    uv, _ = cv2.projectPoints(verts, rvec, cam.t, cam.K, dist)  # an independent oracle
    uv = uv.reshape(len(grid), 8, 2)
    x0 = np.clip(np.ceil(uv[..., 0].min(axis=1)), 0, cam.width)
    y1 = np.clip(np.floor(uv[..., 1].max(axis=1)) + 1, 0, cam.height)
    np.testing.assert_array_equal(proj.rects[:, 0, 0], x0)
    np.testing.assert_array_equal(proj.rects[:, 0, 3], np.maximum(y1, proj.rects[:, 0, 1]))
    above = Camera.look_at(
        (0.0, 0.0, 1.0), (0.0, 0.0, 5.0), (0.0, 1.0, 0.0), K=cam.K, width=100, height=80
    )
    behind = project_grid(grid, box, [above])
    assert not behind.visible.any() and (behind.area_px == 0).all()


# ---- occupancy


def test_occupancy_of_a_drawn_cell_is_one_there_and_zero_far_away() -> None:
    cams = lab_cameras()
    grid = FloorGrid.over(SQUARE, 0.1)
    proj = project_grid(grid, BoxModel(), cams)
    c = int(np.argmin(np.hypot(*(grid.centres - (0.3, -0.5)).T)))
    masks = []
    for k, cam in enumerate(cams):
        mask = np.zeros((cam.height, cam.width), np.uint8)
        x0, y0, x1, y1 = proj.rects[c, k]
        mask[y0:y1, x0:x1] = 1
        masks.append(mask)
    occ = occupancy(masks, proj)
    assert occ.fraction.shape == (len(grid), 4) and occ.visible[c].all()
    np.testing.assert_allclose(occ.fraction[c], 1.0)
    assert occ.cameras_over(0.999)[c] == 4 and occ.mean_visible()[c] == pytest.approx(1.0)
    # Far cells may share one camera's line of sight with it, never two cameras'.
    far = np.hypot(*(grid.centres - grid.centres[c]).T) > 1.5
    assert occ.cameras_over(0.5)[far].max() <= 1 and np.median(occ.fraction[far]) == 0.0


def test_occupancy_equals_a_brute_force_count() -> None:
    rng = np.random.default_rng(5)
    cams = lab_cameras(64, 48)
    grid = FloorGrid.over(SQUARE, 0.5)
    proj = project_grid(grid, BoxModel(), cams, min_in_view=0.0)
    masks = [rng.random((48, 64)) < 0.3 for _ in cams]
    occ = occupancy(masks, proj)
    for c in range(len(grid)):
        for k in range(len(cams)):
            x0, y0, x1, y1 = proj.rects[c, k]
            want = masks[k][y0:y1, x0:x1].mean() if proj.visible[c, k] else 0.0
            assert occ.fraction[c, k] == pytest.approx(want)
    with pytest.raises(UserInputError, match="expected 4 masks"):
        occupancy(masks[:3], proj)
    with pytest.raises(UserInputError, match=r"expected \(48, 64\)"):
        occupancy([m[:40] for m in masks], proj)


# ---- background


def test_foreground_finds_a_pasted_square_and_ignores_a_shadow() -> None:
    cam = lab_cameras()[0]
    bg = plate(cam)
    image = bg.copy()
    image[30:70, 50:90] = (60, 80, 170)  # a person's colour
    shaded = image.astype(np.float64)
    shaded[80:110, 20:140] *= 0.7  # a shadow: darker, same colour
    mask = foreground_mask(shaded.astype(np.uint8), bg)
    square = np.zeros_like(mask, dtype=bool)
    square[30:70, 50:90] = True
    iou = np.logical_and(mask, square).sum() / np.logical_or(mask, square).sum()
    assert mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 1}
    assert iou > 0.9 and mask[80:110].sum() == 0


def test_a_dark_target_on_a_grey_floor_is_foreground() -> None:
    bg = plate(lab_cameras()[0])
    image = bg.copy()
    image[40:60, 40:60] = (25, 20, 20)  # dark trousers: same hue as grey, far darker
    mask = foreground_mask(image, bg, ForegroundParams(open_px=0, close_px=0))
    assert mask[42:58, 42:58].all() and mask.sum() <= 24 * 24


def test_the_plate_nearest_in_brightness_is_used() -> None:
    cam = lab_cameras()[0]
    plates = {"bright": plate(cam, 180), "dim": plate(cam, 60)}
    model = BackgroundModel(plates)
    frame = plates["dim"].copy()
    frame[10:30, 10:30] = (0, 0, 255)
    assert model.plate_state(frame) == "dim" and model.has_plates
    mask = model.apply(frame)
    assert mask[12:28, 12:28].all() and mask[40:].sum() == 0
    assert model.plate_state(plates["bright"]) == "bright"
    with pytest.raises(UserInputError, match="differ in size"):
        model.apply(frame[:50])


def test_without_plates_the_median_of_the_first_frames_is_the_background() -> None:
    cam = lab_cameras()[0]
    bg = plate(cam)
    model = BackgroundModel(None, n_median_frames=5)
    assert not model.has_plates
    masks = []
    for i in range(8):
        image = bg.copy()
        x = 10 + 15 * i  # a square that moves on: never the median
        image[50:70, x : x + 12] = (200, 60, 60)
        masks.append(model.apply(image))
    assert masks[0].sum() == 0  # a first frame is its own background
    last = masks[-1]
    assert (
        last[52:68, 117:127].all() and last[:, :110].sum() == 0
    )  # no trace of the earlier squares


def test_bad_foreground_parameters_are_user_errors() -> None:
    with pytest.raises(UserInputError, match="dark_ratio"):
        ForegroundParams(dark_ratio=1.2)
    with pytest.raises(UserInputError, match="odd"):
        ForegroundParams(blur_px=4)
    with pytest.raises(UserInputError, match="uint8"):
        foreground_mask(np.zeros((4, 4)), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(UserInputError, match="scale"):
        ForegroundParams(scale=0.0)


def test_foreground_at_half_scale_keeps_the_square_and_the_full_size() -> None:
    cam = lab_cameras()[0]
    bg = plate(cam)
    image = bg.copy()
    image[30:70, 50:90] = (60, 80, 170)
    full = foreground_mask(image, bg)
    half = foreground_mask(image, bg, ForegroundParams(scale=0.5))
    assert half.shape == full.shape and half.dtype == np.uint8 and set(np.unique(half)) <= {0, 1}
    assert half[32:68, 52:88].all() and half[:26].sum() == 0 and half[74:].sum() == 0
    iou = np.logical_and(half, full).sum() / np.logical_or(half, full).sum()
    assert iou > 0.9


# ---- detection


def _scene_masks(
    people: Sequence[tuple[float, float]],
) -> tuple[list[np.ndarray], tuple[Camera, ...]]:
    cams = lab_cameras()
    masks = []
    for cam in cams:
        bg = plate(cam)
        masks.append(foreground_mask(render_people(cam, bg, people), bg))
    return masks, cams


def test_detection_finds_each_person_once_without_ghosts() -> None:
    people = [(-1.0, -0.6), (0.2, 0.5), (1.1, -0.9), (-0.6, 1.3)]
    masks, cams = _scene_masks(people)
    grid = FloorGrid.over(SQUARE, 0.1, margin_m=0.5)
    proj = project_grid(grid, BoxModel(0.3, 0.3, 1.75), cams)
    person = project_grid(grid, BoxModel(0.48, 0.48, 1.75), cams, 0.0)
    det = detect_on_floor(masks, proj, grid, 0.25, 2, 0.5, explained=person, min_free=0.4)
    assert len(det) == len(people)
    d = np.hypot(*(det.xy[:, None, :] - np.array(people)[None]).transpose(2, 0, 1))
    assert d.min(axis=0).max() < 0.15 and d.min(axis=1).max() < 0.15
    # Without explaining the foreground away the crossings of lines of sight pass as well.
    naive = detect_on_floor(masks, proj, grid, 0.25, 2, 0.5)
    assert len(naive) > len(people) + 2
    none = detect_on_floor([np.zeros_like(m) for m in masks], proj, grid, 0.25)
    assert len(none) == 0 and none.xy.shape == (0, 2)
    with pytest.raises(UserInputError, match="threshold"):
        detect_on_floor(masks, proj, grid, 0.0)


def _slice_masks(cams, xy, low_m: float, high_m: float, width_m: float = 0.4) -> list:
    """Per camera a mask, foreground where a box ``low_m``..``high_m`` above ``xy`` projects."""
    masks = []
    for cam in cams:
        mask = np.zeros((cam.height, cam.width), np.uint8)
        uv = cam.project(BoxModel(width_m, width_m, high_m - low_m, lift_m=low_m).vertices([xy])[0])
        cv2.fillConvexPoly(mask, cv2.convexHull(np.round(uv).astype(np.int32)), 1)
        masks.append(mask)
    return masks


def test_the_legs_slice_keeps_out_what_hangs_in_the_air_not_who_stands_behind_a_desk() -> None:
    cams = lab_cameras()
    grid = FloorGrid.over(SQUARE, 0.1, margin_m=0.5)
    proj = project_grid(grid, BoxModel(0.3, 0.3, 1.75), cams)
    legs = project_grid(grid, BoxModel(0.3, 0.3, 0.45, lift_m=0.45), cams)
    xy = (0.45, -0.35)  # floor x, y (m), a cell centre
    cell = int(np.argmin(np.hypot(*(grid.centres - xy).T)))
    kw = {"threshold": 0.25, "min_cameras": 2, "legs": legs, "legs_threshold": 0.2}

    def found(masks, **extra) -> bool:
        det = detect_on_floor(masks, proj, grid, **{**kw, **extra})
        return bool(len(det)) and np.hypot(*(det.xy - xy).T).min() < 0.15

    standing = _slice_masks(cams, xy, 0.0, 1.75)
    hanging = _slice_masks(cams, xy, 1.1, 1.75)  # the upper part of the box, nothing below
    behind_desk = _slice_masks(cams, xy, 0.75, 1.75)  # a desk hides the lowest 0.75 m
    assert occupancy(hanging, proj).cameras_over(0.25)[cell] == 4  # fills the box enough
    assert found(standing) and found(behind_desk)
    assert not found(hanging)
    assert found(hanging, legs=None)  # without the slice it passes
    # a slice out of view (or mostly explained) does not object
    hidden = dataclasses.replace(legs, visible=np.zeros_like(legs.visible))
    assert found(hanging, legs=hidden)


def test_a_lifted_box_starts_above_the_floor() -> None:
    box = BoxModel(0.4, 0.4, 0.5, lift_m=0.45)
    v = box.vertices([(1.0, 2.0)])[0]
    assert sorted(set(v[:, 2].tolist())) == [0.45, 0.95] and box.centre_z == pytest.approx(0.7)
    with pytest.raises(UserInputError, match="lift_m"):
        BoxModel(lift_m=-0.1)


def test_excluded_cameras_do_not_vote() -> None:
    people = [(0.2, 0.5)]
    masks, cams = _scene_masks(people)
    grid = FloorGrid.over(SQUARE, 0.1)
    proj = project_grid(grid, BoxModel(0.3, 0.3, 1.75), cams)
    person = project_grid(grid, BoxModel(0.48, 0.48, 1.75), cams, 0.0)
    whole = [np.ones_like(m) for m in masks]
    none = [np.zeros_like(m) for m in masks]
    kw = {"explained": person, "min_free": 0.4}
    two_left = detect_on_floor(masks, proj, grid, 0.25, excluded=whole[:2] + none[2:], **kw)
    assert len(two_left) == 1 and np.hypot(*(two_left.xy[0] - people[0])) < 0.15
    one_left = detect_on_floor(masks, proj, grid, 0.25, excluded=whole[:3] + none[3:], **kw)
    assert len(one_left) == 0  # a single camera is not enough (min_cameras = 2)


def test_explained_pixels_count_neither_as_foreground_nor_as_area() -> None:
    cam = _down_camera()
    grid = FloorGrid(centres=np.array([[0.0, 0.0]]), cell_m=0.1)
    proj = project_grid(grid, BoxModel(0.5, 0.5, 1.0), [cam])  # rectangle [34:46, 44:56], 144 px
    mask = np.zeros((80, 100), np.uint8)
    mask[34:46, 44:50] = 1  # the left half is foreground
    excluded = np.zeros_like(mask)
    excluded[34:46, 50:53] = 1  # a quarter of the rectangle is explained
    occ = occupancy([mask], proj, [excluded], min_free=0.5)
    assert occ.fraction[0, 0] == pytest.approx(72 / 108) and occ.visible[0, 0]
    excluded[34:46, 44:47] = 1  # half explained, a quarter of it foreground
    occ = occupancy([mask], proj, [excluded], min_free=0.5)
    assert occ.fraction[0, 0] == pytest.approx(36 / 72) and occ.visible[0, 0]
    excluded[34:40, 47:50] = 1  # more than half explained: the camera no longer sees the cell
    occ = occupancy([mask], proj, [excluded], min_free=0.5)
    assert not occ.visible[0, 0] and occ.fraction[0, 0] == 0.0


def test_occupancy_counts_follow_explained_rectangles_like_a_fresh_count() -> None:
    rng = np.random.default_rng(11)
    cams = lab_cameras(64, 48)
    grid = FloorGrid.over(SQUARE, 0.5)
    proj = project_grid(grid, BoxModel(), cams, min_in_view=0.0)
    masks = [(rng.random((48, 64)) < 0.4).astype(np.uint8) for _ in cams]
    start = [(rng.random((48, 64)) < 0.1).astype(np.uint8) for _ in cams]
    for excluded in (None, start):
        counts = OccupancyCounts(masks, proj, excluded)
        done = [np.zeros((48, 64), np.uint8) if excluded is None else e.copy() for e in start]
        for x0, y0, x1, y1 in ((5, 4, 30, 40), (20, 10, 50, 30), (-3, 40, 70, 60), (9, 9, 9, 20)):
            for k in range(len(cams)):
                counts.explain(k, (x0 + k, y0, x1 + k, y1))
                done[k][max(y0, 0) : y1, max(x0 + k, 0) : x1 + k] = 1
            want = occupancy(masks, proj, done, min_free=0.6)
            got = counts.map(min_free=0.6)
            np.testing.assert_array_equal(got.visible, want.visible)
            np.testing.assert_array_equal(got.fraction, want.fraction)
            assert all(np.array_equal(a, b) for a, b in zip(counts.explained, done, strict=True))
            for k in range(len(cams)):  # the same counts for any rectangles, one by one
                fg, free, area = counts.counts_in(k, proj.rects[:, k])
                np.testing.assert_array_equal(fg, counts.fg_px[:, k])
                np.testing.assert_array_equal(free, counts.free_px[:, k])
                np.testing.assert_array_equal(area, proj.area_px[:, k])


# ---- Kalman filter and association


def test_kalman_follows_a_constant_velocity_point() -> None:
    rng = np.random.default_rng(3)
    kf = ConstantVelocityKalman(dt=1 / 15, accel_std=0.05, meas_std=0.05)
    start = np.array([[-1.0, 0.5], [2.0, 2.0]])
    velocity = np.array([[1.0, -0.5], [0.0, 0.3]])
    x, P = kf.initiate(start + rng.normal(0, 0.05, (2, 2)))
    errors = []
    for k in range(1, 150):
        x, P = kf.predict(x, P)
        truth = start + velocity * k * kf.dt
        x, P = kf.update(x, P, truth + rng.normal(0, 0.05, (2, 2)))
        errors.append(np.abs(x[:, :2] - truth).max())
    np.testing.assert_allclose(x[:, 2:], velocity, atol=0.05)
    assert max(errors[-50:]) < 0.05  # within the measurement noise once the velocity is learnt
    np.testing.assert_allclose(P, P.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(P) > 0)
    with pytest.raises(UserInputError, match="dt"):
        ConstantVelocityKalman(dt=0.0)


def test_association_crossing_missing_and_gated() -> None:
    tracks = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]])
    dets = np.array([[1.05, 0.1], [-0.1, 0.05]])  # listed in the other order; track 2 is missed
    a = associate(tracks, dets, gate_m=0.5)
    assert a.matches.tolist() == [[0, 1], [1, 0]]
    assert a.unmatched_tracks.tolist() == [2] and a.unmatched_detections.tolist() == []
    far = associate(tracks[:1], np.array([[0.9, 0.0]]), gate_m=0.5)
    assert far.matches.shape == (0, 2) and far.unmatched_detections.tolist() == [0]
    empty = associate(np.zeros((0, 2)), dets, gate_m=0.5)
    assert empty.unmatched_detections.tolist() == [0, 1]
    # one gate per track: only the second reaches its detection 0.9 m away
    two = associate(
        np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([[0.9, 0.0], [3.9, 0.0]]), [0.5, 1.0]
    )
    assert two.matches.tolist() == [[1, 1]]


def test_association_pairs_as_many_as_the_gate_allows() -> None:
    # Nearest-first would give track 1 the detection at 0.55 and leave track 0 without one.
    a = associate(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[0.55, 0.0], [1.6, 0.0]]), 0.7)
    assert a.matches.tolist() == [[0, 0], [1, 1]]
