"""Write the lighting classifier's committed held-out set: a few labelled images of each dataset.

Run: .venv/bin/python benchmarks/lighting_heldout.py DATASET... -o FILE.json
     [--per-class N] [--borders M] [--seed S]

From every image of each dataset's ``ground_truth/lighting.csv``, draws at
most ``--per-class`` images of each lighting class, plus at most
``--borders`` of the images near a class border that the first draw missed
(a light level within a factor 1.25 of 0.3, or a clipped share within 0.05
of 0.5: the default ``outputs.lighting_thresholds``; where the classifier
errs, docs/lighting-classifier.md), each draw seeded per dataset by
``--seed`` and the dataset's name, so adding a dataset does not change the
others' draw. It writes their V-histogram pixel counts (32 bins), labels,
cameras, frames, light levels and clipped shares, with each dataset's
manifest sha256 and this command, to ``FILE.json``
(``mhbench.trackers.reference.lighting.save_lighting_sets``). The shipped
model's accuracy test (tests/test_lighting_classifier.py) scores the shipped
model on ``trackers/reference/data/lighting_heldout.json``, written by the
command in docs/lighting-classifier.md; ``mhbench score-lighting FILE.json``
scores any model on it. The datasets must not be ones the model was trained on.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import zlib
from pathlib import Path

import numpy as np

from mhbench.errors import MhbenchError
from mhbench.trackers.reference.lighting import (
    DEFAULT_BINS,
    LightingImages,
    lighting_images,
    save_lighting_sets,
    stratified_sample,
)


def near_border(images: LightingImages) -> np.ndarray:
    """(n,) bool: a light level within a factor 1.25 of 0.3, or a clipped share within 0.05 of 0.5."""
    level, clipped = images.light_level, images.clipped
    with np.errstate(invalid="ignore"):
        return ((level >= 0.3 / 1.25) & (level <= 0.3 * 1.25)) | (np.abs(clipped - 0.5) <= 0.05)


def _portable(datasets: list[Path]) -> list[str]:
    """The dataset folders as recorded in the provenance: relative to their common
    folder, written ``DATA/...`` (no path of the machine that drew the set)."""
    folders = [p.resolve() for p in datasets]
    root = Path(os.path.commonpath([p.parent for p in folders]))
    return [f"DATA/{p.relative_to(root).as_posix()}" for p in folders]


def _relative(path: Path) -> str:
    """``path`` relative to the working folder when inside it, else its file name."""
    try:
        return path.resolve().relative_to(Path.cwd()).as_posix()
    except ValueError:
        return path.name


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("datasets", nargs="+", type=Path, help="dataset folders")
    parser.add_argument("-o", "--output", type=Path, required=True, help="JSON file to write")
    parser.add_argument("--per-class", type=int, default=12, help="images per class and dataset")
    parser.add_argument("--borders", type=int, default=12, help="border images per dataset")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draw")
    args = parser.parse_args(argv)
    options = ["--per-class", str(args.per_class), "--borders", str(args.borders)]
    command = shlex.join(
        [
            "python",
            "benchmarks/lighting_heldout.py",
            *_portable(args.datasets),
            *["-o", _relative(args.output), *options, "--seed", str(args.seed)],
        ]
    )
    try:
        sets = []
        for path in args.datasets:
            images = lighting_images(path, DEFAULT_BINS, every_image=True)
            rng = np.random.default_rng([args.seed, zlib.crc32(images.name.encode())])
            chosen = stratified_sample(images.labels, args.per_class, rng)
            rest = np.setdiff1d(np.flatnonzero(near_border(images)), chosen)
            extra = rng.choice(rest, size=min(args.borders, len(rest)), replace=False)
            sample = images.subset(np.sort(np.concatenate([chosen, extra])))
            counts = {str(c): int(np.sum(sample.labels == c)) for c in dict.fromkeys(sample.labels)}
            print(
                f"{images.name}: {len(sample.labels)} of {len(images.labels)} images {counts}, "
                f"{len(extra)} near a border"
            )
            sets.append(sample)
        provenance = {
            "command": command,
            "per_class": args.per_class,
            "borders": args.borders,
            "seed": args.seed,
        }
        save_lighting_sets(sets, args.output, provenance)
    except MhbenchError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {sum(len(s.labels) for s in sets)} images to {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
