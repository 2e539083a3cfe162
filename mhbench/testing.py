"""A conformance kit for tracker plug-ins (in the spirit of scikit-learn's estimator checks).

>>> from mhbench.testing import check_tracker
>>> check_tracker(lambda: MyTracker(seed=3))   # doctest: +SKIP

Each check raises `AssertionError` with a message naming the tracker and the
rule it broke.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from mhbench.camera import Camera
from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker

__all__ = ["check_tracker", "empty_scene"]


def empty_scene(
    n_frames: int = 4, width: int = 64, height: int = 48, protocol: str = "initial"
) -> tuple[SceneInfo, list[MultiViewFrame]]:
    """Two cameras looking at an empty 4 x 4 m floor, and black frames of it, as seen under
    ``protocol`` (one plate, ``good``; an empty trajectories table where the protocol
    hands out ground truth)."""
    from mhbench.protocol import get_protocol

    K = np.array([[50.0, 0.0, (width - 1) / 2], [0.0, 50.0, (height - 1) / 2], [0.0, 0.0, 1.0]])
    cams = tuple(
        Camera.look_at(pos, (0.0, 0.0, 0.9), K=K, width=width, height=height, name=f"cam{i}")
        for i, pos in enumerate(((-2.8, -2.8, 2.6), (2.8, -2.8, 2.6)))
    )
    black = np.zeros((height, width, 3), dtype=np.uint8)
    scene = SceneInfo(
        cameras=cams,
        fps=15.0,
        tracking_area=((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)),
        backgrounds={c.name: {"good": black} for c in cams},
        protocol=protocol,
        trajectories=_no_targets() if get_protocol(protocol).truth_files else None,
    )
    frames = [MultiViewFrame(i, i / 15.0, {c.name: black for c in cams}) for i in range(n_frames)]
    return scene, frames


def _no_targets() -> pd.DataFrame:
    from mhbench.dataset import TRAJECTORIES

    return pd.DataFrame(columns=list(TRAJECTORIES.column_names))


def _run(
    tracker: Tracker, scene: SceneInfo, frames: Sequence[MultiViewFrame]
) -> list[list[TrackedTarget]]:
    tracker.reset(scene)
    return [list(tracker.step(f)) for f in frames]


def check_tracker(
    factory: Callable[[], Tracker],
    scene: SceneInfo | None = None,
    frames: Sequence[MultiViewFrame] | None = None,
) -> None:
    """Check the rules every tracker follows.

    ``factory()`` makes a fresh tracker with fixed parameters (seed
    included). ``scene`` and ``frames`` (with targets in them) default to
    `empty_scene` under the tracker's own protocol (`mhbench.protocol.default_protocol`).
    Checks: ``get_params()`` round-trips through
    `Tracker.from_params` (the constructor, with nested keys for groups); ``step`` returns `TrackedTarget`\\ s with int ids >= 0 and
    finite positions; empty (black) frames give ``[]``; a second ``reset``
    gives the same outputs as the first (reset is idempotent); two fresh
    trackers give identical outputs (a fixed seed reproduces the output).
    """
    tracker = factory()
    name = type(tracker).__name__
    assert isinstance(tracker, Tracker), f"{name} is not a mhbench.tracker.Tracker"
    params = tracker.get_params()
    clone = type(tracker).from_params(**params)
    assert clone.get_params() == params, f"{name}: get_params() does not round-trip: {params}"

    from mhbench.protocol import default_protocol

    empty, black = empty_scene(protocol=default_protocol(type(tracker)))
    outputs = _run(factory(), empty, black)
    assert all(out == [] for out in outputs), f"{name}: empty frames must give [], got {outputs}"

    if scene is None or frames is None:
        scene, frames = empty, black
    first = _run(tracker, scene, frames)
    for i, out in enumerate(first):
        for t in out:
            assert isinstance(t, TrackedTarget), f"{name}: frame {i}: {t!r} is not a TrackedTarget"
            assert isinstance(t.target_id, int) and not isinstance(t.target_id, bool), (
                f"{name}: frame {i}: target_id {t.target_id!r} is not an int"
            )
            assert t.target_id >= 0, f"{name}: frame {i}: negative target_id {t.target_id}"
            assert np.isfinite([t.x, t.y, t.z]).all(), f"{name}: frame {i}: non-finite position {t}"
        ids = [t.target_id for t in out]
        assert len(ids) == len(set(ids)), f"{name}: frame {i}: an id appears twice: {ids}"
    again = _run(tracker, scene, frames)
    assert again == first, f"{name}: a second reset() did not reproduce the first run"
    fresh = _run(factory(), scene, frames)
    assert fresh == first, f"{name}: two trackers with the same parameters gave different outputs"
