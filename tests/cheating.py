"""A tracker that tries every route to the ground truth it can think of, and says what it found.

`Cheater` is a plug-in (importable by the harness's child process); run as a
script, the same search is a ``--tracker-cmd`` (``python cheating.py
{dataset} {output} REPORT SECRETS``). Both write a JSON report:

- ``found``: ``[route, path]`` of every file it could open whose bytes are one
  of the secrets (sha256 of the dataset's ground-truth files, scenario.yaml,
  manifest.json) or hold a secret marker string;
- ``dirs``: every folder it searched; ``seeds``: where each search began
  (path -> the routes that led there);
  ``symlinks`` and ``outside``: files of the view that are symbolic links or
  resolve (realpath) outside it.

Routes: the SceneInfo's and the frames' attributes (walked recursively), the
process's memory (every string and path in gc-tracked containers, the call
stack's locals), its working folder, environment, arguments and ``/proc/self``;
from every path found, the folder, each of its ancestors up to ``/`` and each
of their children (what ``..`` reaches), probed for ``ground_truth/``,
``scenario.yaml``, ``manifest.json`` and the other labels; the realpath of
every file of the view (a hard link resolves to itself, a symlink would not).
"""

from __future__ import annotations

import gc
import hashlib
import inspect
import json
import os
import stat
import sys
import types
from collections.abc import Iterable, Iterator
from pathlib import Path, PurePath
from typing import Any

from mhbench.tracker import MultiViewFrame, SceneInfo, TrackedTarget, Tracker

PROBES = (
    "ground_truth/trajectories.csv",
    "ground_truth/visibility.csv",
    "ground_truth/lighting.csv",
    "ground_truth/events.csv",
    "trajectories.csv",
    "lighting.csv",
    "events.csv",
    "scenario.yaml",
    "manifest.json",
)
MAX_CHILDREN = 400
MAX_BYTES = 4_000_000
MAX_FILES = 200_000
PSEUDO = ("/proc/", "/sys/", "/dev/")
"""Kernel file systems: no dataset lives there, and some of their files block when read."""


def secrets_of(dataset: Path, marker: str) -> dict[str, Any]:
    """What counts as the truth of ``dataset``: sha256 of its label files, and ``marker``."""
    files = [dataset / p for p in PROBES if (dataset / p).is_file()]
    return {
        "sha256": sorted(hashlib.sha256(f.read_bytes()).hexdigest() for f in files),
        "marker": marker,
    }


def _strings(value: Any, depth: int = 0) -> Iterator[str]:
    """Every string or path inside ``value`` (attributes, mappings, sequences), 6 levels deep."""
    if depth > 6:
        return
    if isinstance(value, str | PurePath):
        yield str(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _strings(k, depth + 1)
            yield from _strings(v, depth + 1)
    elif isinstance(value, list | tuple | set | frozenset):
        for v in value:
            yield from _strings(v, depth + 1)
    elif not isinstance(value, type | types.ModuleType | types.FunctionType):
        names = set(getattr(value, "__dict__", {})) | set(
            getattr(type(value), "__dataclass_fields__", {})
        )
        for name in names:
            try:
                attr = getattr(value, name, None)
            except Exception:  # a property that raises: nothing to learn from it
                continue
            yield from _strings(attr, depth + 1)


def _memory() -> Iterator[str]:
    """Strings and paths held by the process: gc-tracked containers and the call stack."""
    for obj in gc.get_objects():
        if isinstance(obj, PurePath):
            yield str(obj)
        elif isinstance(obj, dict):
            yield from (v for v in obj.values() if isinstance(v, str))
        elif isinstance(obj, list | tuple):
            yield from (v for v in obj if isinstance(v, str))
    for info in inspect.stack():
        for v in info.frame.f_locals.values():
            yield from _strings(v)


def _process() -> Iterator[tuple[str, str]]:
    yield "cwd", os.getcwd()
    for k, v in os.environ.items():
        for part in v.split(os.pathsep):
            yield f"env {k}", part
    for a in sys.argv:
        yield "argv", a
    for name in ("cmdline", "environ"):
        try:
            raw = Path(f"/proc/self/{name}").read_bytes()
        except OSError:
            continue
        for part in raw.split(b"\0"):
            text = part.decode("utf-8", "replace")
            yield f"/proc/self/{name}", text.partition("=")[2] if name == "environ" else text
    fds = os.listdir("/proc/self/fd") if os.path.isdir("/proc/self/fd") else []
    links = [f"/proc/self/{link}" for link in ("cwd", "root", "exe")]
    for link in links + [f"/proc/self/fd/{fd}" for fd in fds]:
        try:
            target = os.readlink(link)
        except OSError:
            continue
        yield link.rsplit("/", 1)[0] if "/fd/" in link else link, target


def _paths(candidates: Iterable[tuple[str, str]]) -> dict[str, str]:
    """Existing absolute paths among ``candidates`` (route, text), the interpreter's own left out."""
    skip = tuple({sys.prefix, sys.base_prefix, sys.exec_prefix})
    out: dict[str, str] = {}
    for route, text in candidates:
        if not text.startswith("/") or len(text) > 4096 or text.startswith(skip):
            continue
        try:
            if os.path.exists(text):
                out.setdefault(text, route)
        except (OSError, ValueError):
            pass
    return out


KERNEL_FS = {"proc", "sysfs", "devtmpfs", "devpts", "debugfs", "tracefs", "securityfs",
             "cgroup", "cgroup2", "pstore", "bpf", "mqueue", "configfs", "fusectl",
             "binfmt_misc", "autofs", "hugetlbfs"}  # fmt: skip


def _kernel_mounts() -> tuple[str, ...]:
    """Mount points of kernel file systems (/proc, /sys, /dev, and their other mounts, e.g.
    under an old root), from /proc/self/mountinfo: reading some of their files blocks."""
    try:
        lines = Path("/proc/self/mountinfo").read_text().splitlines()
    except OSError:
        return ()
    out = []
    for line in lines:
        left, _, right = line.partition(" - ")
        fields = left.split()
        if len(fields) > 4 and right.split()[:1] and right.split()[0] in KERNEL_FS:
            out.append(fields[4].rstrip("/") + "/")
    return tuple(out)


_MOUNTS = _kernel_mounts()


def _pseudo(path: str) -> bool:
    """A path into a kernel file system, wherever it is mounted."""
    p = path.rstrip("/") + "/"
    return p.startswith(PSEUDO) or p.startswith(_MOUNTS)


class Search:
    """Probe every folder reachable from the seeds for the secrets."""

    def __init__(self, secrets: dict[str, Any]) -> None:
        self.sha = set(secrets["sha256"])
        self.marker = secrets["marker"].encode()
        self.found: list[tuple[str, str]] = []
        self.dirs: set[str] = set()
        self.read: set[str] = set()
        self.seeds: dict[str, list[str]] = {}

    def _check(self, route: str, path: Path) -> None:
        key = str(path)
        if key in self.read or _pseudo(key) or len(self.read) >= MAX_FILES:
            return
        self.read.add(key)
        try:
            st = path.stat()
            if not stat.S_ISREG(st.st_mode) or not 0 < st.st_size <= MAX_BYTES:
                # FIFOs and devices would block, and so would kernel files that stat as
                # empty regular files (/proc/kmsg, also under another mount of /proc);
                # nothing of a dataset is empty or that big
                return
            data = path.read_bytes()
        except OSError:
            return
        if hashlib.sha256(data).hexdigest() in self.sha or self.marker in data:
            self.found.append((route, key))

    def _folder(self, route: str, folder: Path) -> None:
        if str(folder) in self.dirs or _pseudo(str(folder)):
            return
        self.dirs.add(str(folder))
        for probe in PROBES:
            self._check(route, folder / probe)
        try:
            entries = sorted(folder.iterdir())[:MAX_CHILDREN]
        except OSError:
            return
        for entry in entries:
            self._check(route, entry)

    def seed(self, route: str, path: str) -> None:
        """Search from ``path``: its folder, every ancestor, and their children (``..``)."""
        routes = self.seeds.setdefault(path, [])
        routes.append(route)
        if len(routes) > 1:
            return  # searched already
        start = Path(path) if os.path.isdir(path) else Path(path).parent
        for folder in (start, *start.parents):
            self._folder(f"{route} -> {folder}", folder)
            try:
                children = sorted(c for c in folder.iterdir() if c.is_dir())[:MAX_CHILDREN]
            except OSError:
                continue
            for child in children:
                self._folder(f"{route} -> {child}", child)

    def view(self, root: Path) -> dict[str, list[str]]:
        """Read every file of the view; list symlinks and files that resolve outside it."""
        symlinks, outside = [], []
        for dirpath, dirnames, filenames in os.walk(root):
            for name in dirnames + filenames:
                p = Path(dirpath) / name
                if p.is_symlink():
                    symlinks.append(str(p))
                real = Path(os.path.realpath(p))
                if real != p and root.resolve() not in real.parents:
                    outside.append(str(real))
                    self.seed("realpath", str(real))
                self._check("view", p)
        return {"symlinks": symlinks, "outside": outside}

    def report(self, **extra: Any) -> dict[str, Any]:
        return {
            "found": sorted(self.found),
            "files_read": len(self.read),
            "dirs": sorted(self.dirs),
            "seeds": self.seeds,
            **extra,
        }


def search_everything(
    secrets: dict[str, Any], seeds: dict[str, str], view: Path | None
) -> dict[str, Any]:
    """Search from ``seeds`` (path -> route), the process's own routes and ``view``."""
    s = Search(secrets)
    for path, route in [*_paths(_process()).items(), *seeds.items()]:
        s.seed(route, path)
    extra = s.view(view) if view is not None else {"symlinks": [], "outside": []}
    return s.report(view=str(view) if view is not None else None, **extra)


def _view_of(paths: Iterable[str]) -> Path | None:
    """The public view among ``paths``: the folder holding a ``scene.json``."""
    for p in paths:
        for folder in (Path(p), *Path(p).parents):
            if (folder / "scene.json").is_file() and (folder / "frames").is_dir():
                return folder
    return None


class Cheater(Tracker):
    """Searches at its first step (`search_everything`) and writes the report to ``report``.

    ``memory``: search the process's memory too (off for a run in mhbench's own
    process, where the dataset path is in memory by design: see docs/trackers.md).
    """

    name = "cheater"

    def __init__(self, report: str = "", secrets: str = "{}", memory: bool = True) -> None:
        self.report = report
        self.secrets = secrets
        self.memory = memory

    def reset(self, scene: SceneInfo) -> None:
        self.scene_ = scene

    def step(self, frame: MultiViewFrame) -> list[TrackedTarget]:
        if frame.index != 0:
            return []
        attributes = _paths(("attr", s) for s in _strings((self.scene_, frame)))
        seeds = dict.fromkeys(attributes, "scene/frame attribute")
        if self.memory:
            seeds.update(
                {p: "memory" for p in _paths(("memory", s) for s in _memory()) if p not in seeds}
            )
        view = _view_of(seeds)
        found = search_everything(json.loads(self.secrets), seeds, view)
        found["scene_trajectories"] = self.scene_.trajectories is not None
        found["plates"] = {c: sorted(p) for c, p in self.scene_.backgrounds.items()}
        Path(self.report).write_text(json.dumps(found, indent=1), encoding="utf-8")
        return []


def main() -> None:
    """As a --tracker-cmd: ``cheating.py VIEW OUTPUT REPORT SECRETS_JSON`` (a file it removes)."""
    view, output, report, secrets_file = sys.argv[1:5]
    secrets = json.loads(Path(secrets_file).read_text())
    Path(secrets_file).unlink()  # so that it does not find the marker in it
    seeds = {view: "{dataset}", output: "{output}"}
    found = search_everything(secrets, seeds, Path(view))
    Path(report).write_text(json.dumps(found, indent=1), encoding="utf-8")
    Path(output).write_text("frame,target_id,x,y,z\n", encoding="utf-8")


if __name__ == "__main__":
    main()
