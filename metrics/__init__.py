"""Scoring: one similarity per sequence (`sequence`), then metrics over it (`clear`, `identity`, `hota`)."""

from mhbench.metrics.clear import ClearResult, clear, combine_clear
from mhbench.metrics.hota import ALPHAS, HotaResult, combine_hota, hota
from mhbench.metrics.identity import IdentityResult, combine_identity, identity
from mhbench.metrics.sequence import SequenceData, prepare_sequence, similarity_from_distance

__all__ = [
    "ALPHAS",
    "ClearResult",
    "HotaResult",
    "IdentityResult",
    "SequenceData",
    "clear",
    "combine_clear",
    "combine_hota",
    "combine_identity",
    "hota",
    "identity",
    "prepare_sequence",
    "similarity_from_distance",
]
