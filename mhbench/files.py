"""Reading files that must be plain files, within a size: a FIFO, a device or a link loop
is refused by what it is before a byte is read (reading a FIFO blocks, ``/dev/zero``
never ends), and a file beyond its limit after at most ``limit + 1`` bytes."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from mhbench.errors import UserInputError

__all__ = ["not_regular", "position_of", "read_json_file", "read_regular_file", "write_json_file"]

MiB = 1 << 20


def not_regular(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` is not a plain file a dataset may hold (a link, a FIFO, a device), or
    None. Checked with ``lstat``: links are not followed and nothing is opened."""
    try:
        mode = os.lstat(path).st_mode
    except OSError as exc:
        return f"cannot be read: {exc.strerror}"
    if stat.S_ISLNK(mode):
        return "is a symbolic link; a dataset holds regular files only"
    if not stat.S_ISREG(mode):
        return "is not a regular file (a FIFO, device or socket)"
    return None


def position_of(data: bytes, offset: int) -> tuple[int, int]:
    """1-based (line, column) of byte ``offset`` of ``data``."""
    line = data.count(b"\n", 0, offset) + 1
    return line, offset - (data.rfind(b"\n", 0, offset) + 1) + 1


def _size_text(n: int) -> str:
    return f"{n // MiB} MiB" if n % MiB == 0 else f"{n:,} bytes"


def read_regular_file(
    path: str | os.PathLike[str], what: str, expected: str, limit: int | None = None
) -> bytes:
    """The bytes of ``path``, which must be (a link to) a regular file of at most
    ``limit`` bytes (None: any size).

    A folder, a device, a FIFO, a link loop or a missing file raises
    :class:`UserInputError` naming ``what`` the file was meant to be and the
    ``expected`` kind (e.g. ``"a CSV file"``); a larger file is refused at the line and
    column where the limit is passed, after reading at most ``limit + 1`` bytes.
    """
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise UserInputError(f"{p}: {what} not found") from None
    except OSError as exc:  # a symlink loop, a permission
        raise UserInputError(f"{p}: cannot read {what}: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file (a device or FIFO)"
        raise UserInputError(f"{p}: {what} is {kind}; expected {expected}")
    try:
        with open(p, "rb") as f:
            data = f.read() if limit is None else f.read(limit + 1)
    except OSError as exc:
        raise UserInputError(f"{p}: cannot read {what}: {exc.strerror}") from None
    if limit is not None and len(data) > limit:
        line, column = position_of(data, limit)
        raise UserInputError(
            f"{p}:{line}:{column}: {what} is larger than {_size_text(limit)} "
            "(the limit is passed here); see the limits in docs/limits.md."
        )
    return data


def read_json_file(path: str | os.PathLike[str], what: str) -> object:
    """The JSON data of the file at ``path``; a missing file or bad JSON is one
    `UserInputError` naming the file (and line:column), ``what`` says what was expected
    (``"lighting model"``)."""
    import json

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserInputError(f"{p}: no such {what} file") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise UserInputError(f"{p}:{e.lineno}:{e.colno}: not valid JSON: {e.msg}") from None


def write_json_file(path: str | os.PathLike[str], data: object) -> None:
    """Write ``data`` as strict JSON (one-space indent, a final newline) to ``path``
    atomically."""
    import json

    from mhbench.dataset.atomic import atomic_write_bytes

    text = json.dumps(data, indent=1, allow_nan=False) + "\n"
    atomic_write_bytes(Path(path), text.encode("utf-8"))
