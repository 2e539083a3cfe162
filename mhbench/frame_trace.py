"""The keys of a per-frame trace that mhbench's report reads (``frame_trace_``, ``trace.jsonl``).

A tracker may set ``frame_trace_`` after each ``step`` to any JSON-serialisable
dict (`mhbench.harness` writes it into the run folder's ``trace.jsonl``). The
report draws the paper's Fig. 13 and the rebuilds of Fig. 14 from the keys
typed here, which is what the reference tracker writes; each is optional, other
keys are kept in the file and not drawn. A tracker that fills a `FrameTrace`
and the report that reads it share this one definition.
"""

from __future__ import annotations

from typing import TypedDict

__all__ = ["TARGET_NUMBERS", "FrameTrace", "TargetTrace"]


class TargetTrace(TypedDict):
    """One target at its estimate in one frame. ``id``: the predicted id; the numbers are
    null where the cue is not computed."""

    id: int
    colour_distance: float | None
    """Eq. 5: Bhattacharyya distance to the reference histogram, mean over the views
    weighted by visibility."""
    flow_distance: float | None
    """Eq. 7, likewise."""
    log_colour: float | None
    """Eq. 6, the colour log-likelihood (up to a constant)."""
    log_flow: float | None
    """Eq. 8, the flow log-likelihood (up to a constant)."""
    log_fused: float | None
    """Eq. 9 with this frame's rule-bank weights: "with fusion"."""
    log_fixed: float | None
    """Eq. 9 with the fixed weights: "without fusion"."""
    w_colour: float
    w_flow: float
    lost: bool


class FrameTrace(TypedDict, total=False):
    """One frame. ``light_classes`` and ``rebuilding`` are per camera, in the scene's
    camera order."""

    light_classes: list[str] | None
    """``good``, ``bad``, ``insufficient`` or ``saturated``; null: no classifier."""
    rebuilding: list[bool]
    """Whether a background rebuild (§4.3) runs in the camera this frame."""
    scan: bool
    """Whether the detection scan ran this frame (false while it is suspended)."""
    targets: list[TargetTrace]


TARGET_NUMBERS: tuple[str, ...] = tuple(
    k for k in TargetTrace.__annotations__ if k not in ("id", "lost")
)
"""The number fields of a `TargetTrace`, in order."""
