"""Score predictions against a dataset, and run-then-score a tracker (``mhbench eval``/``score``).

Results are frozen dataclasses, written as ``results.json`` per run and one
row per run in ``summary.csv``. The occlusion-recovery and lighting-robustness
metrics of DESIGN.md are not built yet.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd

from mhbench.dataset import Dataset, read_predictions
from mhbench.dataset.atomic import atomic_write_bytes
from mhbench.errors import MhbenchError, UserInputError

__all__ = ["Score", "run_tracker_command", "score_predictions", "write_score"]


@dataclass(frozen=True)
class Score:
    """Every metric of one (dataset, predictions) pair."""

    dataset: str
    threshold_m: float
    space: str
    clear: Any
    identity: Any
    hota: Any
    axis_errors: Any

    def summary(self) -> dict[str, float]:
        """The headline numbers (one row of summary.csv)."""
        c, i, h, e = self.clear, self.identity, self.hota, self.axis_errors
        return {
            "MOTA": c.mota,
            "MOTP_m": c.motp_m,
            "IDSW": c.idsw,
            "Frag": c.frag,
            "MT": c.mt,
            "PT": c.pt,
            "ML": c.ml,
            "IDF1": i.idf1,
            "IDP": i.idp,
            "IDR": i.idr,
            "HOTA": h.hota,
            "DetA": float(np.mean(h.det_a)),
            "AssA": float(np.mean(h.ass_a)),
            "LocA": float(np.mean(h.loc_a)),
            **{f"RMSE_{a}": e.overall[a].rmse for a in ("x", "y", "z")},
        }


def score_predictions(
    dataset: str | Path,
    predictions: str | Path | pd.DataFrame,
    threshold_m: float = 0.5,
    space: Literal["ground_plane", "3d"] = "ground_plane",
) -> Score:
    """Score a predictions table (validated with row numbers first) against a dataset."""
    from mhbench.metrics import axis_errors, clear, hota, identity_and_mapping, prepare_sequence

    ds = Dataset.open(dataset)
    pred = predictions if isinstance(predictions, pd.DataFrame) else read_predictions(predictions)
    late = pred[(pred["frame"] < 0) | (pred["frame"] >= ds.n_frames)]
    if len(late):
        raise UserInputError(
            f"predictions: {len(late)} row(s) with frames outside 0..{ds.n_frames - 1}, "
            f"first frame {int(late['frame'].iloc[0])}"
        )
    gt = ds.trajectories()[["frame", "target_id", "x", "y", "z"]]
    seq = prepare_sequence(gt, pred, ds.n_frames, threshold_m, space)
    ids, mapping = identity_and_mapping(seq)  # one assignment for IDF1 and the axis errors
    cols = ["frame", "target_id", "x", "y", "z"]
    return Score(
        str(ds.root),
        threshold_m,
        space,
        clear(seq),
        ids,
        hota(seq),
        axis_errors(seq, gt, pred[cols], mapping),
    )


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value):
        out = {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        for name in dir(type(value)):
            if isinstance(getattr(type(value), name, None), property):
                out[name] = _plain(getattr(value, name))
        return out
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_score(score: Score, out_dir: str | Path, name: str) -> None:
    """``results.json`` (every field) and ``summary.csv`` (headline numbers), atomically."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    blob = json.dumps(_plain(score), indent=1, sort_keys=True, allow_nan=True) + "\n"
    atomic_write_bytes(out / "results.json", blob.encode())
    row = pd.DataFrame([{"run": name, **score.summary()}])
    atomic_write_bytes(out / "summary.csv", row.to_csv(index=False, lineterminator="\n").encode())


def run_tracker_command(command: str, dataset: Path, out_dir: Path, timeout_s: float) -> Path:
    """Run an out-of-process tracker: ``command`` with ``{dataset}`` and ``{output}``
    (the predictions.csv it must write) filled in. Returns the predictions path."""
    output = out_dir / "predictions.csv"
    out_dir.mkdir(parents=True, exist_ok=True)
    argv = [part.format(dataset=str(dataset), output=str(output)) for part in shlex.split(command)]
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        raise MhbenchError(f"tracker command timed out after {timeout_s:g} s: {command}") from None
    except OSError as exc:
        raise MhbenchError(f"tracker command could not start ({exc}): {command}") from None
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
        raise MhbenchError(
            f"tracker command exited with status {proc.returncode}: {command}\n" + "\n".join(tail)
        )
    if not output.is_file():
        raise MhbenchError(f"tracker command wrote no {output}: {command}")
    return output
