"""What an interrupted generation has finished: shards, their files and checksums.

``progress.json`` sits in the work folder next to the dataset being built.
A shard counts as done on resume only if every file it wrote still has the
sha256 recorded when it finished.
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field
from pathlib import Path

from mhbench.dataset.atomic import atomic_write_bytes
from mhbench.dataset.manifest import sha256_file

__all__ = ["Progress"]


@dataclass
class Progress:
    """Done shards of one scenario (identified by its content hash)."""

    path: Path
    scenario_hash: str
    done: dict[str, dict[str, str]] = field(default_factory=dict)
    """shard id -> {dataset-relative path: sha256}"""
    failed: dict[str, str] = field(default_factory=dict)
    """shard id -> why it failed (with the Blender log's path), from the last run"""
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @classmethod
    def load(cls, path: Path, scenario_hash: str) -> Progress:
        """The recorded progress, or a fresh one if none (or another scenario's) is there."""
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (FileNotFoundError, json.JSONDecodeError):
            return cls(path, scenario_hash)
        if data.get("scenario_hash") != scenario_hash:
            return cls(path, scenario_hash)
        done = {k: dict(v) for k, v in data.get("done", {}).items()}
        return cls(path, scenario_hash, done, dict(data.get("failed", {})))

    def verified(self, shard: str, dataset_root: Path) -> bool:
        """Whether ``shard`` is recorded done and all its files still match."""
        files = self.done.get(shard)
        if files is None:
            return False
        for rel, digest in files.items():
            p = dataset_root / rel
            if not p.is_file() or sha256_file(p) != digest:
                return False
        return True

    def mark_done(self, shard: str, dataset_root: Path, files: list[str]) -> None:
        """Record ``shard`` done with the current checksums of ``files`` (written atomically)."""
        digests = {rel: sha256_file(dataset_root / rel) for rel in sorted(files)}
        with self._lock:
            self.done[shard] = digests
            self.failed.pop(shard, None)
            self._save()

    def mark_failed(self, reasons: dict[str, str]) -> None:
        """Record failed shards and why (they are rendered again on resume)."""
        with self._lock:
            self.failed.update(reasons)
            self._save()

    def _save(self) -> None:
        data = {"scenario_hash": self.scenario_hash, "done": self.done, "failed": self.failed}
        atomic_write_bytes(self.path, json.dumps(data, indent=1, sort_keys=True).encode("utf-8"))

    def forget(self, shard: str) -> None:
        """Drop a shard whose files no longer match (it is rendered again)."""
        with self._lock:
            self.done.pop(shard, None)
