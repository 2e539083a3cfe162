"""Split a scenario's rendering into shards: frame ranges, each rendered for every camera.

A shard renders all cameras of its frames from one built scene (one
``frame_set`` per frame, Cycles' persistent data shared between the
cameras). The split depends only on the scenario (never on ``--workers``),
so every run plans the same shards and writes the same manifest.
"""

from __future__ import annotations

from collections.abc import Sequence

from mhbench.generate.job import Shard

__all__ = ["FRAMES_PER_SHARD", "plan_shards"]

FRAMES_PER_SHARD = 30
"""Frames per shard: long enough to amortise starting Blender and building the
scene (about 0.6 s measured), short enough to spread a 300-frame scenario over
several processes and to lose little when a run is interrupted."""


def plan_shards(
    cameras: Sequence[str],
    n_frames: int,
    plates: Sequence[tuple[str, int]],
    frames_per_shard: int = FRAMES_PER_SHARD,
    calibration_scale: int | None = None,
) -> list[Shard]:
    """Shards in frame order; the first also renders the empty-scene plates and, with
    ``calibration_scale``, the lighting calibration renders."""
    return [
        Shard(
            id=f"frames-{start:06d}",
            cameras=tuple(cameras),
            start=start,
            stop=min(n_frames, start + frames_per_shard),
            plates=tuple(plates) if start == 0 else (),
            calibration_scale=calibration_scale if start == 0 else None,
        )
        for start in range(0, n_frames, frames_per_shard)
    ]
