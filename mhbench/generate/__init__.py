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


def generate_all(
    ref: str | Path, out_dir: Path, opts: GenerateOptions, seal: Path | None = None
) -> Iterator[GenerateResult]:
    """Generate every scenario of a file (a sweep gives several), with a progress bar.

    ``seal``: seal each finished dataset in place (`mhbench.dataset.seal.seal_in_place`):
    ``out_dir/<name>`` becomes the public dataset, its truth bundle ``seal/<name>``.
    """
    from mhbench.generate.display import progress_display
    from mhbench.scenario import load_scenarios, resolve_scenario

    for loaded in load_scenarios(resolve_scenario(ref)):
        with progress_display(loaded.scenario.name) as bar:
            result = generate(loaded, out_dir, opts, progress_bar=bar)
            if seal is not None and result.complete:
                from mhbench.dataset.seal import seal_in_place

                seal_in_place(result.path, seal / result.path.name, overwrite=opts.overwrite)
            yield result
