"""Scoring: one similarity per sequence (`sequence`), then metrics over it (`clear`,
`identity`, `hota`, `axis_errors`, `occlusion`, `lighting`)."""

from mhbench.metrics.axis_errors import AxisErrors, AxisStats, axis_errors
from mhbench.metrics.clear import (
    ClearResult,
    clear,
    clear_and_matches,
    clear_matches,
    combine_clear,
)
from mhbench.metrics.headline import headline
from mhbench.metrics.hota import ALPHAS, HotaResult, combine_hota, hota
from mhbench.metrics.identity import (
    IdentityResult,
    combine_identity,
    global_id_mapping,
    identity,
    identity_and_mapping,
)
from mhbench.metrics.lighting import (
    ConditionScore,
    LightChange,
    LightingRobustness,
    frame_conditions,
    lighting_robustness,
)
from mhbench.metrics.occlusion import (
    OcclusionEvent,
    OcclusionRecovery,
    RecoveryStats,
    occlusion_events,
    occlusion_recovery,
)
from mhbench.metrics.sequence import SequenceData, prepare_sequence, similarity_from_distance

__all__ = [
    "ALPHAS",
    "AxisErrors",
    "AxisStats",
    "ClearResult",
    "ConditionScore",
    "HotaResult",
    "IdentityResult",
    "LightChange",
    "LightingRobustness",
    "OcclusionEvent",
    "OcclusionRecovery",
    "RecoveryStats",
    "SequenceData",
    "axis_errors",
    "clear",
    "clear_and_matches",
    "clear_matches",
    "combine_clear",
    "combine_hota",
    "combine_identity",
    "frame_conditions",
    "global_id_mapping",
    "headline",
    "hota",
    "identity",
    "identity_and_mapping",
    "lighting_robustness",
    "occlusion_events",
    "occlusion_recovery",
    "prepare_sequence",
    "similarity_from_distance",
]
