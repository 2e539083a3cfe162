"""``mhbench generate``: render a scenario in Blender into a dataset with zero-error ground truth.

The host plans everything (camera models, motion, light power per frame,
shards); Blender workers (`mhbench.blender_scenes.worker`) build the scene
and render raw passes; the host turns them into the dataset folder.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from mhbench.generate.pipeline import PRESETS, GenerateOptions, GenerateResult, generate

__all__ = ["PRESETS", "GenerateOptions", "GenerateResult", "generate", "generate_all"]


def generate_all(ref: str | Path, out_dir: Path, opts: GenerateOptions) -> Iterator[GenerateResult]:
    """Generate every scenario of a file (a sweep gives several), with a progress bar."""
    from mhbench.generate.display import progress_display
    from mhbench.scenario import load_scenarios, resolve_scenario

    for loaded in load_scenarios(resolve_scenario(ref)):
        with progress_display(loaded.scenario.name) as bar:
            yield generate(loaded, out_dir, opts, progress_bar=bar)
