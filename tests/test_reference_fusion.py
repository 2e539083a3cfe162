"""Multi-modal fusion (§4.4): usability classes and the rule bank, with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from mhbench.errors import UserInputError
from mhbench.trackers.reference.fusion import (
    FlowUsability,
    FusionRules,
    colour_usability,
    flow_usability,
)


def test_default_rule_bank_is_fig_8() -> None:
    rules = FusionRules()
    colour = np.array(["good", "good", "bad", "bad"])
    flow = np.array(["good", "bad", "good", "bad"])
    wc, wf = rules.weights(colour, flow)
    assert wc.tolist() == [0.5, 1.0, 0.0, 0.0] and wf.tolist() == [0.5, 0.0, 1.0, 0.0]
    assert rules.lost(colour, flow).tolist() == [False, False, False, True]


def test_user_rules_are_normalised_and_checked() -> None:
    rules = FusionRules(
        {"good/good": (3, 1), "good/bad": (1, 0), "bad/good": (0, 2), "bad/bad": (0, 0)}
    )
    wc, wf = rules.weights(np.array(["good"]), np.array(["good"]))
    assert (wc[0], wf[0]) == (0.75, 0.25)
    with pytest.raises(UserInputError, match="missing \\['bad/bad'\\]"):
        FusionRules({"good/good": (1, 1), "good/bad": (1, 0), "bad/good": (0, 1)})
    with pytest.raises(UserInputError, match="good/bad: weights must be finite and >= 0"):
        FusionRules(
            {"good/good": (1, 1), "good/bad": (-1, 0), "bad/good": (0, 1), "bad/bad": (0, 0)}
        )


def test_colour_is_usable_where_most_of_the_view_weight_is_well_lit() -> None:
    lighting = np.array(["good", "insufficient", "saturated"])
    weight = np.array(
        [
            [1.0, 0.0, 0.0],  # seen only in good light
            [0.2, 1.0, 0.0],  # mostly seen in the dark camera
            [0.5, 0.25, 0.25],  # half in good light: usable
            [0.0, 0.0, 0.0],  # seen nowhere
        ]
    )
    assert colour_usability(lighting, weight).tolist() == ["good", "bad", "good", "bad"]


def test_flow_is_unusable_when_slow_or_close_and_alike() -> None:
    positions = np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0], [0.0, 3.0], [0.4, 3.0]])
    velocities = np.array(
        [
            [1.0, 0.0],  # close to target 1, same direction: bad
            [1.0, 0.1],
            [0.05, 0.0],  # slow: bad
            [1.0, 0.0],  # close to target 4, opposite direction: good
            [-1.0, 0.0],
        ]
    )
    result = flow_usability(positions, velocities, FlowUsability(v_st=0.15, d_min=0.8))
    assert result.tolist() == ["bad", "bad", "bad", "good", "good"]
    # a stationary neighbour's flow is told apart by its speed
    near_still = flow_usability(np.array([[0.0, 0.0], [0.3, 0.0]]), np.array([[1, 0], [0, 0]]))
    assert near_still.tolist() == ["good", "bad"]
