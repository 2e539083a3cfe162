"""The person verifier's feature candidates, measured against each other, then the chosen one on held-out scenarios.

Run: .venv/bin/python benchmarks/person_verifier.py --train DS... --heldout DS...
     [--every N] [--cache DIR] [--C C]

1. Every candidate (`verifier.FEATURE_KINDS`: ``shape``, ``hog``,
   ``silhouette``, ``shape+hog``) gets the same labelled floor points of the
   ``--train`` datasets (dev scenarios; `verifier_train.collect_samples`,
   every ``--every``-th frame). Each dataset's first two thirds of frames fit
   the linear SVM, the last third scores it (frames the fit never saw; the
   same scenes, so this choice is a dev choice). Each candidate's C is chosen
   among ``C_GRID`` by 3-fold cross-validation within the fitting frames
   (folds: blocks of 30 frames of a dataset, ``GroupKFold``), by balanced accuracy.
2. The cheapest candidate within `TOLERANCE` of the best balanced accuracy on
   the scoring frames is chosen (the verifier looks at every target every
   frame, and the tracker's speed goal includes it); the milliseconds each
   candidate needs per point (features and decision, median over the points
   of a few frames) are printed beside it.
3. The chosen candidate, refitted on every training frame, is scored on
   every point of the ``--heldout`` datasets (scenarios nothing was chosen
   on): the confusion by object kind.

Printed as markdown tables; nothing here asserts. ``--cache`` keeps each
dataset's collected points (``<name>-every<N>.npz``, plain arrays) so a rerun
skips the tracker pass.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from mhbench.trackers.reference.verifier import FEATURE_KINDS, FeatureSpec, PersonVerifier
from mhbench.trackers.reference.verifier_train import (
    Samples,
    collect_samples,
    fit_person_verifier,
    format_score,
    score_verifier,
)

_BASE = ("shape", "hog", "silhouette")  # computed; shape+hog is their concatenation
C_GRID = (0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0)
TOLERANCE = 0.01
"""A candidate this close to the best balanced accuracy counts as as good."""


def _load(root: Path, every: int, cache: Path | None) -> Samples:
    """The points of one dataset with the three base feature kinds, from ``cache`` if there."""
    file = cache / f"{root.name}-every{every}.npz" if cache else None
    if file is not None and file.exists():
        z = np.load(file, allow_pickle=False)
        return Samples(
            {k: z[k] for k in _BASE},
            z["kind"].astype(object),
            z["frame"],
            z["source"].astype(object),
            z["dataset"].astype(object),
        )
    t0 = time.perf_counter()
    s = collect_samples(root, [FeatureSpec(kind=k) for k in _BASE], every=every)
    print(f"collected {len(s)} points of {root.name} in {time.perf_counter() - t0:.0f} s")
    if file is not None:
        file.parent.mkdir(parents=True, exist_ok=True)
        np.savez(
            file,
            **s.features,
            kind=s.kind.astype(str),
            frame=s.frame,
            source=s.source.astype(str),
            dataset=s.dataset.astype(str),
        )
    return s


def _with_concat(s: Samples) -> Samples:
    f = dict(s.features)
    f["shape+hog"] = np.concatenate([f["shape"], f["hog"]], axis=1)
    return Samples(f, s.kind, s.frame, s.source, s.dataset)


def _fit(kind: str, s: Samples, C: float) -> PersonVerifier:
    return fit_person_verifier(s.features[kind], s.is_person, FeatureSpec(kind=kind), C=C)


def _choose_C(kind: str, s: Samples) -> float:
    """The C of `C_GRID` with the best mean balanced accuracy over 3 folds of ``s``
    (blocks of 30 frames of a dataset; the smaller C on a tie)."""
    from sklearn.model_selection import GroupKFold

    groups = np.array([f"{d}/{f // 30}" for d, f in zip(s.dataset, s.frame, strict=True)])
    folds = list(GroupKFold(n_splits=3).split(s.kind, groups=groups))
    best, best_C = -1.0, C_GRID[0]
    for C in C_GRID:
        accs = []
        for fit, held in folds:
            part = s.subset(fit)
            if len(np.unique(part.is_person)) < 2:
                continue
            accs.append(score_verifier(_fit(kind, part, C), s.subset(held))["balanced_accuracy"])
        if accs and np.nanmean(accs) > best + 1e-12:
            best, best_C = float(np.nanmean(accs)), C
    return best_C


def _ms_per_point(kind: str, root: Path, n_frames: int = 5) -> float:
    """Milliseconds to compute ``kind``'s features at a point, median over a few frames of
    the dataset's images with 5 random floor points each; the masks are a threshold of
    the image (a stand-in for the tracker's: the cost depends on the crops' sizes, not on
    what the masks hold)."""
    from mhbench.dataset import Dataset
    from mhbench.tracker import SceneInfo
    from mhbench.trackers.reference.verifier import features

    ds = Dataset.open(root)
    cams = SceneInfo.from_dataset(ds.root).cameras
    rng = np.random.default_rng(0)
    times = []
    for i, frame in enumerate(ds.multiview_frames()):
        if i >= n_frames:
            break
        images = [frame.images[c.name] for c in cams]
        masks = [(img[..., 0] > 128).astype(np.uint8) for img in images]
        xy = rng.uniform(-1.5, 1.5, (5, 2))
        t0 = time.perf_counter()
        features(FeatureSpec(kind=kind), cams, masks, images, xy)
        times.append((time.perf_counter() - t0) * 1e3 / len(xy))
    return float(np.median(times))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--train", nargs="+", type=Path, required=True)
    ap.add_argument("--heldout", nargs="*", type=Path, default=[])
    ap.add_argument("--every", type=int, default=2)
    ap.add_argument("--cache", type=Path)
    args = ap.parse_args(argv)

    train = _with_concat(Samples.concat([_load(d, args.every, args.cache) for d in args.train]))
    last = {d: train.frame[train.dataset == d].max() for d in set(train.dataset.tolist())}
    cut = np.array(
        [f >= 2 * (last[d] + 1) / 3 for f, d in zip(train.frame, train.dataset, strict=True)]
    )
    fit, val = train.subset(~cut), train.subset(cut)
    print(f"\n{len(fit)} fitting points, {len(val)} scoring points (last third of each dataset)")
    rows, C_of = [], {}
    for kind in FEATURE_KINDS:
        C_of[kind] = _choose_C(kind, fit)
        score = score_verifier(_fit(kind, fit, C_of[kind]), val)
        ms = _ms_per_point(kind, args.train[0]) if kind != "shape+hog" else float("nan")
        rows.append((kind, score, ms))
    ms_of = {k: ms for k, _, ms in rows}
    ms_of["shape+hog"] = ms_of["shape"] + ms_of["hog"]
    print(
        "\n| candidate | C | balanced accuracy | accuracy | "
        + " | ".join(f"{k} taken for a person" for k in rows[0][1]["by_kind"])
        + " | ms a point |"
    )
    print("|---" * (5 + len(rows[0][1]["by_kind"])) + "|")
    for kind, score, _ in rows:
        shares = " | ".join(f"{v['person']}/{v['n']}" for v in score["by_kind"].values())
        print(
            f"| `{kind}` | {C_of[kind]:g} | {score['balanced_accuracy']:.4f} | "
            f"{score['accuracy']:.4f} | "
            f"{shares} | {ms_of[kind]:.2f} |"
        )
    best = max(score["balanced_accuracy"] for _, score, _ in rows)
    near = [k for k, score, _ in rows if score["balanced_accuracy"] >= best - TOLERANCE]
    chosen = min(near, key=lambda k: ms_of[k])
    print(
        f"\nchosen: `{chosen}`, C {C_of[chosen]:g} (best balanced accuracy {best:.4f}; "
        f"the cheapest within {TOLERANCE})"
    )
    if args.heldout:
        model = _fit(chosen, train, C_of[chosen])
        for d in args.heldout:
            held = _with_concat(_load(d, 1, args.cache))
            print(f"\nheld out: {d.name}, every frame\n{format_score(score_verifier(model, held))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
