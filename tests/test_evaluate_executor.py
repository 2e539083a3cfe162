"""evaluate_runs through an executor: runs at once on local workers write what one run
after another writes (through Ray on a two-node cluster: tests/test_executor.py, which
uses this file's helpers)."""

from __future__ import annotations

import json
import shutil
import sys
from io import StringIO
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from mhbench.cli import main
from mhbench.errors import UserInputError
from mhbench.evaluate import RunConfig, RunOutcome, evaluate_runs
from mhbench.executor import LocalExecutor

TIMINGS = ("step_seconds", "module_seconds", "frames_per_second", "real_time_factor")
"""What differs between two runs of the same tracker on the same data: its clock."""


def run_folders(root: Path) -> dict[str, Any]:
    """Every file under ``root`` by path: bytes, with the clock's fields taken out of
    run.json and summary.csv (the only fields two identical runs differ in)."""
    out: dict[str, Any] = {}
    for p in sorted(root.rglob("*")):
        if not p.is_file() or "report" in p.relative_to(root).parts:
            continue
        key = p.relative_to(root).as_posix()
        if p.name == "run.json":
            facts = json.loads(p.read_text(encoding="utf-8"))
            out[key] = {k: v for k, v in facts.items() if k not in TIMINGS}
        elif p.name == "summary.csv":
            table = pd.read_csv(StringIO(p.read_text(encoding="utf-8")))
            out[key] = table.drop(columns=["fps", "real_time_factor"], errors="ignore").to_csv()
        else:
            out[key] = p.read_bytes()
    return out


def with_copies(dataset: Path, folder: Path) -> list[Path]:
    """``dataset``, a copy of it in ``folder/b`` and ``folder/missing``, which is none (its
    run fails)."""
    shutil.copytree(dataset, folder / "b")
    return [dataset, folder / "b", folder / "missing"]


@pytest.fixture
def datasets(dataset: Path, tmp_path: Path) -> list[Path]:
    """The tiny dataset, a copy and a folder that is none (`with_copies`)."""
    return with_copies(dataset, tmp_path)


CONFIGS = {  # a tracker in the driver's (or Ray worker's) process, and in a child process
    "in-process": RunConfig(tracker="oracle", protocol="oracle", timeout_s=0),
    "child": RunConfig(tracker="oracle", params={"noise_m": 0.05}, protocol="oracle"),
}


@pytest.mark.parametrize("config", list(CONFIGS.values()), ids=list(CONFIGS))
def test_parallel_local_runs_write_what_one_at_a_time_writes(
    datasets: list[Path], tmp_path: Path, config: RunConfig
) -> None:
    alone = evaluate_runs(datasets, tmp_path / "alone", config, report=False)
    seen: list[RunOutcome] = []
    two = evaluate_runs(
        iter(datasets), tmp_path / "two", config, executor=LocalExecutor(2), on_run=seen.append
    )
    assert [o.name for o in two.outcomes] == ["ds", "b", "missing"]  # dataset order
    assert sorted(o.name for o in seen) == ["b", "ds", "missing"]  # as they finish
    assert [o.status for o in two.outcomes] == ["ok", "ok", "failed"]
    assert two.combined == alone.combined and two.seconds > 0
    assert run_folders(tmp_path / "two") == run_folders(tmp_path / "alone")
    assert two.report is not None and two.report.is_file()


def test_a_bad_output_folder_is_refused_before_its_run(dataset: Path, tmp_path: Path) -> None:
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "ds").write_text("a file, not a folder")
    config = CONFIGS["in-process"]
    with pytest.raises(UserInputError, match="ds"):
        evaluate_runs([dataset], tmp_path / "res", config, executor=LocalExecutor(2))


def test_the_cli_runs_datasets_at_once_and_names_a_bad_executor(
    datasets: list[Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["eval", *map(str, datasets[:2]), "--tracker", "oracle", "--no-report"]
    assert main([*args, "-o", str(tmp_path / "one")]) == 0
    assert main([*args, "--workers", "2", "-o", str(tmp_path / "two")]) == 0
    assert run_folders(tmp_path / "two") == run_folders(tmp_path / "one")
    capsys.readouterr()
    assert main([*args, "--executor", "slurm", "-o", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "--executor 'slurm': expected one of local, ray" in err and "Traceback" not in err
    assert not (tmp_path / "bad").exists()


def one_person_command(folder: Path) -> str:
    """A --tracker-cmd predicting one person standing at the origin."""
    script = folder / "one_person.py"
    script.write_text(
        "import sys\n"
        "from pathlib import Path\n"
        "rows = [f'{f},1,0.0,0.0,0.9' for f in range(3)]\n"
        "Path(sys.argv[2]).write_text('frame,target_id,x,y,z\\n' + '\\n'.join(rows) + '\\n')\n",
        encoding="utf-8",
    )
    return f"{sys.executable} {script} {{dataset}} {{output}}"
