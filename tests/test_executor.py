"""The executor interface (`mhbench.executor`): the local one, picking one by name, and
generation through Ray (`mhbench.ray_executor`) where Ray is installed, on a cluster of
this machine (`ray_cluster`: a head and a second node, one CPU each, for the module).

Evaluation through Ray writes the run folders a local evaluation writes (the tracker in
the Ray worker, in a child process, or a command; through the CLI too); tasks no node
could take are refused; a suite renders and runs on Ray what it does locally. Every Ray run of the two-shard scenario equals a local run byte for byte: plain; with the
long shard's Blender worker and then the Ray worker of its retry SIGKILLed; with the
driver SIGKILLed and the same command run again with ``--resume``; with the second node's
raylet SIGKILLed. A crashing Blender is retried, then reported with every try's log."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from ray_cluster import RayCluster, command_line, processes_naming, ray_cluster
from test_evaluate_executor import CONFIGS, one_person_command, run_folders, with_copies

from mhbench.cli import main
from mhbench.dataset import verify_dataset
from mhbench.errors import MhbenchError, UserInputError
from mhbench.evaluate import RunConfig, evaluate_runs
from mhbench.executor import LocalExecutor, make_executor
from mhbench.generate import GenerateOptions, generate
from mhbench.generate.workers import PROGRESS_PREFIX
from mhbench.scenario import load_scenario


def _square(n: int, report) -> int:
    if n == 3:
        raise ValueError("three")
    report("half", n)
    return n * n


def test_local_map_gives_every_task_its_value_or_error_and_streams_reports() -> None:
    seen: list[tuple[int, str, int]] = []
    lock = threading.Lock()

    def on_progress(task: int, what: str, n: int) -> None:
        with lock:
            seen.append((task, what, n))

    done = list(LocalExecutor(workers=2).map(_square, [1, 2, 3, 4], on_progress))
    values = {f.task: f.value for f in done if f.error is None}
    errors = {f.task: str(f.error) for f in done if f.error is not None}
    assert values == {1: 1, 2: 4, 4: 16}
    assert errors == {3: "three"}
    assert sorted(seen) == [(1, "half", 1), (2, "half", 2), (4, "half", 4)]


def test_local_splits_the_cores_only_between_several_workers() -> None:
    assert LocalExecutor(1).cpus_per_task is None  # Blender's own default: every core
    assert (LocalExecutor(2).cpus_per_task or 0) >= 1


def test_executors_are_picked_by_name_with_one_clear_message() -> None:
    assert make_executor("local", workers=3).name == "local"
    with pytest.raises(UserInputError, match="expected one of local, ray"):
        make_executor("slurm")
    with pytest.raises(UserInputError, match="--address is for --executor ray"):
        make_executor("local", address="10.0.0.1:6379")


TINY = """extends: smoke
name: {name}
duration_s: {seconds}
cameras:
  - name: cam0
    resolution: [40, 30]
    intrinsics: {{type: pinhole, fx: 26.3, fy: 26.2, cx: 20.1, cy: 14.8}}
    extrinsics: {{type: look_at, position: [-2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}}
  - name: cam1
    resolution: [40, 30]
    intrinsics: {{type: pinhole, fx: 25.7, fy: 26.9, cx: 19.4, cy: 15.3}}
    extrinsics: {{type: look_at, position: [2.8, -2.8, 2.6], look_at: [0.0, 0.0, 0.9]}}
render: {{engine: workbench}}
"""
"""Smoke's scene seen by two 40x30 cameras, rendered by Workbench, at 15 fps."""


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``two``: 33 frames, two shards, the first (30 frames and the empty-scene plates)
    taking several times as long as the second (3 frames); ``one``: 6 frames, one shard."""
    folder = tmp_path_factory.mktemp("scenarios")
    paths = {}
    for name, seconds in (("two", 2.2), ("one", 0.4)):
        paths[name] = folder / f"{name}.yaml"
        paths[name].write_text(TINY.format(name=name, seconds=seconds), encoding="utf-8")
    return paths


@pytest.fixture(scope="module")
def reference(scenarios: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``two`` rendered by two local worker processes: what every Ray run must equal."""
    out = tmp_path_factory.mktemp("local")
    result = generate(load_scenario(scenarios["two"]), out, GenerateOptions(workers=2))
    assert result.complete and result.shards_total == 2
    return result.path


class _RemoteLocal(LocalExecutor):
    """Local worker threads that say they are remote: each shard's task then converts it
    (`render_and_convert`), as on a cluster, and the driver only records it."""

    remote = True


def test_tasks_of_a_remote_executor_convert_their_shards_into_the_same_bytes(
    scenarios: dict[str, Path], reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mhbench.generate.pipeline as pipeline

    converted: list[str] = []
    convert = pipeline.render_and_convert

    def counted(task: Any, report: Any) -> Any:
        done = convert(task, report)
        converted.append(task.shard.id)
        return done

    monkeypatch.setattr(pipeline, "render_and_convert", counted)
    monkeypatch.setattr(pipeline, "make_executor", lambda *a, **kw: _RemoteLocal(2))
    result = generate(load_scenario(scenarios["two"]), tmp_path, GenerateOptions(workers=2))
    assert sorted(converted) == ["frames-000000", "frames-000030"]
    assert result.host_timings["write_image_s"] > 0  # the tasks' conversion, summed by the driver
    _assert_same_dataset(result.path, reference)


def test_a_task_that_converts_into_another_folder_fails_its_shard_by_name(
    scenarios: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A node that does not share the driver's staging folder: its task's PNGs land in a
    folder of its own, and the driver says so instead of failing on a missing file."""
    import dataclasses

    import mhbench.generate.pipeline as pipeline

    convert = pipeline.render_and_convert
    elsewhere = tmp_path / "elsewhere"

    def on_its_own_disk(task: Any, report: Any) -> Any:
        return convert(dataclasses.replace(task, staging=elsewhere), report)

    monkeypatch.setattr(pipeline, "render_and_convert", on_its_own_disk)
    monkeypatch.setattr(pipeline, "make_executor", lambda *a, **kw: _RemoteLocal(2))
    with pytest.raises(MhbenchError) as info:
        generate(load_scenario(scenarios["one"]), tmp_path / "out", GenerateOptions(workers=2))
    message = str(info.value)
    assert "shard frames-000000: its task converted it but" in message
    assert "one shared file system" in message and (elsewhere / "frames").is_dir()
    assert not (tmp_path / "out" / "one").exists()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RayCluster]:
    """A head and a second node, one CPU each, for this module (joined by this process)."""
    with ray_cluster(tmp_path_factory.mktemp("ray")) as running:
        yield running


def _manifest_files(dataset: Path) -> dict[str, str]:
    return json.loads((dataset / "manifest.json").read_text(encoding="utf-8"))["files"]


def _bytes(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _assert_same_dataset(dataset: Path, reference: Path) -> None:
    assert _manifest_files(dataset) == _manifest_files(reference)
    assert _bytes(dataset) == _bytes(reference)


def test_generate_through_ray_equals_the_local_run(
    cluster: RayCluster, scenarios: dict[str, Path], reference: Path, tmp_path: Path
) -> None:
    opts = GenerateOptions(executor="ray", address=cluster.address)
    through = generate(load_scenario(scenarios["two"]), tmp_path, opts)  # 2 shards, 2 nodes
    assert through.complete and through.shards_total == 2
    _assert_same_dataset(through.path, reference)
    assert not (tmp_path / ".two.generating").exists()


def _stand_in_blender(folder: Path, crashes: int = 0, held: str | None = None) -> Path:
    """A stand-in Blender executable that crashes its first ``crashes`` runs (counted in
    ``folder/runs``), holds the worker of shard ``held`` until the file ``folder/gate``
    exists, then runs the real worker script as ``blender --python`` would."""
    blender = folder / "blender"
    blender.write_text(
        "#!/bin/sh\n"
        f'echo run >> "{folder}/runs"\n'
        f'if [ "$(wc -l < "{folder}/runs")" -le {crashes} ]; then\n'
        '  echo "simulated crash" >&2; exit 3\n'
        "fi\n"
        "for last; do :; done\n"
        f'case "$last" in */{held}.json)\n'
        f'  while [ ! -e "{folder}/gate" ]; do sleep 0.02; done;;\n'
        "esac\n"
        'while [ "$1" != "--python" ]; do shift; done\n'
        f'exec {sys.executable} "$2" -- "$last"\n',
        encoding="utf-8",
    )
    blender.chmod(0o755)
    return blender


def test_a_crashing_render_is_retried_then_reported_with_every_log(
    cluster: RayCluster, scenarios: dict[str, Path], tmp_path: Path
) -> None:
    loaded = load_scenario(scenarios["one"])
    twice = tmp_path / "twice"
    twice.mkdir()
    opts = GenerateOptions(executor="ray", blender=_stand_in_blender(twice, crashes=2))
    result = generate(loaded, twice / "out", opts)  # max_retries 2: the third try renders
    assert result.complete and verify_dataset(result.path).ok
    assert len((twice / "runs").read_text().splitlines()) == 3

    always = tmp_path / "always"
    always.mkdir()
    opts = GenerateOptions(executor="ray", blender=_stand_in_blender(always, crashes=99))
    with pytest.raises(MhbenchError) as info:
        generate(loaded, always / "out", opts)
    logs = always / "out" / ".one.generating" / "logs"
    assert "frames-000000: exit status 3" in str(info.value)
    assert f"Blender log {logs / 'frames-000000.log'}" in str(info.value)
    assert len((always / "runs").read_text().splitlines()) == 3
    kept = sorted(p.name for p in logs.iterdir())
    assert kept == [f"frames-000000.log{n}" for n in ("", ".1", ".2", ".3")]
    assert all("simulated crash" in (logs / name).read_text() for name in kept)


WAIT_S = 120.0
"""How long a test waits for a render to reach the point where it interrupts it."""


def _wait_for[T](what: str, found: Callable[[], T | None]) -> T:
    """The first value of ``found()`` that is not None or False, polled every 20 ms."""
    deadline = time.monotonic() + WAIT_S
    while not (value := found()):
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting ({WAIT_S:.0f} s) for {what}")
        time.sleep(0.02)
    return value


def _rendering(log: Path) -> bool:
    """Whether the worker writing ``log`` has reported an image (it is mid-render)."""
    with contextlib.suppress(OSError):
        return PROGRESS_PREFIX in log.read_text(encoding="utf-8", errors="replace")
    return False


def _blender_of(job: Path, other_than: list[int]) -> int | None:
    """The live Blender worker rendering ``job`` (the job file is its last argument)."""
    pids = [p for p in processes_naming(str(job)) if p not in other_than]
    return pids[0] if len(pids) == 1 else None


def _in_background[R](fn: Callable[[], R]) -> Callable[[], R]:
    """Start ``fn`` in a thread; the returned callable joins it and returns or raises."""
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:
            box["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()

    def join() -> R:
        thread.join(timeout=600)
        assert not thread.is_alive(), "the run did not finish"
        if "error" in box:
            raise box["error"]
        return box["value"]

    return join


def test_killed_workers_are_retried_and_give_the_same_bytes(
    cluster: RayCluster, scenarios: dict[str, Path], reference: Path, tmp_path: Path
) -> None:
    """The long shard's first Blender worker is killed mid-render (a crash, to Ray), then
    the Ray worker running its second try (a dead worker); the third try renders it, while
    the short shard renders on the other node. Each killed try's log is kept."""
    opts = GenerateOptions(executor="ray", address=cluster.address)
    finish = _in_background(lambda: generate(load_scenario(scenarios["two"]), tmp_path, opts))
    work = tmp_path / ".two.generating"
    job, log = work / "jobs" / "frames-000000.json", work / "logs" / "frames-000000.log"
    kept = [log.with_name(f"{log.name}.{n}") for n in (1, 2)]

    def next_try(previous: list[int]) -> int | None:
        """The Blender worker of the try after ``previous``, once it writes its own log."""
        if not kept[len(previous) - 1].is_file():
            return None
        if log.stat().st_mtime_ns <= kept[len(previous) - 1].stat().st_mtime_ns:
            return None
        return _rendering(log) and _blender_of(job, other_than=previous)

    tries = [_wait_for("the first try", lambda: _rendering(log) and _blender_of(job, []))]
    seen = [log.read_text(encoding="utf-8")]
    os.kill(tries[0], signal.SIGKILL)  # the try fails: WorkerFailed, exit status -9
    tries.append(_wait_for("the second try", lambda: next_try(tries)))
    seen.append(log.read_text(encoding="utf-8"))
    ray_worker = _parent(tries[1])
    assert command_line(ray_worker).startswith("ray::"), command_line(ray_worker)
    os.kill(ray_worker, signal.SIGKILL)  # the raylet kills its process group: Blender too
    tries.append(_wait_for("the third try", lambda: next_try(tries)))
    logs = [copy.read_text(encoding="utf-8") for copy in kept]  # before the run removes them

    result = finish()
    assert result.complete and result.shards_total == 2
    _assert_same_dataset(result.path, reference)
    for before, after in zip(seen, logs, strict=True):  # a kept log: what its try wrote
        assert after.startswith(before) and 0 < after.count(PROGRESS_PREFIX) < 30 * 2 + 2
    assert not processes_naming(str(work)), "a Blender worker of the run is left"


def _parent(pid: int) -> int:
    stat = Path(f"/proc/{pid}/stat").read_text()
    return int(stat[stat.rindex(")") + 2 :].split()[1])


def _done_shards(work: Path) -> list[str]:
    with contextlib.suppress(OSError, ValueError):
        return sorted(json.loads((work / "progress.json").read_text(encoding="utf-8"))["done"])
    return []


def test_resume_after_the_driver_is_killed_renders_only_what_was_left(
    cluster: RayCluster, scenarios: dict[str, Path], reference: Path, tmp_path: Path
) -> None:
    """``mhbench generate --executor ray`` SIGKILLed once the short shard is done, the long
    one's worker held back from rendering meanwhile: Ray ends the job's tasks with their
    driver, the held worker too, and ``--resume`` renders only the long shard."""
    blender = _stand_in_blender(tmp_path, held="frames-000000")
    cmd = [sys.executable, "-m", "mhbench.cli", "generate", str(scenarios["two"])]
    cmd += ["-o", str(tmp_path / "out"), "--executor", "ray", "--address", cluster.address]
    cmd += ["--blender", str(blender)]
    work = tmp_path / "out" / ".two.generating"
    held = str(work / "jobs" / "frames-000000.json")
    with (tmp_path / "driver.out").open("wb") as out:
        driver = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_for(
            "the short shard done, the long one held",
            lambda: (
                (_done_shards(work) == ["frames-000030"] and processes_naming(held))
                or driver.poll() is not None
            ),
        )
        assert driver.poll() is None, (tmp_path / "driver.out").read_text()
    finally:
        os.killpg(driver.pid, signal.SIGKILL)
        driver.wait()
    _wait_for("the killed driver's tasks to end", lambda: not processes_naming(str(work)))
    assert not (tmp_path / "out" / "two").exists()

    (tmp_path / "gate").touch()
    resumed = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, check=True)
    assert "kept 1 of 2 shards" in resumed.stdout, resumed.stdout
    _assert_same_dataset(tmp_path / "out" / "two", reference)
    assert not work.exists()


# --- evaluation through Ray (before the dead node: it needs both) --------------------------


@pytest.mark.parametrize("config", list(CONFIGS.values()), ids=list(CONFIGS))
def test_runs_through_ray_write_what_local_runs_write(
    cluster: RayCluster,
    dataset: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    config: RunConfig,
) -> None:
    """Each run a Ray task on either node, its folder back through the object store; the
    datasets named relative to the driver's folder, as a user types them."""
    monkeypatch.chdir(tmp_path)
    names = [p.relative_to(tmp_path) for p in with_copies(dataset, tmp_path)]
    local = evaluate_runs(names, Path("local"), config, report=False)
    runner = make_executor("ray", address=cluster.address)
    through = evaluate_runs(names, Path("ray"), config, executor=runner, report=False)
    assert [o.name for o in through.outcomes] == ["ds", "b", "missing"]
    assert [o.dataset for o in through.outcomes] == names
    assert [o.status for o in through.outcomes] == ["ok", "ok", "failed"]
    assert through.combined == local.combined
    assert run_folders(tmp_path / "ray") == run_folders(tmp_path / "local")
    assert json.loads((tmp_path / "ray" / "b" / "run.json").read_text())["dataset"] == "b"


def test_the_cli_evaluates_a_tracker_command_through_ray(
    cluster: RayCluster, dataset: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cmd = ["eval", str(dataset), "--tracker-cmd", one_person_command(tmp_path), "--no-report"]
    assert main([*cmd, "-o", str(tmp_path / "local")]) == 0
    assert (
        main([*cmd, "--executor", "ray", "--address", cluster.address, "-o", str(tmp_path / "ray")])
        == 0
    )
    assert run_folders(tmp_path / "ray") == run_folders(tmp_path / "local")
    assert capsys.readouterr().out.count("ds [tracker-cmd, initial]: MOTA") == 2


def test_a_suite_through_ray_renders_and_runs_what_a_local_suite_does(
    cluster: RayCluster, tmp_path: Path
) -> None:
    from mhbench.suite import Suite, SuiteScenario, run_suite

    suite = Suite("tiny", "for tests", (SuiteScenario("smoke", builtin="smoke"),))
    kw: dict[str, Any] = {"tracker": "oracle", "protocol": "oracle", "quick": True}
    local = run_suite(suite, tmp_path / "local", echo=lambda line: None, **kw)
    lines: list[str] = []
    ray = run_suite(
        suite, tmp_path / "ray", executor="ray", address=cluster.address, echo=lines.append, **kw
    )
    assert not ray.failed
    headline = ("MOTA", "IDF1", "HOTA")
    assert [ray.means()[m]["mean"] for m in headline] == [
        local.means()[m]["mean"] for m in headline
    ]
    assert lines[1].startswith("  smoke: MOTA 1.000")
    dataset = Path("datasets") / "quick" / "smoke"
    _assert_same_dataset(tmp_path / "ray" / dataset, tmp_path / "local" / dataset)
    runs = Path("runs") / "oracle" / "smoke"
    got = run_folders(tmp_path / "ray" / runs)  # naming its dataset under ray/, not local/
    got["results.json"] = got["results.json"].replace(b"/ray/datasets/", b"/local/datasets/")
    got["run.json"]["dataset"] = got["run.json"]["dataset"].replace("/ray/", "/local/")
    assert got == run_folders(tmp_path / "local" / runs)


def test_ray_refuses_tasks_no_node_could_take(cluster: RayCluster) -> None:
    from mhbench.ray_executor import RayExecutor

    assert make_executor("ray").task_options()["num_gpus"] == 0
    with pytest.raises(UserInputError, match=r"needs 1 GPU\(s\) but the Ray cluster .* has 0"):
        make_executor("ray", gpus_per_task=1)  # a CPU-only cluster: it would wait for ever
    with pytest.raises(UserInputError, match=r"needs 3 CPU\(s\)"):
        RayExecutor(cpus_per_task=3)  # two nodes of one CPU


def test_a_shard_of_a_dead_node_is_rendered_on_the_other(
    cluster: RayCluster, scenarios: dict[str, Path], reference: Path, tmp_path: Path
) -> None:
    """The second node's raylet is SIGKILLed while that node renders a shard: Ray runs the
    shard again on the head, which keeps the dead try's log. Last in this module: the
    cluster has one node afterwards."""
    opts = GenerateOptions(executor="ray", address=cluster.address)
    finish = _in_background(lambda: generate(load_scenario(scenarios["two"]), tmp_path, opts))
    work = tmp_path / ".two.generating"
    dead = _wait_for(
        "a Blender worker on the second node",
        lambda: set(processes_naming(str(work / "jobs"))) & set(cluster.processes(1)),
    )
    (job,) = {Path(command_line(pid).split()[-1]) for pid in dead}
    os.kill(cluster.raylet(1), signal.SIGKILL)  # the node's ray start then kills the rest
    _wait_for("the try on the head", lambda: _blender_of(job, list(dead)))
    assert (work / "logs" / f"{job.stem}.log.1").is_file()

    result = finish()
    assert result.complete and result.shards_total == 2
    _assert_same_dataset(result.path, reference)
    assert not processes_naming(str(work)), "a Blender worker of the run is left"
