"""``manifest.json``: the dataset's identity, its format version and a sha256 per file.

The manifest is written last; a folder without one is not (yet) a dataset.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from pathlib import Path, PurePosixPath
from typing import Annotated, Any, Literal, get_args

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    field_validator,
    model_serializer,
    model_validator,
)

from mhbench.dataset.layout import MANIFEST, NAME_PATTERN
from mhbench.errors import UserInputError
from mhbench.files import read_regular_file

__all__ = [
    "FORMAT_VERSION",
    "CameraNames",
    "FramesPerSecond",
    "Manifest",
    "Provenance",
    "RenderProvenance",
    "ShardStatus",
    "check_file_entries",
    "check_format_version",
    "format_version_of",
    "load_manifest",
    "manifest_bytes",
    "sha256_file",
]

#: The dataset format this code writes and reads (``major.minor``).
FORMAT_VERSION = "1.3"
_VERSION_RE = re.compile(r"([0-9]+)\.([0-9]+)")
_SHA256_RE = re.compile(r"[0-9a-f]{64}")


def _finite(v: float) -> float:
    if not math.isfinite(v):
        raise ValueError("fps must be finite")
    return v


def _camera_names(v: tuple[str, ...]) -> tuple[str, ...]:
    for name in v:
        if NAME_PATTERN.fullmatch(name) is None:
            raise ValueError(f"invalid camera name {name!r}")
    if len(set(v)) != len(v):
        raise ValueError(f"camera names repeat: {list(v)}")
    return v


#: Frames per second: finite and > 0.
FramesPerSecond = Annotated[float, Field(gt=0), AfterValidator(_finite)]
#: Camera names in calibration order: at least one, each a valid folder name, none twice.
CameraNames = Annotated[tuple[str, ...], Field(min_length=1), AfterValidator(_camera_names)]


class ShardStatus(BaseModel):
    """One unit of generation work: some cameras over the frames ``[start_frame, stop_frame)``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str
    cameras: tuple[str, ...]
    start_frame: int = Field(ge=0)
    stop_frame: int = Field(ge=0)
    status: Literal["done", "pending", "failed"]


class RenderProvenance(BaseModel):
    """How one Blender worker rendered (from the ``MHBENCH-CYCLES`` line of its log).

    ``kernel``: Cycles' CPU kernel, ``"avx2"`` or ``"sse42"`` (the x86-64 baseline),
    ``"neon"`` on arm64; ``bvh``: ``"bvh2"`` (Cycles' own) or ``"embree"``;
    ``cpu_avx2``: whether the CPU has AVX2 (what Cycles would pick without a pin);
    ``device``: ``"CPU"``, or the GPU backend Cycles rendered with (``"OPTIX"``,
    ``"CUDA"``, ``"HIP"``, ``"ONEAPI"``, ``"METAL"``; ``generate --device gpu``) and
    ``gpus`` its devices' names; both are left out of the JSON on the CPU, so that a CPU
    dataset's manifest keeps its bytes (absent: CPU).
    A worker's thread count is in its log, not here: it changes no byte, and the
    manifest must not change with ``--workers``.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    kernel: str
    bvh: str
    cpu_avx2: bool
    device: str = "CPU"
    gpus: tuple[str, ...] = ()

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        data = handler(self)
        if self.device == "CPU":
            data.pop("device", None)
            data.pop("gpus", None)
        return data


class Provenance(BaseModel):
    """What made the dataset, beyond ``mhbench_version`` and ``blender_version`` (format 1.2).

    ``engine`` and ``deterministic`` are the scenario's render settings;
    ``renders``: every distinct worker record (`RenderProvenance`), sorted (one
    unless shards ran on other machines; empty for Workbench, whose pixels do not
    go through these kernels); ``cpus``: the logical CPUs the generating process may
    use (the render threads of a single worker); the host's ``machine`` (``platform.machine()``), ``system`` (``platform.system()``), ``cpu``
    (model name), ``cpu_flags`` (the instruction sets among SSE4.2, AVX, AVX2, FMA,
    AVX-512 and NEON that it has), ``python``, ``numpy``, ``opencv`` and ``zlib``
    (the library that compresses the PNGs) versions. See docs/dataset-format.md,
    "The same bytes on other machines".
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    engine: str
    deterministic: bool
    renders: tuple[RenderProvenance, ...] = ()
    cpus: int = Field(ge=1)
    machine: str
    system: str
    cpu: str
    cpu_flags: tuple[str, ...] = ()
    python: str
    numpy: str
    opencv: str | None = None
    zlib: str | None = None

    @property
    def on_gpu(self) -> bool:
        """Whether a worker rendered on a GPU (what format 1.3 added)."""
        return any(r.device != "CPU" for r in self.renders)


class Manifest(BaseModel):
    """The parsed ``manifest.json``.

    ``files`` maps every file of the dataset except ``manifest.json`` itself
    (relative POSIX path) to its lowercase hex sha256; it is written sorted.
    ``cameras`` is the calibration order. ``fps`` in frames per second.
    ``initial_plate``: the lighting state of the empty-scene plate that shows
    frame 0's light (what a system set up before the recording has, the
    ``initial`` protocol), None without plates; ``sealed``: the dataset was
    handed out without its ground truth (`mhbench.dataset.seal`). Both since
    format 1.1. ``provenance``: what made it (`Provenance`), since 1.2; None when
    not recorded (older datasets, datasets not made by ``mhbench generate``).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    format_version: str
    mhbench_version: str
    blender_version: str | None
    seed: int
    scenario_hash: str
    fps: FramesPerSecond
    n_frames: int = Field(ge=1)
    cameras: CameraNames
    files: dict[str, str]
    shards: tuple[ShardStatus, ...] = ()
    initial_plate: str | None = None
    sealed: bool = False
    provenance: Provenance | None = None

    @field_validator("files")
    @classmethod
    def _file_entries(cls, v: dict[str, str]) -> dict[str, str]:
        return check_file_entries(v, MANIFEST)

    @model_validator(mode="after")
    def _version(self) -> Manifest:
        _parse_version(self.format_version)
        return self


def check_file_entries(files: dict[str, str], listing: str) -> dict[str, str]:
    """``files`` sorted by path, after checking each entry; raises ValueError naming the bad one.

    Each key must be a relative POSIX path inside the folder other than
    ``listing`` (the file that holds the list), each value a lowercase hex sha256.
    """
    for path, digest in files.items():
        p = PurePosixPath(path)
        if (
            p.is_absolute()
            or "\\" in path
            or any(part in ("", ".", "..") for part in path.split("/"))
            or path == listing
        ):
            raise ValueError(f"{path!r} is not a relative POSIX path inside the folder")
        if _SHA256_RE.fullmatch(digest) is None:
            raise ValueError(f"{path}: {digest!r} is not a lowercase hex sha256")
    return dict(sorted(files.items()))


def _parse_version(text: object) -> tuple[int, int]:
    m = _VERSION_RE.fullmatch(text) if isinstance(text, str) else None
    if m is None:
        raise ValueError(f"format_version {text!r} is not of the form 'MAJOR.MINOR'")
    return int(m.group(1)), int(m.group(2))


def check_format_version(value: object, source: str) -> tuple[int, int]:
    """Return ``(major, minor)`` of ``value``; raise unless the major version is ours.

    A reader of format 1.x reads every 1.y (newer minors only add optional
    fields and files, which it ignores) and refuses any other major version.
    """
    try:
        major, minor = _parse_version(value)
    except ValueError as e:
        raise UserInputError(f"{source}: {e}; this mhbench reads format {FORMAT_VERSION}") from None
    ours = _parse_version(FORMAT_VERSION)[0]
    if major != ours:
        raise UserInputError(
            f"{source}: dataset format_version {value} is not supported: this mhbench reads "
            f"format {ours}.x (it writes {FORMAT_VERSION}); use an mhbench release that reads "
            f"format {major}.x, or regenerate the dataset"
        )
    return major, minor


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Read and validate ``manifest.json``; :class:`UserInputError` says what is wrong."""
    p = Path(path)
    if not os.path.lexists(p):
        raise UserInputError(
            f"{p.parent} is not an mhbench dataset: no {MANIFEST} "
            "(a dataset whose writing did not finish has none)"
        )
    try:
        text = read_regular_file(p, "manifest", "a JSON file").decode("utf-8")
    except UnicodeDecodeError as e:
        raise UserInputError(f"{p}: cannot read ({e})") from None
    try:
        raw: Any = json.loads(text)
    except json.JSONDecodeError as e:
        raise UserInputError(f"{p}: not valid JSON ({e})") from None
    except RecursionError:
        raise UserInputError(f"{p}: JSON nested too deeply to be a manifest") from None
    if not isinstance(raw, dict):
        raise UserInputError(f"{p}: expected a JSON object, got {type(raw).__name__}")
    if "format_version" not in raw:
        raise UserInputError(f"{p}: no format_version field; expected {FORMAT_VERSION!r}")
    _, minor = check_format_version(raw["format_version"], str(p))
    if minor > _parse_version(FORMAT_VERSION)[1]:
        raw = _known_fields(Manifest, raw)
    try:
        return Manifest.model_validate_json(json.dumps(raw), strict=True)
    except ValidationError as e:
        lines = [
            f"  {'.'.join(str(x) for x in err['loc']) or '(top level)'}: {err['msg']}"
            for err in e.errors()
        ]
        raise UserInputError(f"{p}: invalid manifest:\n" + "\n".join(lines)) from None


def _known_fields(model: type[BaseModel], raw: dict[str, Any]) -> dict[str, Any]:
    """``raw`` without the fields ``model`` does not know, at every depth (objects of its
    nested models, alone or in lists): how a newer minor's manifest is read."""
    out = {}
    for name, value in raw.items():
        field = model.model_fields.get(name)
        if field is None:
            continue
        nested = next(
            (
                t
                for t in (field.annotation, *get_args(field.annotation))
                if isinstance(t, type) and issubclass(t, BaseModel)
            ),
            None,
        )
        if nested is not None and isinstance(value, dict):
            value = _known_fields(nested, value)
        elif nested is not None and isinstance(value, list):
            value = [_known_fields(nested, v) if isinstance(v, dict) else v for v in value]
        out[name] = value
    return out


def format_version_of(provenance: Provenance | None) -> str:
    """The oldest format whose fields a manifest with ``provenance`` uses: ``"1.3"`` where
    a worker rendered on a GPU (`RenderProvenance` ``device``, ``gpus``), else ``"1.2"``,
    so that a CPU dataset's manifest keeps its bytes."""
    return FORMAT_VERSION if provenance is not None and provenance.on_gpu else "1.2"


def manifest_bytes(manifest: Manifest) -> bytes:
    """The canonical ``manifest.json`` bytes: 2-space indent, files sorted, final newline."""
    data = manifest.model_dump(mode="json")
    data["files"] = dict(sorted(data["files"].items()))
    return (json.dumps(data, indent=2, ensure_ascii=False) + "\n").encode("utf-8")


def sha256_file(path: str | os.PathLike[str]) -> str:
    """Lowercase hex sha256 of a file's bytes."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()
