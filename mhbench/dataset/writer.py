"""Write a dataset folder: every file atomically, the manifest last, the folder renamed into place."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path, PurePosixPath
from types import TracebackType
from typing import TYPE_CHECKING, Self

import numpy as np
import pandas as pd
import yaml

from mhbench.dataset.atomic import AtomicDirectory, atomic_write_bytes
from mhbench.dataset.layout import (
    CALIBRATION,
    EXTRAS_DIR,
    MANIFEST,
    SCENARIO,
    background_relpath,
    check_name,
    frame_relpath,
    list_files,
)
from mhbench.dataset.manifest import (
    Manifest,
    Provenance,
    ShardStatus,
    format_version_of,
    manifest_bytes,
    sha256_file,
)
from mhbench.dataset.png import PNG_SIGNATURE, encode_png
from mhbench.dataset.tableio import format_csv, validate_table
from mhbench.dataset.tables import TABLES
from mhbench.errors import MhbenchError, UserInputError

if TYPE_CHECKING:
    from mhbench.camera import Camera

__all__ = ["DatasetWriter", "StagedFiles"]


class StagedFiles:
    """Writes images and extras into a dataset's staging folder ``staging``, each file
    atomically: what `DatasetWriter` does for them, and what a render task on another
    machine uses to convert its shard into the same folder (a shared file system)."""

    def __init__(self, staging: str | os.PathLike[str]) -> None:
        self._staging = Path(staging)

    @property
    def staging(self) -> Path:
        """The folder being filled."""
        return self._staging

    def path(self, relpath: str) -> Path:
        """Where ``relpath`` (relative POSIX path) lives in the staging folder; parents are created.

        For files that another process writes itself (a Blender worker
        rendering frames): write them there, atomically, before :meth:`finalize`.
        """
        self._check_open()
        p = PurePosixPath(relpath)
        if p.is_absolute() or any(part in ("", ".", "..") for part in relpath.split("/")):
            raise UserInputError(f"{relpath!r} is not a relative POSIX path inside the dataset")
        out = self.staging.joinpath(*p.parts)
        out.parent.mkdir(parents=True, exist_ok=True)
        return out

    def frame_path(self, camera: str, frame: int) -> Path:
        """Staging path of ``frames/<camera>/<frame:06d>.png``."""
        return self.path(frame_relpath(camera, frame))

    def write_frame(self, camera: str, frame: int, image: np.ndarray | bytes) -> None:
        """Write frame ``frame`` (0-based) of ``camera``: an (H, W, 3) uint8 BGR array or PNG bytes."""
        relpath = frame_relpath(camera, frame)
        self._write_png(relpath, image)

    def write_background(self, camera: str, state: str, image: np.ndarray | bytes) -> None:
        """Write the empty-scene plate of ``camera`` under lighting state ``state`` (as write_frame)."""
        self._write_png(background_relpath(camera, state), image)

    def write_extra(self, relpath: str, data: bytes) -> None:
        """Write an optional file under ``extras/`` (``relpath`` relative to ``extras/``)."""
        atomic_write_bytes(self.path(f"{EXTRAS_DIR}/{relpath}"), bytes(data))

    def _write_png(self, relpath: str, image: np.ndarray | bytes) -> None:
        if isinstance(image, bytes | bytearray | memoryview):
            data = bytes(image)
            if not data.startswith(PNG_SIGNATURE):
                raise UserInputError(f"{relpath}: the bytes given are not a PNG file")
            atomic_write_bytes(self.path(relpath), data)
        else:
            atomic_write_bytes(self.path(relpath), lambda: encode_png(image, relpath))

    def _check_open(self) -> None:
        """Nothing to check here; a `DatasetWriter` refuses once finalized or aborted."""


class DatasetWriter(StagedFiles):
    """Builds a dataset under a temporary sibling of ``root``; :meth:`finalize` publishes it.

    Every file is written atomically (temporary name, fsync, rename) inside
    the staging folder ``staging`` (``<root parent>/.<root name>.partial-XXXX``).
    :meth:`finalize` hashes every file, writes ``manifest.json`` last, checks
    the whole folder with :func:`mhbench.dataset.verify_dataset` and renames
    it to ``root``. Until then ``root`` is untouched, so a reader never sees
    a half-written dataset.

    Use it as a context manager (exit rules of `AtomicDirectory`): an exception
    in the block, or leaving it without :meth:`finalize`, removes the staging
    folder (the latter also raises). A generator that resumes passes its own
    ``staging`` folder and ``keep_on_error=True``: files already there are kept,
    and an exception leaves them for the next run. ``overwrite=True`` replaces an
    existing dataset at ``root`` (a folder holding a ``manifest.json``), never
    another kind of folder.

    Example::

        with DatasetWriter(out) as w:
            w.write_scenario_yaml(text)
            w.write_calibration(cameras)
            w.write_frame("cam0", 0, image)        # (H, W, 3) uint8 BGR
            w.write_table("trajectories", df)
            ...
            w.finalize(seed=1, fps=25.0, n_frames=150)
    """

    def __init__(
        self,
        root: str | os.PathLike[str],
        *,
        overwrite: bool = False,
        staging: str | os.PathLike[str] | None = None,
        keep_on_error: bool = False,
    ) -> None:
        self.root = Path(root)
        if (
            overwrite
            and self.root.exists()
            and not (self.root / MANIFEST).is_file()
            and (not self.root.is_dir() or any(self.root.iterdir()))
        ):
            raise UserInputError(
                f"refusing to replace {self.root}: it is not an mhbench dataset "
                f"(no {MANIFEST}); remove it yourself or choose another output folder"
            )
        self._dir = AtomicDirectory(
            self.root,
            overwrite=overwrite,
            staging=staging,
            keep_on_error=keep_on_error,
            unfinished=f"the DatasetWriter for {self.root} was closed without finalize(); "
            "nothing was written",
        )

    @property
    def staging(self) -> Path:
        """The folder being filled; renamed to ``root`` by :meth:`finalize`."""
        return self._dir.path

    def write_scenario_yaml(self, text: str) -> None:
        """Write ``scenario.yaml``: the resolved scenario text (must parse as a YAML mapping)."""
        try:
            parsed = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise UserInputError(f"{SCENARIO}: the scenario text is not valid YAML ({e})") from None
        if not isinstance(parsed, dict):
            raise UserInputError(
                f"{SCENARIO}: expected a YAML mapping, got {type(parsed).__name__}"
            )
        atomic_write_bytes(self.path(SCENARIO), text.encode("utf-8"))

    def write_calibration(self, cameras: Sequence[Camera]) -> None:
        """Write ``calibration.json``; its order is the dataset's camera order."""
        from mhbench.calibration import write_calibration_json

        cameras = list(cameras)
        if not cameras:
            raise UserInputError(f"{CALIBRATION}: expected at least one camera")
        for c in cameras:
            check_name("camera", c.name)
        try:
            write_calibration_json(cameras, self.path(CALIBRATION))
        except ValueError as e:
            raise UserInputError(f"{CALIBRATION}: {e}") from None

    def write_table(self, name: str, df: pd.DataFrame) -> pd.DataFrame:
        """Validate ``df`` against table ``name`` and write it; returns the table as written.

        ``name`` is one of ``trajectories``, ``visibility``, ``lighting``,
        ``events``. The returned DataFrame has the declared dtypes and rows
        sorted by the key: exactly what :class:`Dataset` reads back.
        Raises :class:`UserInputError` naming the table, row and column of
        every bad value.
        """
        schema = TABLES.get(name)
        if schema is None:
            raise UserInputError(f"unknown table {name!r}; expected one of {', '.join(TABLES)}")
        if df.empty and len(df.columns) == 0:  # no rows at all (e.g. a scene without humans)
            df = pd.DataFrame(columns=list(schema.column_names))
        table = validate_table(schema, df, source=schema.relpath)
        atomic_write_bytes(self.path(schema.relpath), lambda: format_csv(schema, table))
        return table

    def finalize(
        self,
        *,
        seed: int,
        fps: float,
        n_frames: int,
        mhbench_version: str | None = None,
        blender_version: str | None = None,
        scenario_hash: str | None = None,
        shards: Iterable[ShardStatus] = (),
        initial_plate: str | None = None,
        sealed: bool = False,
        provenance: Provenance | None = None,
    ) -> Path:
        """Hash every file, write ``manifest.json``, verify, and rename the folder to ``root``.

        ``fps`` in frames per second; ``n_frames`` frames per camera.
        ``scenario_hash`` defaults to the sha256 of ``scenario.yaml``;
        ``mhbench_version`` to the installed version. The camera list comes
        from ``calibration.json``. ``initial_plate``: the lighting state of
        the plate that shows frame 0's light (required when there are
        plates); ``sealed``: written without ground truth; ``provenance``: what made it. Raises :class:`UserInputError` listing
        every problem :func:`verify_dataset` finds; then nothing is published.
        Returns ``root``.
        """
        from mhbench import __version__
        from mhbench.calibration import read_calibration_json
        from mhbench.dataset.verify import verify_dataset

        self._check_open()
        for required in (SCENARIO, CALIBRATION):
            if not (self.staging / required).is_file():
                raise UserInputError(f"{self.root}: cannot finalize, {required} was not written")
        cameras = read_calibration_json(self.staging / CALIBRATION)
        files = {rel: sha256_file(self.staging / rel) for rel in list_files(self.staging)}
        files.pop(MANIFEST, None)
        if scenario_hash is None:
            scenario_hash = hashlib.sha256((self.staging / SCENARIO).read_bytes()).hexdigest()
        try:
            manifest = Manifest(
                format_version=format_version_of(provenance),
                mhbench_version=mhbench_version or __version__,
                blender_version=blender_version,
                seed=seed,
                scenario_hash=scenario_hash,
                fps=fps,
                n_frames=n_frames,
                cameras=tuple(c.name for c in cameras),
                files=files,
                shards=tuple(shards),
                initial_plate=initial_plate,
                sealed=sealed,
                provenance=provenance,
            )
        except ValueError as e:
            raise UserInputError(f"{self.root}: invalid manifest fields: {e}") from None
        atomic_write_bytes(self.staging / MANIFEST, manifest_bytes(manifest))
        report = verify_dataset(self.staging, check_hashes=False)
        if not report.ok:
            listed = "\n".join(f"  {p}" for p in report.problems)
            raise UserInputError(
                f"{self.root}: the dataset is not complete or not valid, nothing was published:\n{listed}"
            )
        return self._dir.commit()

    def abort(self) -> None:
        """Remove the staging folder; ``root`` is untouched."""
        self._dir.abort()

    def _check_open(self) -> None:
        if self._dir.done:
            raise MhbenchError(
                f"the DatasetWriter for {self.root} was already finalized or aborted"
            )

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._dir.__exit__(exc_type, exc, tb)
