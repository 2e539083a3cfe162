"""Broken scenario files: each gives a one-paragraph message with file:line:col, field and expectation."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mhbench.cli import main
from mhbench.errors import UserInputError
from mhbench.scenario import ScenarioError, load_scenarios

BROKEN = Path(__file__).parent / "scenarios" / "broken"

# file -> (line:col, field path or None, fragments the message must contain)
EXPECTED: dict[str, tuple[str, str | None, tuple[str, ...]]] = {
    "bad_yaml_syntax": ("6:15", None, ("not valid YAML", "line 5, column 17")),
    "wrong_type": ("3:1", "fps", ("expected a number, got 'fast'",)),
    "unknown_key": (
        "5:5",
        "cameras[0].resolutoin",
        ("unknown field 'resolutoin'", "did you mean 'resolution'?", "Valid fields here"),
    ),
    "camera_outside_room": (
        "6:5",
        "cameras[0].extrinsics",
        ("camera centre (-4, -2.8, 2.6) is outside the room", "x in [-3, 3]"),
    ),
    "negative_fps": ("3:1", "fps", ("expected a value greater than 0", "got -15")),
    "duplicate_ids": ("6:5", "humans[1].id", ("duplicate human id 1", "humans[0]")),
    "waypoint_outside_room": (
        "9:12",
        "humans[0].motion.waypoints[1].position",
        ("(3.5, 0) is outside the room",),
    ),
    "same_as_missing": (
        "7:18",
        "humans[1].appearance.same_as",
        ("same_as = 7 refers to no human", "1, 2"),
    ),
    "texture_escape": ("4:26", "room.floor.path", ("leaves the scenario's folder",)),
    "texture_absolute": ("5:18", "humans[0].appearance.texture", ("not an absolute path",)),
    "principal_point_outside": (
        "6:51",
        "cameras[0].intrinsics.cx",
        ("cx = 700 px is outside the image", "<= 639.5"),
    ),
    "time_after_duration": (
        "10:30",
        "humans[0].motion.waypoints[1].time_s",
        ("time_s = 30 s is after the end", "duration_s = 10 s"),
    ),
    "too_fast": (
        "9:30",
        "humans[0].motion.waypoints[1].time_s",
        ("needs 4.00 m/s", "max_speed_mps = 2.5 m/s"),
    ),
    "speed_implausible": ("5:28", "humans[0].motion.speed_mps", ("6 m/s is not plausible",)),
    "unknown_light_type": ("4:5", "lights[0]", ("unknown type 'laser'", "'point', 'spot'")),
    "unknown_motion_type": ("5:5", "humans[0].motion", ("did you mean 'wander'?",)),
    "missing_required": ("1:1", "duration_s", ("required field is missing", "seconds")),
    "duplicate_yaml_key": ("4:1", None, ("duplicate key 'seed'", "line 3")),
    "bad_distortion_length": (
        "6:5",
        "cameras[0].distortion",
        ("expected 0, 4, 5, 8, 12 or 14 distortion coefficients, got 3",),
    ),
    "follow_self": ("5:28", "humans[0].motion.target", ("refers to the human itself",)),
    "bad_color": ("5:18", "humans[0].appearance.upper", ("'#rrggbb'",)),
    "tracking_area_crossed": (
        "4:31",
        "tracking_area.polygon[2]",
        ("edge 0-1 crosses edge 2-3", "simple polygon"),
    ),
    "look_at_itself": ("6:5", "cameras[0].extrinsics", ("same point",)),
    "exit_before_enter": ("5:5", "humans[0].motion", ("exit_at_s (2.0) must be after enter_at_s",)),
    "calibration_missing": (
        "4:5",
        "cameras[0].from_file",
        ("'calib/cam9.yml' not found", "OpenCV YAML/XML"),
    ),
    "sweep_too_many_humans": ("7:17", "sweep.n_humans[1]", ("4 humans asked for", "defines 1")),
    "not_a_mapping": ("1:1", None, ("must be a mapping of scenario fields",)),
}


def test_every_broken_file_has_an_expectation() -> None:
    on_disk = {p.stem for p in BROKEN.glob("*.yaml")}
    assert on_disk == set(EXPECTED)
    assert len(on_disk) >= 20


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_broken_file_message(name: str) -> None:
    where, field, fragments = EXPECTED[name]
    path = BROKEN / f"{name}.yaml"
    with pytest.raises(UserInputError) as info:
        load_scenarios(path)
    message = str(info.value)
    paragraph = next(p for p in message.split("\n\n") if f"{path}:{where}:" in p)
    if field is not None:
        assert paragraph.startswith(f"{path}:{where}: {field}: ")
    for fragment in fragments:
        assert fragment in paragraph
    assert "\n" not in paragraph  # one paragraph
    assert "Traceback" not in message


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_validate_command_exits_2(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["validate", str(BROKEN / f"{name}.yaml")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("error: ")
    assert f"{name}.yaml:{EXPECTED[name][0]}:" in err


def test_all_problems_are_reported_at_once(tmp_path: Path) -> None:
    path = tmp_path / "many.yaml"
    path.write_text(
        "extends: paper-lab\n"
        "name: many\n"
        "fps: 0\n"
        "humans:\n"
        "  - id: 1\n"
        "    motion: {type: stand, position: [9, 0]}\n"
        "  - id: 1\n"
        "    motion: {type: stand, position: [0, 0], enter_at_s: 99}\n",
        encoding="utf-8",
    )
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    # fps fails model validation, so cross-field rules wait for a valid model.
    assert [p.split(": ")[1] for p in info.value.problems] == ["fps"]
    path.write_text(path.read_text().replace("fps: 0", "fps: 15"), encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenarios(path)
    fields = [p.split(": ")[1] for p in info.value.problems]
    assert fields == [
        "humans[1].id",
        "humans[1].motion.enter_at_s",
        "humans[0].motion.position",
    ]
    assert str(info.value).startswith(f"{path}: 3 problems in this scenario:")


def test_console_script_prints_no_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mhbench.cli", "validate", str(BROKEN / "wrong_type.yaml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "wrong_type.yaml:3:1: fps: expected a number" in proc.stderr


def test_missing_file_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "no/such/file.yaml"]) == 2
    assert "no/such/file.yaml: no such scenario file." in capsys.readouterr().err


def test_unknown_builtin_suggests_a_name(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scenarios", "show", "smok"]) == 2
    assert "Did you mean 'smoke'?" in capsys.readouterr().err


def test_a_lens_that_folds_back_inside_the_image_is_refused() -> None:
    from pathlib import Path

    from mhbench.scenario import ScenarioError, builtin_path, load_scenario

    text = builtin_path("smoke").read_text(encoding="utf-8")
    lens = "    distortion: [{}]\n    extrinsics: {{type: look_at, position: [-2.8"
    base = "    extrinsics: {type: look_at, position: [-2.8"
    assert text.count(base) == 1
    folds = text.replace(base, lens.format("-0.2303, 0.0149, 0.0009, 0.00049"))
    with pytest.raises(ScenarioError, match=r"cameras\[0\]\.distortion: the lens folds back"):
        load_scenario(Path("smoke.yaml"), text=folds)
    barrel = text.replace(base, lens.format("-0.1, 0.02, 0.0, 0.0"))  # a real lens: accepted
    assert load_scenario(Path("smoke.yaml"), text=barrel).scenario.cameras[0].distortion[0] == -0.1


def test_a_same_as_cycle_is_refused_at_validation() -> None:
    # generate used to loop forever on it, without output
    from pathlib import Path

    from mhbench.scenario import ScenarioError, load_scenario

    text = (
        "name: cyc\nextends: smoke\nhumans:\n"
        "  - {id: 1, appearance: {same_as: 2}, motion: {type: stand, position: [0, 0]}}\n"
        "  - {id: 2, appearance: {same_as: 1}, motion: {type: stand, position: [1, 1]}}\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(Path("cyc.yaml"), text=text)
    assert "cyc.yaml:4:" in str(info.value)
    assert "humans[0].appearance.same_as: same_as references form a cycle (1 -> 2 -> 1)" in str(
        info.value
    )


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("name", "x" * 300),  # names the dataset folder: ENAMETOOLONG in generate
        ("cameras[0].name", "c" * 65),
        ("cameras[0].name", "-cam"),
        ("cameras[0].name", ".cam"),
        ("cameras[0].name", "kaméra"),
    ],
)
def test_names_follow_the_dataset_naming_rule_at_validation(field: str, value: str) -> None:
    from pathlib import Path

    from mhbench.scenario import ScenarioError, builtin_path, load_scenario

    text = builtin_path("smoke").read_text(encoding="utf-8")
    if field == "name":
        text = text.replace("name: smoke", f"name: '{value}'", 1)
    else:
        text = text.replace("  - name: cam0", f"  - name: '{value}'", 1)
    with pytest.raises(ScenarioError) as info:
        load_scenario(Path("smoke.yaml"), text=text)
    limit = "1-200 characters from" if field == "name" else "1-64 characters from"
    assert f"{field}: " in str(info.value) and limit in str(info.value)


@pytest.mark.parametrize(
    ("entry", "expected"),
    [
        ("{type: flicker, start_s: 0.1, end_s: 0.9, rate_hz: 1.0e12}", "rate_hz"),
        ("{type: random_levels, every_s: 1.0e-12}", "every_s"),
    ],
)
def test_schedules_that_would_exhaust_memory_are_refused(entry: str, expected: str) -> None:
    from pathlib import Path

    from mhbench.scenario import ScenarioError, load_scenario

    text = (
        "name: s\nextends: smoke\nlights:\n"
        f"  - {{type: point, position: [0, 0, 2.5], schedule: [{entry}]}}\n"
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(Path("s.yaml"), text=text)
    assert f"lights[0].schedule[0].{expected}: " in str(info.value)
