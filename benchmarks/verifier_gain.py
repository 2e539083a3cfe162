"""The person verifier's gain, measured by switching it off: the reference tracker with and without it on the same datasets.

Run: .venv/bin/python benchmarks/verifier_gain.py DATASET... -o OUT [--param k=v]...
     [--extra NAME=k=v ...]

For every dataset, ``mhbench eval`` runs the reference tracker's extended
preset as shipped (the verifier on) and with ``verifier__model=off`` (plus
each ``--param`` for both), under the ``initial`` protocol, into
``OUT/on/`` and ``OUT/off/``; ``--extra NAME=k=v`` adds a configuration
(repeatable, e.g. a keep-out zone for one dataset: ``--extra
'keep_out@paper-robot=tracks__keep_out=[[[0,0.1],[2.7,0.1],[2.7,2.7],[0,2.7]]]'``;
``NAME@DATASET`` runs only on that dataset; one NAME may be given for several
datasets, each with its own value). Printed: per dataset MOTA (FP /
FN / IDSW) of each configuration, then over the datasets the mean MOTA of
``on`` and ``off`` and the paired difference with a 95% percentile bootstrap
interval (10,000 resamples of the datasets, ``scipy.stats.bootstrap``,
seeded), as `mhbench suite` computes its ties. Runs already in ``OUT`` are
kept (delete a folder to rerun it). Nothing here asserts.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np


def _eval(dataset: Path, out: Path, params: list[str]) -> dict:
    """``mhbench eval`` of the reference tracker on ``dataset`` into ``out`` (unless there):
    its CLEAR figures (``results.json``)."""
    results = out / dataset.name / "results.json"
    if not results.exists():
        args = [sys.executable, "-m", "mhbench.cli", "eval", str(dataset), "--tracker", "reference"]
        for p in params:
            args += ["--param", p]
        subprocess.run([*args, "-o", str(out), "--no-report"], check=True, capture_output=True)
    return json.loads(results.read_text())["clear"]


def _cell(clear: dict) -> str:
    return f"{clear['mota']:.3f} ({clear['fp']}/{clear['fn']}/{clear['idsw']})"


def main(argv: list[str] | None = None) -> int:
    from scipy.stats import bootstrap

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("datasets", nargs="+", type=Path)
    ap.add_argument("-o", "--output", type=Path, required=True)
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--extra", action="append", default=[])
    args = ap.parse_args(argv)

    # configuration -> dataset name (None: every dataset) -> its parameters
    configs: dict[str, dict[str | None, list[str]]] = {
        "on": {None: args.param},
        "off": {None: [*args.param, "verifier__model=off"]},
    }
    for extra in args.extra:
        name, param = extra.split("=", 1)
        name, _, only = name.partition("@")
        configs.setdefault(name, {})[only or None] = [*args.param, "verifier__model=off", param]
    rows: dict[str, dict[str, dict]] = {}
    for ds in args.datasets:
        rows[ds.name] = {}
        for name, by_dataset in configs.items():
            params = by_dataset.get(ds.name, by_dataset.get(None))
            if params is not None:
                rows[ds.name][name] = _eval(ds, args.output / name / ds.name, params)
        print(f"ran {ds.name}", file=sys.stderr)
    names = list(configs)
    print("\n| dataset | " + " | ".join(names) + " |")
    print("|---" * (1 + len(names)) + "|")
    for ds, by in rows.items():
        cells = [_cell(by[n]) if n in by else "-" for n in names]
        print(f"| {ds} | " + " | ".join(cells) + " |")
    on = np.array([by["on"]["mota"] for by in rows.values()])
    off = np.array([by["off"]["mota"] for by in rows.values()])
    print(f"\nmean MOTA over {len(on)} datasets: on {on.mean():.3f}, off {off.mean():.3f}")
    if len(on) > 1:
        ci = bootstrap(
            (on - off,), np.mean, n_resamples=10_000, method="percentile", random_state=0
        ).confidence_interval
        print(
            f"paired difference on - off: {np.mean(on - off):+.3f} "
            f"[{ci.low:+.3f}, {ci.high:+.3f}] (95% bootstrap)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
