"""``mhbench verify DATASET --against OTHER/manifest.json``: a regenerated dataset against a
published one, under the contract of docs/dataset-format.md ("The same bytes on other
machines").

Three kinds of files:

- *everywhere* (`EVERYWHERE`): ``scenario.yaml``, ``calibration.json`` and
  ``ground_truth/trajectories.csv`` come from the scenario and the scene Blender
  builds, not from rendered pixels: the same bytes on every machine.
- *rendered*: every other file (frames, plates, the tables and extras read from
  rendered passes). Made with the same *render identity* (`render_identity`: mhbench
  and Blender versions, engine, Cycles kernel and BVH, architecture and system, and
  the CPU's instruction sets where Embree, the denoiser or Workbench pick their own
  code; numpy and OpenCV versions) they hold the same content; PNG bytes may still differ with the
  zlib that compresses them, so PNGs are compared by their pixels. Made with another
  render identity they may differ within `BOUNDS`.
- ``manifest.json`` itself: the scenario hash, seed, fps, frame count and cameras must
  be equal.

Contents are compared when ``OTHER``'s files lie beside its manifest (and match
its hashes); with the manifest alone only hashes are compared.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from mhbench.dataset.layout import MANIFEST
from mhbench.dataset.manifest import Manifest, load_manifest, sha256_file

__all__ = [
    "BOUNDS",
    "EVERYWHERE",
    "Bounds",
    "CompareReport",
    "FileVerdict",
    "PixelBound",
    "compare_datasets",
    "render_identity",
]

EVERYWHERE = ("scenario.yaml", "calibration.json", "ground_truth/trajectories.csv")
"""Files that are byte-identical wherever the dataset is made."""


@dataclass(frozen=True)
class PixelBound:
    """How far two renders of one image by other kernels may be apart (8-bit levels,
    the largest difference of a pixel's three channels)."""

    mean_abs: float = 0.5
    """Mean over the image's pixels, at most."""
    share_over_8: float = 0.01
    """Share of pixels that differ by more than 8 levels, at most."""


@dataclass(frozen=True)
class Bounds:
    """The contract's bounds across render identities.

    Frames and plates: `PixelBound`. ``visibility.csv``: ``visible_px`` and
    ``full_px`` within ``visible_px_pad + visible_px_share * full_px`` pixels, the
    fractions within ``fraction``, bbox corners within ``bbox_px`` (empty on one side
    only where at most ``visible_px_pad`` pixels are visible). ``lighting.csv``:
    ``mean_v`` within ``mean_v`` levels, ``light_level`` within a relative
    ``light_level_rel``, ``clipped`` within ``clipped``. Labels and events derived
    from them by thresholds (``condition``, ``events.csv``) may differ; they are
    counted.
    """

    pixels: PixelBound = PixelBound()
    visible_px_pad: int = 2
    visible_px_share: float = 0.02
    fraction: float = 0.02
    bbox_px: float = 2.0
    mean_v: float = 0.5
    light_level_rel: float = 1e-4
    clipped: float = 0.01


BOUNDS = Bounds()
"""The bounds `compare_datasets` applies (docs/dataset-format.md states them)."""

Verdict = Literal["identical", "same content", "allowed", "problem"]


@dataclass(frozen=True)
class FileVerdict:
    """One file: its verdict and why."""

    path: str
    verdict: Verdict
    detail: str = ""
    mean_abs: float = 0.0
    """For PNGs: mean absolute pixel difference (picks the worst of a folded group)."""


@dataclass
class CompareReport:
    """The result of `compare_datasets`; ``ok`` unless the contract is broken."""

    dataset: Path
    against: Path
    same_render: bool
    identity: dict[str, object]
    other_identity: dict[str, object]
    files: list[FileVerdict] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no file breaks the contract."""
        return not self.problems and all(f.verdict != "problem" for f in self.files)

    def count(self, verdict: Verdict) -> int:
        """How many files got ``verdict``."""
        return sum(f.verdict == verdict for f in self.files)

    def __str__(self) -> str:
        head = "matches" if self.ok else "breaks the contract of"
        lines = [f"{self.dataset} {head} {self.against}:"]
        if self.same_render:
            lines.append("  the same render identity")
        else:
            changed = sorted(
                k
                for k in {*self.identity, *self.other_identity}
                if self.identity.get(k) != self.other_identity.get(k)
            )
            lines.append(
                "  another render identity: "
                + "; ".join(
                    f"{k} {self.identity.get(k)} vs {self.other_identity.get(k)}" for k in changed
                )
            )
        lines += [f"  problem: {p}" for p in self.problems]
        lines.append(f"  identical: {self.count('identical')} files")
        for verdict, label in (
            ("same content", "same content, other bytes"),
            ("allowed", "differs, allowed on another render identity"),
            ("problem", "problem"),
        ):
            group = [f for f in self.files if f.verdict == verdict]
            if group:
                lines.append(f"  {label}: {len(group)} files")
                shown = group if verdict == "problem" else _summarise(group)
                lines += [f"    {f.path}: {f.detail}" for f in shown[:_LISTED]]
                if len(shown) > _LISTED:
                    lines.append(f"    ... and {len(shown) - _LISTED} more")
        return "\n".join(lines)


_LISTED = 50
"""Files listed per verdict in a report, then their count."""


def _summarise(files: list[FileVerdict]) -> list[FileVerdict]:
    """Frames and plates folded into one line per folder and detail, others listed."""
    out: list[FileVerdict] = []
    folded: dict[tuple[str, str], int] = {}
    for f in files:
        top = f.path.split("/")[0]
        if top in ("frames", "background") and f.detail.startswith(("pixels", "hash")):
            key = (f"{top}/", f.detail.split(":")[0])
            folded[key] = folded.get(key, 0) + 1
        else:
            out.append(f)
    for (folder, detail), n in sorted(folded.items()):
        group = [f for f in files if f.path.startswith(folder) and f.detail.startswith(detail)]
        if len({f.detail for f in group}) == 1:
            out.append(FileVerdict(folder, group[0].verdict, f"{n} files, {group[0].detail}"))
            continue
        worst = max(group, key=lambda f: f.mean_abs)
        stats = worst.detail.split(": ", 1)[-1]
        out.append(
            FileVerdict(
                folder, files[0].verdict, f"{n} files, {detail}; worst {worst.path}: {stats}"
            )
        )
    return out


def render_identity(manifest: Manifest) -> dict[str, object]:
    """What decides a rendered file's content (empty without provenance).

    mhbench and Blender versions, engine, the Cycles kernels and BVHs the workers used, the
    architecture and system (other builds, other compilers), numpy and OpenCV
    versions; the CPU's instruction sets too where code picks its own by them
    (Embree, OpenImageDenoise, Workbench's OpenGL); the GPU backend and devices where a
    GPU rendered (`generate --device gpu`). Threads do not count: they change no pixel.
    """
    p = manifest.provenance
    if p is None:
        return {}
    identity: dict[str, object] = {
        "mhbench": manifest.mhbench_version,
        "blender": manifest.blender_version,
        "engine": p.engine,
        "kernel": ",".join(sorted({r.kernel for r in p.renders})) or None,
        "bvh": ",".join(sorted({r.bvh for r in p.renders})) or None,
        "machine": p.machine,
        "system": p.system,
        "numpy": p.numpy,
        "opencv": p.opencv,
    }
    if p.engine != "cycles" or any(r.bvh == "embree" for r in p.renders) or not p.deterministic:
        identity["cpu_flags"] = ",".join(p.cpu_flags)
    if p.on_gpu:  # the backend and the cards
        identity["device"] = ",".join(sorted({" ".join((r.device, *r.gpus)) for r in p.renders}))
    return identity


def _denoised(root: Path) -> bool:
    import yaml

    try:
        data = yaml.safe_load((root / "scenario.yaml").read_text(encoding="utf-8"))
        return bool(data.get("render", {}).get("denoise", False))
    except (OSError, yaml.YAMLError, AttributeError):
        return False


def _png_pixels(path: Path) -> np.ndarray | None:
    import cv2

    image = cv2.imdecode(np.fromfile(path, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    return None if image is None else image.astype(np.int32)


def _compare_png(ours: Path, theirs: Path, same_render: bool, bound: PixelBound) -> FileVerdict:
    a, b = _png_pixels(ours), _png_pixels(theirs)
    rel = ""
    if a is None or b is None:
        return FileVerdict(rel, "problem", "cannot be decoded")
    if a.shape != b.shape:
        return FileVerdict(rel, "problem", f"size {a.shape} vs {b.shape}")
    d = np.abs(a - b)
    d = d.max(axis=-1) if d.ndim == 3 else d
    if not d.any():
        return FileVerdict(rel, "same content", "pixels equal, other PNG encoding")
    mean, over = float(d.mean()), float((d > 8).mean())
    stats = f"max abs {int(d.max())}, mean abs {mean:.3f}, {over:.4f} of pixels off by more than 8"
    if same_render:
        why = f"pixels differ with the same render identity: {stats}"
        return FileVerdict(rel, "problem", why, mean)
    if mean > bound.mean_abs or over > bound.share_over_8:
        why = (
            f"pixels beyond the bound (mean abs <= {bound.mean_abs}, "
            f"share over 8 <= {bound.share_over_8}): {stats}"
        )
        return FileVerdict(rel, "problem", why, mean)
    return FileVerdict(rel, "allowed", f"pixels within the bound: {stats}", mean)


def _close(a: np.ndarray, b: np.ndarray, tol: np.ndarray | float) -> np.ndarray:
    """Element-wise: equal (NaN with NaN) or within ``tol``."""
    both_nan = np.isnan(a) & np.isnan(b)
    with np.errstate(invalid="ignore"):
        return both_nan | (np.abs(a - b) <= tol)


def _compare_table(ours: Path, theirs: Path, rel: str, same_render: bool) -> FileVerdict:
    import pandas as pd

    a, b = (
        pd.read_csv(ours, keep_default_na=False, na_values=[""]),
        pd.read_csv(theirs, keep_default_na=False, na_values=[""]),
    )
    if list(a.columns) != list(b.columns):
        return FileVerdict(rel, "problem", f"columns {list(a.columns)} vs {list(b.columns)}")
    changed = [c for c in a.columns if len(a) != len(b) or not a[c].equals(b[c])]
    if not changed:
        return FileVerdict(rel, "same content", "the same values, other bytes")
    if same_render:
        return FileVerdict(
            rel, "problem", f"values differ with the same render identity: {', '.join(changed)}"
        )
    name = rel.rsplit("/", 1)[-1]
    if name == "events.csv" or rel.startswith("extras/"):
        return FileVerdict(
            rel, "allowed", f"{len(a)} vs {len(b)} rows; {', '.join(changed)} differ"
        )
    keys = {"visibility.csv": ["frame", "camera", "target_id"], "lighting.csv": ["frame", "camera"]}
    key = keys.get(name)
    if key is None or len(a) != len(b) or not a[key].equals(b[key]):
        return FileVerdict(rel, "problem", f"other rows ({len(a)} vs {len(b)})")
    broken, notes = [], []

    def check(column: str, ok: np.ndarray, what: str) -> None:
        bad = int((~ok).sum())
        diff = np.abs(a[column].to_numpy(float) - b[column].to_numpy(float))
        worst = float(np.nanmax(diff)) if np.isfinite(diff).any() else 0.0
        if bad:
            broken.append(f"{column} beyond {what} in {bad} rows (worst {worst:.4g})")
        elif worst > 0:
            notes.append(f"{column} max diff {worst:.4g}")

    if name == "visibility.csv":
        pad, share = BOUNDS.visible_px_pad, BOUNDS.visible_px_share
        full = np.maximum(a["full_px"].to_numpy(float), b["full_px"].to_numpy(float))
        tol = pad + share * full
        for c in ("visible_px", "full_px"):
            check(
                c,
                _close(a[c].to_numpy(float), b[c].to_numpy(float), tol),
                f"{pad} + {share} * full_px",
            )
        for c in ("in_frame_fraction", "visible_fraction"):
            t = BOUNDS.fraction
            check(c, _close(a[c].to_numpy(float), b[c].to_numpy(float), t), f"{t}")
        few = np.minimum(a["visible_px"].to_numpy(), b["visible_px"].to_numpy()) <= pad
        for c in ("bbox_x0", "bbox_y0", "bbox_x1", "bbox_y1"):
            x, y = a[c].to_numpy(float), b[c].to_numpy(float)
            ok = _close(x, y, BOUNDS.bbox_px) | (few & (np.isnan(x) != np.isnan(y)))
            check(c, ok, f"{BOUNDS.bbox_px} px")
    else:
        check(
            "mean_v",
            _close(a.mean_v.to_numpy(float), b.mean_v.to_numpy(float), BOUNDS.mean_v),
            f"{BOUNDS.mean_v} levels",
        )
        level = np.abs(a.light_level.to_numpy(float))
        rel_tol = BOUNDS.light_level_rel * np.maximum(level, 1e-12)
        check(
            "light_level",
            _close(a.light_level.to_numpy(float), b.light_level.to_numpy(float), rel_tol),
            f"a relative {BOUNDS.light_level_rel}",
        )
        check(
            "clipped",
            _close(a.clipped.to_numpy(float), b.clipped.to_numpy(float), BOUNDS.clipped),
            f"{BOUNDS.clipped}",
        )
        flips = int((a.condition != b.condition).sum())
        if flips:
            notes.append(f"condition differs in {flips} rows")
    if broken:
        return FileVerdict(rel, "problem", "; ".join(broken))
    return FileVerdict(rel, "allowed", "within the bounds: " + ("; ".join(notes) or "no change"))


def _theirs(root: Path, rel: str, digest: str) -> Path | None:
    """``root / rel`` when it is there with the published hash (else its content is unknown)."""
    path = root / rel
    try:
        if path.is_file() and not path.is_symlink() and sha256_file(path) == digest:
            return path
    except OSError:
        pass
    return None


def _hash_only(rel: str, same_render: bool, ours: Manifest, theirs: Manifest) -> FileVerdict:
    pa, pb = ours.provenance, theirs.provenance
    if same_render and rel.endswith(".png") and pa and pb and pa.zlib != pb.zlib:
        return FileVerdict(rel, "allowed", f"hash differs; another zlib ({pa.zlib} vs {pb.zlib})")
    if same_render:
        return FileVerdict(rel, "problem", "hash differs with the same render identity")
    return FileVerdict(
        rel, "allowed", "hash differs (content not compared: not beside the manifest)"
    )


def _scenario_problems(a: Manifest, b: Manifest) -> Iterable[str]:
    for name in ("scenario_hash", "seed", "fps", "n_frames", "cameras"):
        if getattr(a, name) != getattr(b, name):
            yield f"{name} {getattr(a, name)!r} vs {getattr(b, name)!r}: not the same scenario"


def compare_datasets(dataset: Path, against: Path) -> CompareReport:
    """Compare ``dataset`` with a published dataset's manifest ``against`` (or its folder).

    Raises `UserInputError` when a manifest cannot be read.
    """
    against_manifest = against / MANIFEST if against.is_dir() else against
    ours = load_manifest(dataset / MANIFEST)
    theirs = load_manifest(against_manifest)
    identity, other = render_identity(ours), render_identity(theirs)
    if identity and _denoised(dataset):
        identity["cpu_flags"] = ",".join(ours.provenance.cpu_flags)  # type: ignore[union-attr]
        if theirs.provenance is not None:
            other["cpu_flags"] = ",".join(theirs.provenance.cpu_flags)
    same = bool(identity) and identity == other
    report = CompareReport(dataset, against_manifest, same, identity, other)
    report.problems += _scenario_problems(ours, theirs)
    missing = sorted(set(theirs.files) - set(ours.files))
    extra = sorted(set(ours.files) - set(theirs.files))
    report.problems += [f"{rel}: published, missing here" for rel in missing]
    report.problems += [f"{rel}: here, not published" for rel in extra]
    root = against_manifest.parent
    for rel in sorted(set(ours.files) & set(theirs.files)):
        if ours.files[rel] == theirs.files[rel]:
            report.files.append(FileVerdict(rel, "identical"))
            continue
        if rel in EVERYWHERE:
            report.files.append(FileVerdict(rel, "problem", "must be identical everywhere"))
            continue
        path = _theirs(root, rel, theirs.files[rel])
        if path is None:
            report.files.append(_hash_only(rel, same, ours, theirs))
        elif rel.endswith(".png"):
            v = _compare_png(dataset / rel, path, same, BOUNDS.pixels)
            if (
                v.verdict == "problem"
                and rel.startswith("extras/")
                and not same
                and v.detail.startswith("pixels beyond")
            ):
                v = FileVerdict(rel, "allowed", "labels differ" + v.detail.split(":", 1)[1])
            report.files.append(FileVerdict(rel, v.verdict, v.detail, v.mean_abs))
        elif rel.endswith(".csv"):
            report.files.append(_compare_table(dataset / rel, path, rel, same))
        elif same:
            report.files.append(
                FileVerdict(rel, "problem", "differs with the same render identity")
            )
        else:
            report.files.append(FileVerdict(rel, "allowed", "differs (not compared by content)"))
    return report
