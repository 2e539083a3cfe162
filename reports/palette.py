"""One colour per ground-truth target, shared by every plot and thumbnail of a report.

A predicted track takes the colour of the ground-truth target it is mapped
to; unmapped tracks are grey.
"""

from __future__ import annotations

__all__ = ["UNMAPPED", "bgr", "colour_of"]

# Matplotlib's tab10 without its grey, which is kept for unmapped tracks.
_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
)
UNMAPPED = "#7f7f7f"


def colour_of(target_ids: list[int], target_id: int | None) -> str:
    """Hex colour of ``target_id`` among the sorted ``target_ids`` (grey for None/unknown)."""
    if target_id is None or target_id not in target_ids:
        return UNMAPPED
    return _COLOURS[target_ids.index(target_id) % len(_COLOURS)]


def bgr(hex_colour: str) -> tuple[int, int, int]:
    """``#rrggbb`` as an OpenCV (b, g, r) tuple."""
    r, g, b = (int(hex_colour[i : i + 2], 16) for i in (1, 3, 5))
    return b, g, r
