"""The reference tracker's two configurations: ``paper`` and ``extended``.

``paper`` is only what the paper describes (§3-4): particle weights from the
colour and flow likelihoods fused by the Fig. 8 rule bank (Eq. 9 as printed,
a weighted sum; Eq. 17-18), the OBB occlusion test of Eq. 3, one H-S
histogram per region, detections for births and re-detection only, BMUP
with Eq. 12-16 as written, the loss rule of §4.4. Where the text is silent
or ambiguous the sound reading is taken (listed in docs/reference-tracker.md,
"Readings"), and it is the same in both presets.

``extended`` is the paper plus every addition that helped on the ``dev``
suite; each is one parameter away from its paper value, and
docs/reference-tracker.md measures each one's gain by switching it off.

A preset fills every parameter left at ``None``; a parameter given
explicitly wins (``preset="paper", detection_sigma_m=0.2`` is the paper
with the detection term).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from mhbench.errors import UserInputError

from .fusion import DEFAULT_RULES

__all__ = ["DEFAULT_TRACKER_RULES", "PRESETS", "PRESET_KEYS", "resolve_preset"]

DEFAULT_TRACKER_RULES: dict[str, tuple[float, float]] = {
    "good/good": (0.8, 0.2),
    "good/bad": (0.8, 0.2),
    "bad/good": (0.3, 0.7),
    "bad/bad": (0.0, 0.0),
}
"""The extended rule bank: Fig. 8's classes, weights chosen by MOTA on the dev
scenarios (docs/reference-tracker.md). Flow alone pulls a filter off its
target, so bad/good keeps some colour; good/bad keeps the flow cue's small
weight (for a slow target its "no motion" still helps)."""

PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {
        "paper": MappingProxyType(
            {
                "detection_sigma_m": 0.0,  # §3.1.4: particles weighed by colour and flow only
                "legs_threshold": 0.0,
                "reacquire_mps": 0.0,
                "retake_appearance": False,  # §3.1.3: references keep blending in
                "rebuild_refresh": False,  # Eq. 15: a pixel is taken once, when exposed
                "relight": False,  # Eq. 12-13: only the targets' regions are left out
                "max_foreground": 1.0,  # §4.3: only a class change starts the update
                "fusion_rules": DEFAULT_RULES,  # Fig. 8
                "histogram_parts": 1,  # §3: one 2D colour histogram per region
                "occlusion": "obb",  # Eq. 3: the oriented bounding box of the projection
                "fusion": "sum",  # Eq. 9 as printed
            }
        ),
        "extended": MappingProxyType(
            {
                "detection_sigma_m": 0.2,
                "legs_threshold": 0.2,
                "reacquire_mps": 1.0,
                "retake_appearance": True,
                "rebuild_refresh": True,
                "relight": True,
                "max_foreground": 0.25,
                "fusion_rules": DEFAULT_TRACKER_RULES,
                "histogram_parts": 2,
                "occlusion": "hull",
                "fusion": "product",
            }
        ),
    }
)
"""Preset name -> the value of every parameter the presets set."""

PRESET_KEYS: tuple[str, ...] = tuple(PRESETS["paper"])


def resolve_preset(preset: str, given: Mapping[str, Any]) -> dict[str, Any]:
    """The value of every `PRESET_KEYS` parameter: ``given``'s where not None, else the preset's."""
    if preset not in PRESETS:
        raise UserInputError(
            f"reference tracker: preset must be one of {', '.join(PRESETS)}, got {preset!r}"
        )
    values = PRESETS[preset]
    return {k: values[k] if given.get(k) is None else given[k] for k in PRESET_KEYS}
