"""The dataset folder: the contract between generator, trackers and metrics.

See ``docs/dataset-format.md`` for the format. Write with
:class:`DatasetWriter`, read with :meth:`Dataset.open`, check with
:func:`verify_dataset`. Importing this package does not import OpenCV.
"""

from mhbench.dataset.frames import MultiViewFrame
from mhbench.dataset.manifest import FORMAT_VERSION, Manifest, ShardStatus
from mhbench.dataset.reader import Dataset
from mhbench.dataset.tableio import read_predictions, write_predictions
from mhbench.dataset.tables import (
    EVENTS,
    LIGHTING,
    NO_CAMERA,
    NO_TARGET,
    PREDICTIONS,
    TABLES,
    TRAJECTORIES,
    VISIBILITY,
    Column,
    TableSchema,
)
from mhbench.dataset.verify import Problem, VerifyReport, verify_dataset
from mhbench.dataset.writer import DatasetWriter

__all__ = [
    "EVENTS",
    "FORMAT_VERSION",
    "LIGHTING",
    "NO_CAMERA",
    "NO_TARGET",
    "PREDICTIONS",
    "TABLES",
    "TRAJECTORIES",
    "VISIBILITY",
    "Column",
    "Dataset",
    "DatasetWriter",
    "Manifest",
    "MultiViewFrame",
    "Problem",
    "ShardStatus",
    "TableSchema",
    "VerifyReport",
    "read_predictions",
    "verify_dataset",
    "write_predictions",
]
