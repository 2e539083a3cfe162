"""Faults while generating: SIGKILL at seeded points then ``--resume``, a full disk, two runs at once.

The kills use the test hook of `mhbench.dataset.atomic.fault_point`: a clean
run traced with ``MHBENCH_FAULT_TRACE`` lists every point where a kill leaves
something different (a file half-written, written under its temporary name,
renamed; the publish rename; each step of the clean-up), and a run with
``MHBENCH_FAULT_AFTER=N`` SIGKILLs its process group (its Blender workers too)
at the N-th. Ten points are drawn from a seed, one from each kind of point
and two from all of them; the default run tries two of them (a frame
half-written, the publish rename) and one kill during a resume. All of them::

    scripts/fault-trials        # MHBENCH_FAULT_TRIALS=10, prints "10/10"

``MHBENCH_FAULT_SEED`` (default 14) draws other points.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from mhbench.dataset import atomic, verify_dataset
from mhbench.dataset.atomic import (
    FAULT_AFTER,
    FAULT_TRACE,
    TEMPORARY_NAME,
    AtomicDirectory,
    LockedError,
    NoSpaceError,
    atomic_write_bytes,
    exclusive_lock,
    recover_set_aside,
    remove_temporaries,
)

TINY = (
    "extends: smoke\nname: tiny\nduration_s: 2.2\n"
    "cameras:\n"
    "  - name: cam0\n    resolution: [24, 18]\n"
    "    intrinsics: {type: pinhole, fx: 15.8, fy: 15.7, cx: 12.1, cy: 8.9}\n"
    "    extrinsics: {type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "  - name: cam1\n    resolution: [24, 18]\n"
    "    intrinsics: {type: pinhole, fx: 15.4, fy: 16.1, cx: 11.6, cy: 9.2}\n"
    "    distortion: [-0.2, 0.04, 0.0, 0.0, 0.0]\n"
    "    extrinsics: {type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}\n"
    "render: {samples: 1, sensor_noise: {sigma: 2.0}}\n"
    "outputs: {instance_masks: true}\n"
)
"""33 frames (2 shards) of two 24x18 cameras, one distorted, with sensor noise, instance
masks, plates and the lighting calibration: about 450 fault points, 5 s a run here."""

SEED = int(os.environ.get("MHBENCH_FAULT_SEED", "14"))
TRIALS = int(os.environ.get("MHBENCH_FAULT_TRIALS", "2"))
"""How many of the ten seeded points to try (``scripts/fault-trials``: all ten)."""


# --- without Blender: the lock, the temporaries, the publish, the full-disk error -------------


def test_a_second_holder_of_the_lock_is_refused_with_the_holders_pid(tmp_path: Path) -> None:
    lock = tmp_path / ".x.lock"
    with exclusive_lock(lock, "x") as held:
        assert held == lock and lock.read_text() == f"{os.getpid()}\n"
        with pytest.raises(LockedError) as info, exclusive_lock(lock, "the dataset x"):
            pass
        assert info.value.pid == os.getpid()
        assert str(info.value) == (
            f"the dataset x is in use by another process (process {os.getpid()}): "
            f"it holds the lock {lock}"
        )
    assert not lock.exists()
    lock.write_text("999999\n")  # left by a killed holder: nobody holds it
    with exclusive_lock(lock, "x"):
        assert lock.read_text() == f"{os.getpid()}\n"


def test_the_temporaries_of_every_writer_are_recognised(tmp_path: Path) -> None:
    leftovers = [
        ".000031.tmp-1a2b3c4d.png",  # atomic_path
        ".scenario.tmp-0badf00d.yaml",
        ".progress.tmp-12345678.json",
        ".calibration.json.k2x_9abq.tmp",  # mhbench.calibration (mkstemp)
        ".000003.exr.partial.exr",  # the Blender worker
        ".000003.json.partial",
        ".parts.partial.npz",
    ]
    finished = ["000031.png", "calibration.json", "progress.json", "tmp-1a2b3c4d.png"]
    for name in leftovers + finished:
        (tmp_path / "a").mkdir(exist_ok=True)
        (tmp_path / "a" / name).write_bytes(b"x")
    assert remove_temporaries(tmp_path) == sorted(f"a/{n}" for n in leftovers)
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(finished)
    assert all(TEMPORARY_NAME.fullmatch(n) is None for n in finished)


def test_a_failed_publish_puts_the_previous_dataset_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    final = tmp_path / "ds"
    final.mkdir()
    (final / "manifest.json").write_text("old")
    new = AtomicDirectory(final, overwrite=True)
    (new.path / "manifest.json").write_text("new")
    real = os.replace

    def full_at_publish(src, dst):
        if Path(src) == new.path:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", full_at_publish)
    with pytest.raises(NoSpaceError) as info:
        new.commit()
    assert str(info.value) == f"no space left on device: could not write {final}"
    assert (final / "manifest.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["ds", new.path.name])


def test_what_a_killed_overwrite_set_aside_is_put_back_or_removed(tmp_path: Path) -> None:
    others = [".ds.old-zz", ".dsx.old-1a2b3c4d", "ds.old-1a2b3c4d"]  # not ds's
    for name in [".ds.old-1a2b3c4d", *others]:
        (tmp_path / name).mkdir()
        (tmp_path / name / "manifest.json").write_text(name)
    recover_set_aside(tmp_path / "ds")  # killed between the two renames: ds is missing
    assert (tmp_path / "ds" / "manifest.json").read_text() == ".ds.old-1a2b3c4d"
    (tmp_path / ".ds.old-0badf00d").mkdir()
    recover_set_aside(tmp_path / "ds")  # killed after them: the old one is garbage
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["ds", *others])


def test_a_full_disk_mid_write_names_the_file_and_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "t" / "table.csv"
    monkeypatch.setattr(atomic, "fault_point", _full_disk_at(r"table\.csv$"))
    with pytest.raises(NoSpaceError) as info:
        atomic_write_bytes(target, b"a,b\n1,2\n")
    assert isinstance(info.value, OSError) and info.value.errno == errno.ENOSPC
    assert str(info.value) == f"no space left on device: could not write {target}"
    assert list((tmp_path / "t").iterdir()) == []


def _full_disk_at(pattern: str, what: str = "half-written"):
    """A stand-in for `atomic.fault_point` that fails like a full disk at a matching point."""

    def point(kind: str, path) -> None:
        if kind == what and re.search(pattern, os.fspath(path)):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    return point


def test_generate_refuses_while_another_run_holds_the_lock(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mhbench.cli import main

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY, encoding="utf-8")
    out = tmp_path / "out"
    work = out / ".tiny.generating"
    (work / "dataset").mkdir(parents=True)
    (work / "progress.json").write_text("{}")  # the other run's work: must stay as it is
    lock = out / ".tiny.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["generate", str(scenario), "-o", str(out), "--resume"]) == 2
        assert main(["generate", str(scenario), "-o", str(out), "--overwrite"]) == 2
    finally:
        os.close(fd)
    err = capsys.readouterr().err
    assert err.count(f"error: another mhbench generate is writing {out / 'tiny'}") == 2
    assert f"it holds the lock {lock}" in err and "Traceback" not in err
    assert (work / "progress.json").read_text() == "{}" and (work / "dataset").is_dir()
    assert not (out / "tiny").exists()


def test_a_worker_whose_images_are_elsewhere_fails_its_shard_by_name(tmp_path: Path) -> None:
    """A node that does not share the work folder: its worker succeeds, its images are
    not where the driver reads them (here: a worker that renders nothing and exits 0)."""
    from mhbench.errors import MhbenchError
    from mhbench.generate import GenerateOptions, generate
    from mhbench.scenario import load_scenario

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(TINY, encoding="utf-8")
    blender = tmp_path / "blender"
    blender.write_text("#!/bin/sh\nexit 0\n", encoding="utf-8")
    blender.chmod(0o755)
    with pytest.raises(MhbenchError) as info:
        generate(load_scenario(scenario), tmp_path / "out", GenerateOptions(blender=blender))
    message = str(info.value)
    assert "shard frames-000000: its worker finished but" in message
    assert "(first cam0/000000) are not in" in message and "one shared file system" in message
    assert not (tmp_path / "out" / "tiny").exists()


# --- with Blender ------------------------------------------------------------------------------


def _needs_bpy() -> None:
    pytest.importorskip("bpy")


def _digests(root: Path) -> dict[str, str]:
    """sha256 of every file under ``root``, by relative path (names count too)."""
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() or p.is_symlink()
    }


def _generate(
    scenario: Path, out: Path, *args: str, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """``mhbench generate`` in a process group of its own (a fault kills the whole group)."""
    cmd = [sys.executable, "-m", "mhbench.cli", "generate", str(scenario), "-o", str(out), *args]
    clean = {k: v for k, v in os.environ.items() if k not in (FAULT_AFTER, FAULT_TRACE)}
    return subprocess.run(
        cmd,
        env={**clean, **(env or {})},
        capture_output=True,
        text=True,
        start_new_session=True,
        timeout=300,
    )


@dataclass(frozen=True)
class Reference:
    """A clean run of `TINY`, traced; while it held its lock (stopped with SIGSTOP), three
    more runs into the same folder were started (plain, ``--resume``, ``--overwrite``)."""

    scenario: Path
    path: Path
    digests: dict[str, str]
    points: list[tuple[str, str]]
    """(what, path relative to the output folder) of fault point n at index n - 1"""
    seconds: float
    pages: int
    """4 KiB pages its files take"""
    pid: int
    concurrent: list[tuple[int, str]]
    """exit status and stderr of each run started while it held the lock"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Reference:
    _needs_bpy()
    folder = tmp_path_factory.mktemp("faults")
    scenario, out, trace = folder / "tiny.yaml", folder / "out", folder / "trace.txt"
    scenario.write_text(TINY, encoding="utf-8")
    cmd = [sys.executable, "-m", "mhbench.cli", "generate", str(scenario), "-o", str(out)]
    t0 = time.perf_counter()
    first = subprocess.Popen(
        cmd,
        env={**os.environ, FAULT_TRACE: str(trace)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    lock = out / ".tiny.lock"
    deadline = time.monotonic() + 60
    while first.poll() is None and time.monotonic() < deadline:  # its pid is written once held
        if lock.is_file() and lock.read_text().strip() == str(first.pid):
            break
        time.sleep(0.01)
    concurrent = []
    if first.poll() is None:
        os.kill(first.pid, signal.SIGSTOP)  # it holds the lock, however slow the others start
        try:
            for extra in ([], ["--resume"], ["--overwrite"]):
                second = _generate(scenario, out, *extra)
                concurrent.append((second.returncode, second.stderr))
        finally:
            os.kill(first.pid, signal.SIGCONT)
    _, stderr = first.communicate(timeout=300)
    seconds = time.perf_counter() - t0
    assert first.returncode == 0, stderr
    prefix = f"{out}/"
    points = []
    for n, line in enumerate(trace.read_text(encoding="utf-8").splitlines(), start=1):
        number, what, path = line.split(" ", 2)
        assert int(number) == n
        points.append((what, path.removeprefix(prefix)))
    digests = _digests(out / "tiny")
    pages = sum(-(-p.stat().st_size // 4096) for p in (out / "tiny").rglob("*"))
    return Reference(scenario, out / "tiny", digests, points, seconds, pages, first.pid, concurrent)


KINDS: dict[str, str] = {
    "a frame half-written": r"half-written \.tiny\.generating/dataset/frames/",
    "the publish rename": r"publish(ed)? tiny$",
    "the manifest": r"\S+ \.tiny\.generating/dataset/manifest\.json$",
    "a frame, an instance mask or a plate renamed": (
        r"^(written|renamed) \.tiny\.generating/dataset/(frames|extras/instances|background)/"
    ),
    "a ground-truth table": r"\S+ \.tiny\.generating/dataset/ground_truth/",
    "progress.json or a shard's rows": r"\S+ \.tiny\.generating/(progress\.json|rows/)",
    "the clean-up after the publish": r"cleanup ",
    "a shard's job or the scenario hash": r"\S+ \.tiny\.generating/(jobs/|scenario\.sha256)",
    "any point": r"",
    "any other point": r"",
}
"""The kinds of point the ten trials draw from, one each (the default run: the first two)."""


def seeded_points(points: list[tuple[str, str]], seed: int = SEED) -> list[tuple[str, int]]:
    """Ten (kind, point number) pairs: a point drawn with ``seed`` from each kind of `KINDS`."""
    rng = np.random.default_rng(seed)
    picked = []
    for kind, pattern in KINDS.items():
        matching = [
            n
            for n, (what, path) in enumerate(points, start=1)
            if re.search(pattern, f"{what} {path}") and n not in [m for _, m in picked]
        ]
        assert matching, f"no fault point of kind {kind!r}"
        picked.append((kind, int(rng.choice(matching))))
    return picked


def _kill_then_resume(ref: Reference, out: Path, kill_at: int, resume_kill_at: int | None) -> str:
    """Kill a run at point ``kill_at`` (and its resume at ``resume_kill_at``), resume, compare.

    Returns "" when the dataset is byte-identical to the clean run's and nothing else is
    left in ``out``, else what went wrong."""
    killed = _generate(ref.scenario, out, env={FAULT_AFTER: str(kill_at)})
    if killed.returncode != -signal.SIGKILL:
        return f"not killed at point {kill_at}: exit {killed.returncode} {killed.stderr[-300:]}"
    if resume_kill_at is not None:
        again = _generate(ref.scenario, out, "--resume", env={FAULT_AFTER: str(resume_kill_at)})
        if again.returncode != -signal.SIGKILL:
            return f"the resume was not killed at its point {resume_kill_at}"
    resumed = _generate(ref.scenario, out, "--resume")
    if resumed.returncode != 0:
        return f"--resume exited {resumed.returncode}: {resumed.stderr[-500:]}"
    left = sorted(p.name for p in out.iterdir())
    if left != ["tiny"]:
        return f"left in the output folder: {left}"
    got = _digests(out / "tiny")
    if got != ref.digests:
        differ = sorted(
            k for k in got.keys() | ref.digests.keys() if got.get(k) != ref.digests.get(k)
        )
        return f"{len(differ)} files differ from a clean run: {differ[:5]}"
    return ""


@pytest.mark.e2e
def test_sigkill_at_seeded_points_then_resume_gives_the_same_bytes(
    reference: Reference, tmp_path: Path
) -> None:
    trials = seeded_points(reference.points)[:TRIALS]
    failures, t0 = [], time.perf_counter()
    for i, (kind, n) in enumerate(trials):
        what, path = reference.points[n - 1]
        why = _kill_then_resume(reference, tmp_path / f"trial{i}", n, None)
        print(f"  point {n:4d} of {len(reference.points)} ({kind}: {what} {path}): {why or 'ok'}")
        if why:
            failures.append(f"point {n} ({what} {path}): {why}")
    per_trial = (time.perf_counter() - t0) / len(trials)
    print(
        f"kill then --resume: {len(trials) - len(failures)}/{len(trials)} byte-identical "
        f"(seed {SEED}; {per_trial:.1f} s a trial, a clean run {reference.seconds:.1f} s)"
    )
    assert not failures, "\n".join(failures)


@pytest.mark.e2e
def test_a_kill_during_the_resume_then_resume_again_gives_the_same_bytes(
    reference: Reference, tmp_path: Path
) -> None:
    rng = np.random.default_rng([SEED, 1])
    total = len(reference.points)
    runs = max(1, TRIALS // 3)
    failures = []
    for i in range(runs):
        # Early in the first run, so that the resume has most of the work to do again.
        first, second = int(rng.integers(1, total // 5)), int(rng.integers(1, total // 2))
        why = _kill_then_resume(reference, tmp_path / f"trial{i}", first, second)
        print(f"  killed at point {first}, its resume at point {second}: {why or 'ok'}")
        if why:
            failures.append(why)
    print(f"kill, kill the resume, --resume: {runs - len(failures)}/{runs} byte-identical")
    assert not failures, "\n".join(failures)


@pytest.mark.e2e
@pytest.mark.skipif(TRIALS < 10, reason="with all the kill trials only (scripts/fault-trials)")
def test_a_kill_while_overwriting_loses_no_dataset(reference: Reference, tmp_path: Path) -> None:
    """``--overwrite`` renames the old dataset aside, then the new one in: killed between
    the two, the old one is put back by the next run and ``--resume --overwrite`` ends."""
    out = tmp_path / "out"
    shutil.copytree(reference.path, out / "tiny")
    (out / "tiny" / "ground_truth" / "events.csv").write_text("kind\n")  # an older dataset
    publish = next(n for n, (what, _) in enumerate(reference.points, start=1) if what == "publish")
    killed = _generate(reference.scenario, out, "--overwrite", env={FAULT_AFTER: str(publish + 1)})
    assert killed.returncode == -signal.SIGKILL
    assert not (out / "tiny").exists() and len(list(out.glob(".tiny.old-*"))) == 1
    refused = _generate(reference.scenario, out)
    assert refused.returncode == 2 and "already exists" in refused.stderr
    assert (out / "tiny" / "ground_truth" / "events.csv").read_text() == "kind\n"
    resumed = _generate(reference.scenario, out, "--resume", "--overwrite")
    assert resumed.returncode == 0, resumed.stderr
    assert _digests(out / "tiny") == reference.digests
    assert sorted(p.name for p in out.iterdir()) == ["tiny"]


@pytest.mark.e2e
def test_a_full_disk_at_each_stage_ends_cleanly_and_resume_completes(
    reference: Reference, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """ENOSPC writing a frame (second shard), a table, the manifest, then at the publish: each
    gives exit 2 and one message naming the file, publishes nothing, leaves no temporary."""
    from mhbench.cli import main

    out = tmp_path / "out"
    work = out / ".tiny.generating"
    args = ["generate", str(reference.scenario), "-o", str(out)]
    stages = [
        (r"frames/cam1/000031\.png$", "half-written", work / "dataset/frames/cam1/000031.png"),
        (
            r"ground_truth/visibility\.csv$",
            "half-written",
            work / "dataset/ground_truth/visibility.csv",
        ),
        (r"dataset/manifest\.json$", "half-written", work / "dataset/manifest.json"),
        (r"tiny$", "publish", out / "tiny"),
    ]
    for i, (pattern, what, named) in enumerate(stages):
        monkeypatch.setattr(atomic, "fault_point", _full_disk_at(pattern, what))
        assert main([*args, *(["--resume"] if i else [])]) == 2
        err = capsys.readouterr().err  # after the progress lines
        err = err[err.index("error: ") :]
        assert err.startswith(f"error: no space left on device: could not write {named}\n"), err
        assert f"Nothing was published at {out / 'tiny'}" in err and "--resume" in err
        assert "Traceback" not in err and err.count("error:") == 1
        assert sorted(p.name for p in out.iterdir()) == [".tiny.generating"]
        assert remove_temporaries(work) == []
    monkeypatch.undo()
    assert main([*args, "--resume"]) == 0
    assert "kept 2 of 2 shards" in capsys.readouterr().out
    assert _digests(out / "tiny") == reference.digests
    assert sorted(p.name for p in out.iterdir()) == ["tiny"]


@pytest.mark.e2e
def test_two_runs_at_once_the_second_refuses_and_the_first_completes(
    reference: Reference,
) -> None:
    """The `reference` run, three more started while it ran: each refused, naming the lock;
    the first's dataset verifies (and the kill trials reproduce it byte for byte)."""
    out = reference.path.parent
    assert len(reference.concurrent) == 3, "the first run ended before the others started"
    for returncode, stderr in reference.concurrent:
        assert returncode == 2
        assert stderr.strip() == (
            f"error: another mhbench generate (process {reference.pid}) is writing "
            f"{reference.path}: it holds the lock {out / '.tiny.lock'}. Wait for it to finish, "
            "or stop it and run the same command with --resume."
        )
    assert verify_dataset(reference.path).ok
    assert sorted(p.name for p in out.iterdir()) == ["tiny"]


FULL_DISK = """
set -u
mount -t tmpfs -o size="$SIZE" tmpfs "$DISK" || exit 77
head -c "$FILL" /dev/zero > "$DISK/filler"
"$PYTHON" -m mhbench.cli generate "$SCENARIO" -o "$DISK/out" 2> "$LOGS/full.err"
echo $? > "$LOGS/full.rc"
ls -A "$DISK/out" > "$LOGS/full.ls"
rm "$DISK/filler"
"$PYTHON" -m mhbench.cli generate "$SCENARIO" -o "$DISK/out" --resume 2> "$LOGS/freed.err"
echo $? > "$LOGS/freed.rc"
ls -A "$DISK/out" > "$LOGS/freed.ls"
cd "$DISK/out/tiny" && find . -type f -exec sha256sum {} + > "$LOGS/freed.sha"
"""
"""Run in a mount namespace of its own: a tmpfs of SIZE with FILL bytes taken, a run that
fills it, the filler removed, a resume."""


def _private_mount() -> list[str] | None:
    """``unshare`` arguments that give a private mount namespace here, or None."""
    if shutil.which("unshare") is None:
        return None
    for args in (["unshare", "--mount"], ["unshare", "--mount", "--map-root-user"]):
        if subprocess.run([*args, "true"], capture_output=True).returncode == 0:
            return args
    return None


@pytest.mark.e2e
def test_a_real_full_disk_ends_cleanly_and_resume_completes_once_space_is_freed(
    reference: Reference, tmp_path: Path
) -> None:
    unshare = _private_mount()
    if unshare is None:
        pytest.skip("no private mount namespace here (unshare) for a small tmpfs")
    disk, logs = tmp_path / "disk", tmp_path / "logs"
    disk.mkdir()
    logs.mkdir()
    size = (2 * reference.pages + 64) * 4096  # the dataset twice, the work folder's room
    env = {
        **os.environ,
        "SIZE": str(size),
        "FILL": str(size - reference.pages * 4096 // 2),  # half the dataset fits
        "DISK": str(disk),
        "LOGS": str(logs),
        "PYTHON": sys.executable,
        "SCENARIO": str(reference.scenario),
    }
    ran = subprocess.run([*unshare, "sh", "-c", FULL_DISK], env=env, capture_output=True)
    if ran.returncode == 77:
        pytest.skip(f"cannot mount a tmpfs here: {ran.stderr.decode()[-200:]}")
    err = (logs / "full.err").read_text()
    assert (logs / "full.rc").read_text().strip() == "2", err
    err = err[err.index("error: ") :]
    assert re.match(rf"error: no space left on device: could not write {disk}/out/\S+\n", err), err
    assert f"Nothing was published at {disk / 'out' / 'tiny'}" in err and "--resume" in err
    assert "Traceback" not in err and err.count("error:") == 1
    assert (logs / "full.ls").read_text().split() == [".tiny.generating"]
    assert (logs / "freed.rc").read_text().strip() == "0", (logs / "freed.err").read_text()
    assert (logs / "freed.ls").read_text().split() == ["tiny"]
    got = {
        path.removeprefix("./"): digest
        for digest, path in (
            line.split(None, 1) for line in (logs / "freed.sha").read_text().splitlines()
        )
    }
    assert got == reference.digests
