"""The reference tracker's cues, seen from the outside: each one must matter.

On the synthetic walking scene of `test_reference_tracker`, the paper's filter
(no detection term) follows its person on the colour and flow likelihoods alone;
each test also breaks the cue it tests and checks that the same assertion then
fails, so a broken likelihood cannot pass unnoticed.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_reference_tracker import run, walking_scene

import mhbench.trackers.reference.likelihood as likelihood
from mhbench.trackers.reference.fusion import DEFAULT_RULES
from mhbench.trackers.reference.presets import DEFAULT_TRACKER_RULES
from mhbench.trackers.reference.tracker import ReferenceTracker

FLOW_ONLY = {"good/good": [0, 1], "good/bad": [0, 1], "bad/good": [0, 1], "bad/bad": [0, 1]}


def _paper(**params) -> ReferenceTracker:
    return ReferenceTracker.from_params(
        preset="paper", seed=1, particles=300, cues__histogram_scale=0.5, **params
    )


def _errors(tracker: ReferenceTracker, n_frames: int = 24) -> tuple[np.ndarray, set[int], list]:
    """Floor errors, m, of the first reported target after its birth; every id; the outputs."""
    scene, frames, truth = walking_scene(n_frames)
    out = run(tracker, scene, frames)
    errors = [np.hypot(t[0].x - truth[i, 0], t[0].y - truth[i, 1]) for i, t in enumerate(out) if t]
    return np.array(errors), {t.target_id for targets in out for t in targets}, out


def _broken_colour(monkeypatch: pytest.MonkeyPatch) -> None:
    """Eq. 5 broken: every computed distance 0.5, whatever the region holds."""
    real = likelihood.colour_distances

    def constant(cues, rects, reference, active=None):
        d = real(cues, rects, reference, active)
        return np.where(np.isnan(d), np.nan, 0.5)

    monkeypatch.setattr(likelihood, "colour_distances", constant)


def _broken_flow(monkeypatch: pytest.MonkeyPatch) -> None:
    """Eq. 7 broken: every distance 0.5, whatever the motion."""
    real = likelihood.flow_distances
    monkeypatch.setattr(
        likelihood,
        "flow_distances",
        lambda cues, rects, motion: np.full_like(real(cues, rects, motion), 0.5),
    )


def test_the_paper_filter_follows_its_person_on_the_colour_cue(monkeypatch) -> None:
    errors, ids, _ = _errors(_paper())
    # measured: mean 0.136 m, max 0.178 m, one id
    assert ids == {0} and errors[3:].mean() < 0.2 and errors.max() < 0.3, errors.round(3)
    _broken_colour(monkeypatch)
    errors, ids, _ = _errors(_paper())
    # measured: mean 0.741 m, a second id
    assert not (ids == {0} and errors[3:].mean() < 0.2), "a broken colour likelihood went unnoticed"


def test_with_flow_alone_the_filter_picks_up_the_walkers_motion(monkeypatch) -> None:
    """The person walks 1 m/s along x; a filter weighed by flow alone (and no detection
    term) starts at rest and must gain speed from Eq. 7-8."""

    def travelled() -> float:
        _, _, out = _errors(_paper(fusion__rules=FLOW_ONLY))
        xs = [targets[0].x for targets in out if targets and targets[0].target_id == 0]
        return xs[-1] - xs[0]

    assert travelled() > 0.3  # measured 0.49 m (the person walked 1.4 m meanwhile)
    _broken_flow(monkeypatch)
    assert travelled() < 0.15  # measured 0.01 m: the filter stays where it was born


def test_each_preset_weighs_the_cues_with_its_own_rule_bank() -> None:
    """Good light, a walking target: good/good in both banks (Fig. 8: 0.5 / 0.5; the
    extended bank 0.8 / 0.2), as the per-frame trace reports."""
    scene, frames, _ = walking_scene(8)
    for preset, bank in (("paper", DEFAULT_RULES), ("extended", DEFAULT_TRACKER_RULES)):
        tracker = ReferenceTracker.from_params(
            preset=preset, seed=1, particles=300, cues__histogram_scale=0.5
        )
        tracker.reset(scene)
        weights = []
        for f in frames:
            tracker.step(f)
            weights += [(t["w_colour"], t["w_flow"]) for t in tracker.frame_trace_["targets"]]
        assert weights, f"{preset}: no target traced"
        # a newborn target is at rest (flow bad) for a frame or two, then good/good
        assert weights[-1] == pytest.approx(tuple(bank["good/good"]))
        assert set(weights) <= {tuple(bank["good/good"]), tuple(bank["good/bad"])}


def test_redetection_restarts_a_lost_filter_at_its_detection(tmp_path, monkeypatch) -> None:
    """Dim light (colour bad) and flow never usable: the target is lost every frame (§4.4)
    and the paper's filter only predicts; each frame re-detection redraws its particles
    around the detection (std 0.1 m), so it follows the walker. Without the restart it
    stays behind."""
    from test_reference_tracker import brightness_model

    import mhbench.trackers.reference.tracker as tracker_module

    model = brightness_model(tmp_path / "light.json")

    def follow() -> tuple[np.ndarray, np.ndarray]:
        scene, frames, truth = walking_scene(24, dim_from=0)
        for plates in scene.backgrounds.values():  # the empty scene in the dim light
            plates["good"] = (plates["good"] * 0.4).round().astype(np.uint8)
        tracker = _paper(lighting__model=model, fusion__flow_min_speed=10.0)
        tracker.reset(scene)
        errors, spread = [], []
        for f, xy in zip(frames, truth, strict=True):
            out = tracker.step(f)
            if out:
                errors.append(np.hypot(out[0].x - xy[0], out[0].y - xy[1]))
                spread.append(tracker.tracks_.bank.states[0, :, 0].std())
        return np.array(errors), np.array(spread)

    errors, spread = follow()
    # measured: errors 0.04-0.10 m, spread 0.09-0.11 m (the restart's 0.1 m) every frame
    assert errors.max() < 0.15 and np.abs(spread - 0.1).max() < 0.03, (errors, spread)
    monkeypatch.setattr(tracker_module, "redetect", lambda *args, **kwargs: None)
    errors, spread = follow()
    assert errors.max() > 0.5  # measured: 1.26 m, the cloud spreading to 1 m


@pytest.mark.parametrize("preset", ["paper", "extended"])
def test_a_light_change_in_an_empty_room_takes_the_image_as_the_background(preset) -> None:
    """§4.3: "If number of targets N = 0, the background model is updated with the image".
    A rebuild with nothing occupied is complete when it starts; its image must go into
    the background model then (it was never installed: after a blackout the old, dark
    reference stayed and every lit pixel became foreground)."""
    scene, frames, _ = walking_scene(1)
    tracker = ReferenceTracker.from_params(preset=preset, cues__histogram_scale=0.5)
    tracker.reset(scene)
    image = frames[0].images["cam1"]
    dim = (image * 0.3).round().astype(np.uint8)
    tracker.light_._start(1, dim, np.zeros(dim.shape[:2], dtype=bool))
    model = tracker.light_.backgrounds[1]
    assert model.plate_state(dim) == "set"
    assert not model.apply(dim).any()  # the dim room is background now
    assert not tracker.light_.rebuilders[1].active
