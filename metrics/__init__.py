"""Scoring: one similarity per sequence (`sequence`), then metrics over it (`clear`, `identity`)."""

from mhbench.metrics.clear import ClearResult, clear, combine_clear
from mhbench.metrics.identity import IdentityResult, combine_identity, identity
from mhbench.metrics.sequence import SequenceData, prepare_sequence, similarity_from_distance

__all__ = [
    "ClearResult",
    "IdentityResult",
    "SequenceData",
    "clear",
    "combine_clear",
    "combine_identity",
    "identity",
    "prepare_sequence",
    "similarity_from_distance",
]
