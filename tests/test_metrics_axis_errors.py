"""Per-axis errors after the global ID mapping: hand-computed values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mhbench.metrics import axis_errors, global_id_mapping, prepare_sequence

COLS = ["frame", "target_id", "x", "y", "z"]


def test_errors_of_the_mapped_prediction() -> None:
    gt = pd.DataFrame([(f, t, 2.0 * t, 0.0, 0.9) for f in range(4) for t in (1, 2)], columns=COLS)
    # id 30 follows target 1 with +0.1 m in x; id 40 follows target 2 with -0.2 m in y,
    # but is missing in frame 3; id 99 is a stray far away.
    pred = pd.DataFrame(
        [(f, 30, 2.1, 0.0, 0.9) for f in range(4)]
        + [(f, 40, 4.0, -0.2, 0.8) for f in range(3)]
        + [(0, 99, 9.0, 9.0, 0.9)],
        columns=COLS,
    )
    seq = prepare_sequence(gt, pred, 4)
    assert global_id_mapping(seq) == {1: 30, 2: 40}
    e = axis_errors(seq, gt, pred)
    one, two = e.per_target[1], e.per_target[2]
    assert (
        one["x"].n == 4 and one["x"].mean == pytest.approx(0.1) and one["x"].std == pytest.approx(0)
    )
    assert (
        two["y"].n == 3
        and two["y"].rmse == pytest.approx(0.2)
        and two["z"].mean == pytest.approx(-0.1)
    )
    overall_x = np.array([0.1] * 4 + [0.0] * 3)
    assert e.overall["x"].n == 7
    assert e.overall["x"].mean == pytest.approx(overall_x.mean())
    assert e.overall["x"].max_abs == pytest.approx(0.1)
    assert e.overall["y"].p95_abs == pytest.approx(np.percentile([0] * 4 + [0.2] * 3, 95))


def test_nothing_predicted_gives_nan_statistics() -> None:
    gt = pd.DataFrame([(0, 1, 0.0, 0.0, 0.9)], columns=COLS)
    e = axis_errors(
        prepare_sequence(gt, pd.DataFrame(columns=COLS), 1), gt, pd.DataFrame(columns=COLS)
    )
    assert e.mapping == {} and e.overall["x"].n == 0 and np.isnan(e.overall["x"].mean)
