"""Atomic file and directory writing.

A file is written to a temporary name in the same directory, flushed and
fsynced, then renamed over its final name with :func:`os.replace`, so a reader
sees either the old file or the complete new one, never a partial file. A
whole directory is built under a temporary sibling name and renamed into
place when complete (:class:`AtomicDirectory`).
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Self

from mhbench.errors import UserInputError

__all__ = [
    "TEMPORARY_NAME",
    "AtomicDirectory",
    "atomic_path",
    "atomic_write_bytes",
    "fsync_dir",
    "link_or_copy",
    "remove_temporaries",
]


def fsync_dir(path: Path) -> None:
    """Fsync a directory so a rename inside it is durable (no-op where unsupported)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it becomes ``path``.

    The caller writes the complete file to the yielded path (by any means, for
    example a third-party writer). When the block exits normally the file is
    fsynced and renamed over ``path``; when it raises, the temporary file is
    removed and ``path`` is untouched. The temporary name keeps the suffix
    (``.calibration.tmp-1a2b3c4d.json``) and starts with a dot.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.stem}.tmp-{secrets.token_hex(4)}{final.suffix}")
    try:
        yield tmp
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(final.parent)


TEMPORARY_NAME = re.compile(r"\..+\.tmp-[0-9a-f]{8}(\.[^/.]+)?")
"""The name `atomic_path` gives a file while it is written (``.calibration.tmp-1a2b3c4d.json``)."""


def remove_temporaries(root: str | os.PathLike[str]) -> list[str]:
    """Delete the half-written files a killed run left under ``root`` (`TEMPORARY_NAME`; no
    finished file has such a name); returns their paths relative to ``root``, sorted."""
    base = Path(root)
    removed = []
    for dirpath, _dirnames, filenames in os.walk(base):
        for name in filenames:
            if TEMPORARY_NAME.fullmatch(name):
                path = Path(dirpath) / name
                path.unlink(missing_ok=True)
                removed.append(path.relative_to(base).as_posix())
    return sorted(removed)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes | Callable[[], bytes]) -> None:
    """Write ``data`` to ``path`` atomically (temp file, fsync, :func:`os.replace`).

    ``data`` may be a callable producing the bytes; if it raises, nothing is
    left under ``path`` or a temporary name.
    """
    with atomic_path(path) as tmp:
        payload = data() if callable(data) else data
        with open(tmp, "wb") as f:
            f.write(payload)
            f.flush()
            os.fsync(f.fileno())


def link_or_copy(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
    """Make ``dst`` a hard link to ``src``, or a copy where linking fails (another file
    system); never a symlink. Parent folders of ``dst`` are created."""
    out = Path(dst)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, out)
    except OSError:
        shutil.copyfile(src, out)


class AtomicDirectory:
    """A directory built under a temporary sibling name and renamed into place.

    ``path`` is the temporary directory to fill (a fresh hidden sibling of
    ``final``, or the given ``staging`` folder, which may already hold the
    files of an interrupted run); :meth:`commit` renames it to
    ``final`` (replacing an existing ``final`` only with ``overwrite=True``:
    the old one is first renamed aside, then removed), :meth:`abort` removes
    it. Used as a context manager, the block commits on normal exit and
    aborts on an exception.
    """

    def __init__(
        self,
        final: str | os.PathLike[str],
        *,
        overwrite: bool = False,
        staging: str | os.PathLike[str] | None = None,
    ) -> None:
        self.final = Path(final)
        self.overwrite = overwrite
        if self.final.exists() and not overwrite:
            raise UserInputError(f"{self.final} already exists; pass overwrite=True to replace it")
        self.final.parent.mkdir(parents=True, exist_ok=True)
        if staging is None:
            self.path = self.final.with_name(f".{self.final.name}.partial-{secrets.token_hex(4)}")
            self.path.mkdir()
        else:  # a known folder, kept between runs so that an interrupted build resumes
            self.path = Path(staging)
            self.path.mkdir(parents=True, exist_ok=True)
        self._done = False

    @property
    def done(self) -> bool:
        """True once committed or aborted."""
        return self._done

    def commit(self) -> Path:
        """Rename the temporary directory to ``final`` and return ``final``."""
        self._check_open()
        old: Path | None = None
        if self.final.exists():
            if not self.overwrite:
                raise UserInputError(
                    f"{self.final} already exists; pass overwrite=True to replace it"
                )
            old = self.final.with_name(f".{self.final.name}.old-{secrets.token_hex(4)}")
            os.replace(self.final, old)
        os.replace(self.path, self.final)
        fsync_dir(self.final.parent)
        self._done = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.final

    def abort(self) -> None:
        """Remove the temporary directory; ``final`` is untouched."""
        if not self._done:
            shutil.rmtree(self.path, ignore_errors=True)
            self._done = True

    def _check_open(self) -> None:
        if self._done:
            raise RuntimeError(f"{self.path} was already committed or aborted")

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            self.abort()
        elif not self._done:
            self.commit()
