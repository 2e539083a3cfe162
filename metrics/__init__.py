"""Scoring: one similarity per sequence (`sequence`), then metrics over it (`clear`, `identity`, `hota`)."""

from mhbench.metrics.axis_errors import AxisErrors, AxisStats, axis_errors
from mhbench.metrics.clear import ClearResult, clear, combine_clear
from mhbench.metrics.hota import ALPHAS, HotaResult, combine_hota, hota
from mhbench.metrics.identity import (
    IdentityResult,
    combine_identity,
    global_id_mapping,
    identity,
    identity_and_mapping,
)
from mhbench.metrics.sequence import SequenceData, prepare_sequence, similarity_from_distance

__all__ = [
    "ALPHAS",
    "AxisErrors",
    "AxisStats",
    "ClearResult",
    "HotaResult",
    "IdentityResult",
    "SequenceData",
    "axis_errors",
    "clear",
    "combine_clear",
    "combine_hota",
    "combine_identity",
    "global_id_mapping",
    "hota",
    "identity",
    "identity_and_mapping",
    "prepare_sequence",
    "similarity_from_distance",
]
