"""Scoring: one similarity per sequence (`sequence`), then metrics over it (`clear`)."""

from mhbench.metrics.clear import ClearResult, clear, combine_clear
from mhbench.metrics.sequence import SequenceData, prepare_sequence, similarity_from_distance

__all__ = [
    "ClearResult",
    "SequenceData",
    "clear",
    "combine_clear",
    "prepare_sequence",
    "similarity_from_distance",
]
