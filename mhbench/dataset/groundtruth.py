"""Where scoring reads the ground truth from: an unsealed dataset or a truth bundle.

Both `mhbench.dataset.Dataset` (an unsealed dataset folder) and
`mhbench.dataset.truth.TruthBundle` (the truth of a sealed dataset) read the
same four tables from their own ``ground_truth/`` folder; `GroundTruth` is
what the metrics need of either. Pick the right one with
`mhbench.dataset.truth.open_truth`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import pandas as pd

from mhbench.dataset.tableio import read_table
from mhbench.dataset.tables import EVENTS, LIGHTING, TABLES, TRAJECTORIES, VISIBILITY
from mhbench.errors import UserInputError

__all__ = ["GroundTruth", "GroundTruthTables"]


class GroundTruth(Protocol):
    """The ground truth of one sequence, as the metrics read it.

    ``n_frames`` frames per camera, numbered from 0; ``fps`` frames per
    second; ``camera_names`` in calibration order. Each table has its
    declared dtypes and rows sorted by its key (docs/dataset-format.md).
    """

    @property
    def n_frames(self) -> int: ...

    @property
    def fps(self) -> float: ...

    @property
    def camera_names(self) -> tuple[str, ...]: ...

    def trajectories(self) -> pd.DataFrame: ...

    def visibility(self) -> pd.DataFrame: ...

    def lighting(self) -> pd.DataFrame: ...

    def events(self) -> pd.DataFrame: ...


class GroundTruthTables:
    """Reads the tables of ``<root>/ground_truth/`` (a mix-in: the class sets ``root``)."""

    root: Path

    def table(self, name: str) -> pd.DataFrame:
        """Ground-truth table ``name`` with its declared dtypes, rows sorted by its key."""
        schema = TABLES.get(name)
        if schema is None:
            raise UserInputError(f"unknown table {name!r}; expected one of {', '.join(TABLES)}")
        return read_table(schema, self.root / schema.relpath)

    def trajectories(self) -> pd.DataFrame:
        """``ground_truth/trajectories.csv``: one row per target per frame (metres, seconds, radians)."""
        return self.table(TRAJECTORIES.name)

    def visibility(self) -> pd.DataFrame:
        """``ground_truth/visibility.csv``: one row per frame, camera and target (pixels, fractions)."""
        return self.table(VISIBILITY.name)

    def lighting(self) -> pd.DataFrame:
        """``ground_truth/lighting.csv``: one row per frame and camera."""
        return self.table(LIGHTING.name)

    def events(self) -> pd.DataFrame:
        """``ground_truth/events.csv``: occlusions, light changes, entries and exits (frames inclusive)."""
        return self.table(EVENTS.name)
