"""Occlusion recovery on small hand-built sequences with the expected values written out."""

from __future__ import annotations

import pandas as pd
import pytest

from mhbench.metrics import clear_matches, occlusion_events, occlusion_recovery, prepare_sequence

FPS = 10.0


def _rows(target: int, frames: range, pred_id: int | None = None) -> list[dict]:
    tid = target if pred_id is None else pred_id
    return [{"frame": f, "target_id": tid, "x": 2.0 * target, "y": 0.0, "z": 0.9} for f in frames]


def _hidden(target: int, camera: str, frames: range, **cols) -> list[dict]:
    base = {"in_frame_fraction": 1.0, "visible_fraction": 0.2, "full_px": 100}
    return [{"frame": f, "camera": camera, "target_id": target, **{**base, **cols}} for f in frames]


def _visible(targets: dict[int, range], cameras=("c0", "c1")) -> list[dict]:
    base = {"in_frame_fraction": 1.0, "visible_fraction": 1.0, "full_px": 100}
    return [
        {"frame": f, "camera": c, "target_id": t, **base}
        for t, frames in targets.items()
        for f in frames
        for c in cameras
    ]


@pytest.fixture
def case():
    """Target 1 (frames 0-9): hidden in c0 at 3-4 and in c1 at 4-5; tracked by id 7 up to
    frame 3, by id 8 at 7, by id 7 again at 8-9. Target 2 (0-5): hidden at 2 and at 5,
    tracked by id 9 throughout. Target 3 (0-5): hidden at 0-1, tracked by id 11 from 2."""
    gt = pd.DataFrame(_rows(1, range(10)) + _rows(2, range(6)) + _rows(3, range(6)))
    pred = pd.DataFrame(
        _rows(1, range(4), 7)
        + _rows(1, range(7, 8), 8)
        + _rows(1, range(8, 10), 7)
        + _rows(2, range(6), 9)
        + _rows(3, range(2, 6), 11)
    )
    hidden = (
        _hidden(1, "c0", range(3, 5))
        + _hidden(1, "c1", range(4, 6))
        + _hidden(2, "c1", range(2, 3))
        + _hidden(2, "c0", range(5, 6))
        + _hidden(3, "c0", range(0, 2))
        # not occlusions: mostly outside the image, or too small to cover a pixel
        + _hidden(2, "c0", range(0, 1), in_frame_fraction=0.3)
        + _hidden(3, "c1", range(4, 5), full_px=0)
    )
    keys = {(r["frame"], r["camera"], r["target_id"]) for r in hidden}
    shown = [
        r
        for r in _visible({1: range(10), 2: range(6), 3: range(6)})
        if (r["frame"], r["camera"], r["target_id"]) not in keys
    ]
    visibility = pd.DataFrame(hidden + shown)
    seq = prepare_sequence(gt, pred, 10, 0.5)
    return seq, visibility


def test_events_are_runs_of_frames_occluded_in_enough_cameras(case) -> None:
    _, visibility = case
    assert occlusion_events(visibility) == [
        (1, 3, 5, ("c0", "c1")),
        (2, 2, 2, ("c1",)),
        (2, 5, 5, ("c0",)),
        (3, 0, 1, ("c0",)),
    ]
    assert occlusion_events(visibility, min_cameras=2) == [(1, 4, 4, ("c0", "c1"))]
    assert occlusion_events(visibility, visible_fraction=0.1) == []


def test_recovery_times_prior_ids_and_censoring(case) -> None:
    seq, visibility = case
    result = occlusion_recovery(seq, clear_matches(seq), visibility, FPS)
    by_key = {(e.target_id, e.start_frame): e for e in result.events}
    e1 = by_key[(1, 3)]
    # prior id 7 (matched at frame 2); search from frame 6: id 8 at 7, id 7 at 8
    assert (e1.prior_id, e1.any_id_frame, e1.same_id_frame) == (7, 7, 8)
    assert e1.any_id_s == pytest.approx(0.1) and e1.same_id_s == pytest.approx(0.2)
    assert not e1.kept_identity
    e2 = by_key[(2, 2)]  # tracked through it: recovered at once, identity kept
    assert (e2.prior_id, e2.any_id_s, e2.same_id_s, e2.kept_identity) == (9, 0.0, 0.0, True)
    e3 = by_key[(2, 5)]  # at the target's last frame: nothing to search, censored
    assert (e3.prior_id, e3.any_id_frame, e3.same_id_frame) == (9, None, None)
    e4 = by_key[(3, 0)]  # never matched before: no prior id
    assert (e4.prior_id, e4.any_id_frame, e4.any_id_s) == (None, 2, 0.0)

    assert result.n_events == 4
    any_id, same_id = result.any_id, result.same_id
    assert (any_id.n_recovered, any_id.n_censored) == (3, 1)  # events 1, 2, 4; 3 censored
    assert any_id.mean_s == pytest.approx(0.1 / 3)
    assert (any_id.median_s, any_id.max_s) == (0.0, pytest.approx(0.1))
    assert (same_id.n_recovered, same_id.n_censored) == (2, 1)  # over events with a prior id
    assert same_id.median_s == pytest.approx(0.1) and same_id.max_s == pytest.approx(0.2)
    assert result.keep_identity_share == pytest.approx(1 / 3)


def test_no_events_gives_nan_summaries(case) -> None:
    seq, visibility = case
    result = occlusion_recovery(seq, clear_matches(seq), visibility.iloc[:0], FPS)
    assert result.n_events == 0 and result.any_id.n_recovered == 0
    assert result.keep_identity_share != result.keep_identity_share  # NaN


def test_bad_camera_count_is_refused(case) -> None:
    with pytest.raises(ValueError, match="min_cameras"):
        occlusion_events(case[1], min_cameras=0)
