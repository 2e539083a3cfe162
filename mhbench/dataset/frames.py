"""What a tracker sees at one instant: the images of every camera."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MultiViewFrame"]


@dataclass(frozen=True)
class MultiViewFrame:
    """The images of all cameras at one frame.

    ``index``: 0-based frame number. ``time``: ``index / fps`` in seconds.
    ``images``: camera name -> (H, W, 3) uint8 BGR array, in calibration
    camera order.
    """

    index: int
    time: float
    images: dict[str, np.ndarray]

    @property
    def camera_names(self) -> tuple[str, ...]:
        """Camera names in calibration order."""
        return tuple(self.images)
