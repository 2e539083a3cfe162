"""``generate --device gpu`` (issue 17): the device through the job and into the provenance,
out of the scenario's hash, and one clear message, exit 2 and no dataset where Blender finds
no GPU. The render on a GPU itself needs one: this file tests the path without."""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path

import pytest
from tiny_dataset import write_dataset

from mhbench.cli import main
from mhbench.dataset import Dataset
from mhbench.dataset.compare import render_identity
from mhbench.dataset.manifest import Provenance, RenderProvenance
from mhbench.generate import GenerateOptions
from mhbench.generate.cameras import render_camera
from mhbench.generate.job import scene_job, shard_job
from mhbench.generate.pipeline import planned_scenario
from mhbench.generate.provenance import CYCLES_PREFIX, collect_provenance
from mhbench.generate.shards import plan_shards
from mhbench.motion import frame_times, plan_tracks
from mhbench.scenario import builtin_path, load_scenario
from mhbench.scenario.render import Render

BACKENDS = ("OPTIX", "CUDA", "HIP", "ONEAPI", "METAL")

no_gpu_here = pytest.mark.skipif(
    platform.system() == "Darwin", reason="Metal cannot be hidden from Blender by environment"
)


@pytest.fixture
def hidden_gpus(monkeypatch: pytest.MonkeyPatch) -> None:
    """No NVIDIA or AMD device visible to the workers, on a machine that has one too."""
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "")
    monkeypatch.setenv("HIP_VISIBLE_DEVICES", "")
    monkeypatch.setenv("ONEAPI_DEVICE_SELECTOR", "opencl:cpu")


def test_device_is_out_of_the_scenario_unless_it_sets_gpu() -> None:
    assert "device" not in Render().model_dump()
    assert Render(device="gpu").model_dump(mode="json")["device"] == "gpu"
    loaded = load_scenario(builtin_path("smoke"))
    cpu = planned_scenario(loaded, GenerateOptions())
    # --device changes what renders, not the scenario: its hash finds the same dataset
    assert planned_scenario(loaded, GenerateOptions(device="gpu")).content_hash() == (
        cpu.content_hash()
    )
    gpu = cpu.model_copy(update={"render": Render(device="gpu")})
    assert gpu.content_hash() != cpu.content_hash()


def test_the_job_carries_the_device_asked_for(tmp_path: Path) -> None:
    loaded = load_scenario(builtin_path("smoke"))
    s = loaded.scenario
    times = frame_times(s)
    rcs = [render_camera(c) for c in loaded.cameras()]
    tracks = plan_tracks(s, times)
    cpu = scene_job(loaded, s.render, rcs, tracks, times, depth=False)
    gpu = scene_job(loaded, s.render, rcs, tracks, times, depth=False, device="gpu")
    assert cpu["render"]["device"] == "cpu" and gpu["render"]["device"] == "gpu"
    # the keyed scene (what the ground truth is computed from) is the same on both
    assert {k: v for k, v in cpu.items() if k != "render"} == {
        k: v for k, v in gpu.items() if k != "render"
    }
    shard = plan_shards([rc.camera.name for rc in rcs], len(times), [])[0]
    assert shard_job(gpu, shard, tmp_path, None)["render"]["device"] == "gpu"


def test_provenance_names_the_gpu_backend_and_a_cpu_manifest_keeps_its_bytes(
    tmp_path: Path,
) -> None:
    cpu = RenderProvenance(kernel="avx2", bvh="embree", cpu_avx2=True)
    assert "device" not in cpu.model_dump() and "gpus" not in cpu.model_dump()
    line = {"bvh": "embree", "cpu_avx2": True, "kernel": "avx2", "threads": 2}
    gpu_line = {**line, "device": "OPTIX", "gpus": ["NVIDIA H100"]}
    (tmp_path / "a.log").write_text(f"{CYCLES_PREFIX}{json.dumps(gpu_line)}\n")
    p = collect_provenance(tmp_path, Render())
    assert p.renders == (
        RenderProvenance(
            kernel="avx2", bvh="embree", cpu_avx2=True, device="OPTIX", gpus=("NVIDIA H100",)
        ),
    )
    dumped = p.renders[0].model_dump(mode="json")
    assert dumped["device"] == "OPTIX" and dumped["gpus"] == ["NVIDIA H100"]
    assert RenderProvenance.model_validate(dumped) == p.renders[0]
    (tmp_path / "a.log").write_text(f"{CYCLES_PREFIX}{json.dumps(line)}\n")
    assert collect_provenance(tmp_path, Render()).renders == (cpu,)
    # through a dataset's manifest.json (read strictly)
    write_dataset(tmp_path / "gpu", provenance=p)
    raw = json.loads((tmp_path / "gpu" / "manifest.json").read_text())
    assert raw["provenance"]["renders"][0]["gpus"] == ["NVIDIA H100"]
    manifest = Dataset.open(tmp_path / "gpu").manifest
    assert manifest.provenance is not None and manifest.provenance.renders == p.renders
    assert manifest.format_version == "1.3"  # the fields 1.3 added (a CPU dataset: 1.2)


def test_a_gpu_render_is_another_render_identity() -> None:
    from mhbench.dataset.manifest import Manifest

    def manifest(render: RenderProvenance) -> Manifest:
        p = Provenance(
            engine="cycles",
            deterministic=False,
            renders=(render,),
            cpus=2,
            machine="x86_64",
            system="Linux",
            cpu="AMD EPYC",
            python="3.13.0",
            numpy="2.5.5",
        )
        return Manifest.model_construct(mhbench_version="0", blender_version="5.3.0", provenance=p)

    cpu = RenderProvenance(kernel="avx2", bvh="embree", cpu_avx2=True)
    gpu = cpu.model_copy(update={"device": "CUDA", "gpus": ("NVIDIA H100",)})
    assert "device" not in render_identity(manifest(cpu))
    assert render_identity(manifest(gpu))["device"] == "CUDA NVIDIA H100"


@no_gpu_here
def test_gpu_without_one_stops_before_rendering_with_one_message(
    tmp_path: Path, hidden_gpus: None, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["generate", "smoke", "-o", str(tmp_path), "--device", "gpu"]) == 2
    err = capsys.readouterr().err
    assert "--device gpu: Blender" in err and "found no GPU" in err
    assert all(b in err for b in BACKENDS) and "--device cpu" in err
    assert list(tmp_path.iterdir()) == []  # no dataset, no work folder


def test_device_is_cpu_or_gpu(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["generate", "smoke", "-o", str(tmp_path), "--device", "tpu"]) == 2
    assert "--device 'tpu': expected cpu or gpu" in capsys.readouterr().err


@no_gpu_here
def test_the_worker_itself_refuses_a_gpu_job_without_one(tmp_path: Path, hidden_gpus: None) -> None:
    """What a worker does where the host's probe did not run (another node, a hand-run job):
    exit 2 before its first image."""
    loaded = load_scenario(builtin_path("smoke"))
    s = loaded.scenario
    times = frame_times(s)[:1]
    rcs = [render_camera(c) for c in loaded.cameras()][:1]
    scene = scene_job(
        loaded, s.render, rcs, plan_tracks(s, times), times, depth=False, device="gpu"
    )
    shard = plan_shards([rcs[0].camera.name], 1, [])[0]
    job = tmp_path / "job.json"
    job.write_text(json.dumps(shard_job(scene, shard, tmp_path / "raw", 1)), encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "mhbench.blender_scenes.worker", str(job)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "render.device gpu" in proc.stderr and "found no GPU" in proc.stderr
    assert all(b in proc.stderr for b in BACKENDS)
    assert not list((tmp_path / "raw").rglob("*.exr"))


class _Asked(Exception):
    """What the pipeline asked `make_executor` for (the test stops there)."""


@pytest.mark.parametrize(("device", "gpus"), [("gpu", 1), ("cpu", 0)])
def test_each_render_task_asks_for_a_gpu_when_rendering_on_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, device: str, gpus: int
) -> None:
    import mhbench.generate.pipeline as pipeline
    from mhbench.generate.workers import WorkerCommand

    def asked(name: str, workers: int, address: str | None, *, gpus_per_task: int) -> None:
        raise _Asked(name, gpus_per_task)

    monkeypatch.setattr(WorkerCommand, "probe_gpu", lambda self: {"backend": "CUDA"})
    monkeypatch.setattr(pipeline, "make_executor", asked)
    opts = GenerateOptions(executor="ray", device=device)
    with pytest.raises(_Asked) as info:
        pipeline.generate(load_scenario(builtin_path("smoke")), tmp_path / "out", opts)
    assert info.value.args == ("ray", gpus)
