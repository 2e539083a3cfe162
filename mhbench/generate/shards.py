"""Split a scenario's rendering into shards (camera x frame range).

The split depends only on the scenario (never on ``--workers``), so every
run plans the same shards and writes the same manifest.
"""

from __future__ import annotations

from collections.abc import Sequence

from mhbench.generate.job import Shard

__all__ = ["FRAMES_PER_SHARD", "plan_shards"]

FRAMES_PER_SHARD = 60
"""Frames of one camera per shard: long enough to amortise building the scene
(about a second), short enough to balance work over processes."""


def plan_shards(
    cameras: Sequence[str],
    n_frames: int,
    plates: Sequence[tuple[str, int]],
    frames_per_shard: int = FRAMES_PER_SHARD,
) -> list[Shard]:
    """Shards in a fixed order; each camera's first shard also renders its plates."""
    shards = []
    for cam in cameras:
        for start in range(0, n_frames, frames_per_shard):
            stop = min(n_frames, start + frames_per_shard)
            shards.append(
                Shard(
                    id=f"{cam}-{start:06d}",
                    cameras=(cam,),
                    start=start,
                    stop=stop,
                    plates=tuple(plates) if start == 0 else (),
                )
            )
    return shards
