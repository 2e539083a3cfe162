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
explicitly wins (``preset=paper``, ``tracks__detection_sigma_m=0.2`` is the
paper with the detection term). `params.resolve` applies them.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from mhbench.errors import UserInputError

from .fusion import DEFAULT_RULES

__all__ = ["DEFAULT_TRACKER_RULES", "PRESETS", "PRESET_KEYS", "preset_values"]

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
                "tracks__detection_sigma_m": 0.0,  # §3.1.4: particles weighed by colour and flow
                "tracks__reacquire_mps": 0.0,
                "detection__legs_threshold": 0.0,
                "background__retake_appearance": False,  # §3.1.3: references keep blending in
                "background__rebuild_refresh": False,  # Eq. 15: a pixel is taken once, when exposed
                "background__relight": False,  # Eq. 12-13: only the targets' regions are left out
                "background__max_foreground": 1.0,  # §4.3: only a class change starts the update
                "fusion__rules": DEFAULT_RULES,  # Fig. 8
                "cues__histogram_parts": 1,  # §3: one 2D colour histogram per region
                "occlusion__region": "obb",  # Eq. 3: the oriented bounding box of the projection
                "fusion__form": "sum",  # Eq. 9 as printed
                "verifier__model": "off",  # the paper's future work
            }
        ),
        "extended": MappingProxyType(
            {
                "tracks__detection_sigma_m": 0.2,
                "tracks__reacquire_mps": 1.0,
                "detection__legs_threshold": 0.2,
                "background__retake_appearance": True,
                "background__rebuild_refresh": True,
                "background__relight": True,
                "background__max_foreground": 0.25,
                "fusion__rules": DEFAULT_TRACKER_RULES,
                "cues__histogram_parts": 2,
                "occlusion__region": "hull",
                "fusion__form": "product",
                "verifier__model": "default",
            }
        ),
    }
)
"""Preset name -> the value of every parameter the presets set, by its nested key
(``<group>__<field>``, `params`)."""

PRESET_KEYS: tuple[str, ...] = tuple(PRESETS["paper"])


def preset_values(preset: str) -> Mapping[str, Any]:
    """The values preset ``preset`` gives its `PRESET_KEYS`; a name not in `PRESETS`
    is refused with the names."""
    if preset not in PRESETS:
        raise UserInputError(
            f"reference tracker: preset must be one of {', '.join(PRESETS)}, got {preset!r}"
        )
    return PRESETS[preset]
