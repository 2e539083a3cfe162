"""The command line: thin commands, one readable message and exit 2 on bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from tiny_dataset import write_dataset

from mhbench.cli import main


def test_verify_good_dataset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_dataset(tmp_path / "ds")
    assert main(["verify", str(tmp_path / "ds")]) == 0
    assert capsys.readouterr().out.strip() == f"ok: {tmp_path / 'ds'}"


def test_verify_reports_every_problem_in_one_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "ds"
    write_dataset(root)
    frame = root / "frames" / "cam0" / "000002.png"
    data = bytearray(frame.read_bytes())
    data[len(data) // 2] ^= 0x55
    frame.write_bytes(bytes(data))
    (root / "ground_truth" / "visibility.csv").unlink()
    traj = root / "ground_truth" / "trajectories.csv"
    traj.write_text(traj.read_text().replace("foot_x", "foot_u", 1))

    assert main(["verify", str(root)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {root}: ")
    assert "frames/cam0/000002.png: " in err and "sha256" in err
    assert "ground_truth/visibility.csv: required table visibility is missing" in err
    assert "ground_truth/trajectories.csv: " in err and "missing column 'foot_x'" in err
    assert "unexpected column 'foot_u'" in err
    assert "Traceback" not in err


def test_verify_not_a_dataset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["verify", str(tmp_path)]) == 2
    assert "manifest.json" in capsys.readouterr().err


def test_version_and_help() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "mhbench.cli", "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.startswith("mhbench ")
    out = subprocess.run(
        [sys.executable, "-m", "mhbench.cli", "--help"], capture_output=True, text=True, check=True
    )
    for command in ("validate", "schema", "scenarios", "verify"):
        assert command in out.stdout


def test_help_imports_nothing_heavy() -> None:
    code = (
        "import sys; from mhbench.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = ('bpy', 'cv2', 'pandas', 'pydantic', 'sklearn', 'matplotlib', 'numpy')\n"
        "print(sorted(m for m in heavy if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_unknown_command_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bogus"]) == 2
    assert "No such command 'bogus'" in capsys.readouterr().err


def test_score_records_a_declared_protocol(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    import pandas as pd

    write_dataset(tmp_path / "ds")
    traj = pd.read_csv(tmp_path / "ds" / "ground_truth" / "trajectories.csv")
    pred = tmp_path / "made-elsewhere.csv"
    traj[["frame", "target_id", "x", "y", "z"]].to_csv(pred, index=False)
    args = ["score", str(pred), "--dataset", str(tmp_path / "ds"), "-o", str(tmp_path / "r")]
    assert main([*args, "--protocol", "initial", "--suite", "test"]) == 0
    results = json.loads((tmp_path / "r" / "results.json").read_text())
    assert (results["protocol"], results["suite"]) == ("declared: initial", "test")
    row = pd.read_csv(tmp_path / "r" / "summary.csv").iloc[0]
    assert (row["protocol"], row["suite"]) == ("declared: initial", "test")
    assert main([*args]) == 0  # nothing declared: nothing recorded
    assert json.loads((tmp_path / "r" / "results.json").read_text())["protocol"] is None
    capsys.readouterr()
    assert main([*args, "--protocol", "whatever"]) == 2
    assert "unknown protocol 'whatever'" in capsys.readouterr().err
