"""A run's per-frame traces (``trace.jsonl``, `mhbench.harness.TRACE_FILE`) as tables.

The harness writes a line per frame, ``{"frame": i, "trace": {...} or null}``,
for a tracker that sets ``frame_trace_``. The trace is the tracker's own
dict; the paper figures read the keys of `mhbench.frame_trace.FrameTrace`
(what the reference tracker writes), each optional:

- ``light_classes``: the lighting class of every camera (scene camera order),
  or null when the tracker has no classifier;
- ``rebuilding``: per camera, whether a background rebuild runs this frame;
- ``scan``: whether the detection scan ran this frame;
- ``targets``: per target ``id`` (the predicted id), ``colour_distance``,
  ``flow_distance`` (Eq. 5, Eq. 7), ``log_colour``, ``log_flow``
  (Eq. 6, Eq. 8), ``log_fused`` (Eq. 9 with the rule bank's weights),
  ``log_fixed`` (Eq. 9 with fixed weights), ``w_colour``, ``w_flow`` and
  ``lost``; a number may be null.

Other keys are ignored. A file that is not JSON lines of that form, or a
known key of the wrong type, raises :class:`UserInputError` naming the file,
the line and the field.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from mhbench.errors import UserInputError
from mhbench.frame_trace import TARGET_NUMBERS
from mhbench.harness import TRACE_FILE as TRACE
from mhbench.reports.runs import Run

__all__ = ["TARGET_FIELDS", "TRACE", "Traces", "load_traces"]

TARGET_FIELDS = TARGET_NUMBERS
"""The numbers of a ``targets`` record, in the order of `Traces.targets`' columns."""


@dataclass(frozen=True, eq=False)
class Traces:
    """The traces of one run over ``n_frames`` frames (frames without a trace: NaN / False).

    ``light_classes``: (n_frames, n_cameras) object array of class names ("" where not
    given), or None when no frame gives classes; ``rebuilding``: (n_frames, n_cameras)
    bool, or None when no frame says; ``scan``: (n_frames,) float, 1 ran, 0 suspended,
    NaN not given, or None; ``targets``: one row per (frame, predicted ``id``) with
    `TARGET_FIELDS` (float, NaN where null) and ``lost`` (bool).
    """

    n_frames: int
    light_classes: np.ndarray | None
    rebuilding: np.ndarray | None
    scan: np.ndarray | None
    targets: pd.DataFrame

    def bad_light_share(self) -> np.ndarray | None:
        """(n_frames,) share of the cameras whose class is not ``good`` (NaN where no
        class is given); None without classes."""
        if self.light_classes is None:
            return None
        given = self.light_classes != ""
        bad = given & (self.light_classes != "good")
        n = given.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(n > 0, bad.sum(axis=1) / np.maximum(n, 1), np.nan)


def _fail(where: str, message: str) -> UserInputError:
    return UserInputError(f"{where}: {message}")


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _cameras(trace: dict, key: str, where: str, kind: type) -> list | None:
    value = trace.get(key)
    if value is None:
        return None
    ok = isinstance(value, list) and all(
        isinstance(v, kind) and (kind is not int or not isinstance(v, bool)) for v in value
    )
    if not ok:
        raise _fail(where, f"field {key}: expected a list of {kind.__name__} per camera")
    return value


def _target_rows(trace: dict, frame: int, where: str) -> list[tuple]:
    items = trace.get("targets")
    if items is None:
        return []
    if not isinstance(items, list) or not all(isinstance(i, dict) for i in items):
        raise _fail(where, "field targets: expected a list of objects")
    rows = []
    for n, item in enumerate(items):
        tid = item.get("id")
        if not isinstance(tid, int) or isinstance(tid, bool):
            raise _fail(where, f"field targets[{n}].id: expected an integer, got {tid!r}")
        values = []
        for key in TARGET_FIELDS:
            v = item.get(key)
            if v is not None and not _is_number(v):
                raise _fail(where, f"field targets[{n}].{key}: expected a number or null")
            values.append(np.nan if v is None else float(v))
        lost = item.get("lost", False)
        if not isinstance(lost, bool):
            raise _fail(where, f"field targets[{n}].lost: expected true or false")
        rows.append((frame, tid, *values, lost))
    return rows


def _parse_line(text: str, where: str) -> tuple[int, dict | None]:
    try:
        record = json.loads(text)
    except json.JSONDecodeError as exc:
        raise _fail(where, f"not valid JSON ({exc.msg})") from None
    if not isinstance(record, dict):
        raise _fail(where, "expected an object with frame and trace")
    frame, trace = record.get("frame"), record.get("trace")
    if not isinstance(frame, int) or isinstance(frame, bool) or frame < 0:
        raise _fail(where, f"field frame: expected a frame number, got {frame!r}")
    if trace is not None and not isinstance(trace, dict):
        raise _fail(where, "field trace: expected an object or null")
    return frame, trace


def _grid(values: dict[int, list], n_frames: int, fill: Any, dtype: Any) -> np.ndarray | None:
    """(n_frames, n_cameras) array of the per-camera lists, ``fill`` where absent."""
    if not values:
        return None
    n_cams = max(len(v) for v in values.values())
    out = np.full((n_frames, n_cams), fill, dtype=dtype)
    for f, v in values.items():
        if f < n_frames:
            out[f, : len(v)] = v
    return out


def load_traces(run: Run, n_frames: int | None = None) -> Traces | None:
    """The traces of ``run`` (its folder's ``trace.jsonl``) over ``n_frames`` frames
    (default: up to the last traced frame); None when the run has no trace file."""
    path = run.folder / TRACE
    if not path.is_file():
        return None
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise UserInputError(f"{path}: not UTF-8 text") from None
    classes: dict[int, list] = {}
    rebuilding: dict[int, list] = {}
    scan: dict[int, float] = {}
    rows: list[tuple] = []
    last = -1
    for number, text in enumerate(lines, start=1):
        if not text.strip():
            continue
        where = f"{path}: line {number}"
        frame, trace = _parse_line(text, where)
        last = max(last, frame)
        if trace is None:
            continue
        if (c := _cameras(trace, "light_classes", where, str)) is not None:
            classes[frame] = c
        if (r := _cameras(trace, "rebuilding", where, bool)) is not None:
            rebuilding[frame] = r
        s = trace.get("scan")
        if s is not None:
            if not isinstance(s, bool):
                raise _fail(where, "field scan: expected true or false")
            scan[frame] = float(s)
        rows.extend(_target_rows(trace, frame, where))
    n = last + 1 if n_frames is None else n_frames
    scan_arr = None
    if scan:
        scan_arr = np.full(n, np.nan)
        for f, v in scan.items():
            if f < n:
                scan_arr[f] = v
    targets = pd.DataFrame(rows, columns=["frame", "id", *TARGET_FIELDS, "lost"])
    targets = targets.astype({"frame": np.int64, "id": np.int64, "lost": bool})
    return Traces(
        n_frames=n,
        light_classes=_grid(classes, n, "", object),
        rebuilding=_grid(rebuilding, n, False, bool),
        scan=scan_arr,
        targets=targets.sort_values(["frame", "id"], ignore_index=True),
    )
