"""Loading creature files: the reference JSON unchanged, our YAML, and one message per problem."""

from __future__ import annotations

import filecmp
import json
from dataclasses import replace
from pathlib import Path

import pytest

from creature_tui.config import (
    DefaultPosition,
    MotorKind,
    Safety,
    Threshold,
    demo_creature_path,
    example_path,
    load_creature,
    parse_creature,
)
from creature_tui.errors import ConfigError
from creature_tui.protocol import Config, DynamixelConfig, ServoConfig, encode, limits

HERE = Path(__file__).parent / "creatures"
SHARED = Path(__file__).parents[2] / "shared" / "creatures"


def problems_of(path: Path | str) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_creature(path)
    assert str(info.value) == "\n".join(info.value.problems)
    return info.value.problems


# ----------------------------------------------------------------- the reference JSON


def test_bench_board_json_loads_unchanged() -> None:
    c = load_creature(HERE / "bench-board.json")
    assert c.name == "Bench Board"
    assert c.description.startswith("One version-4 board")
    assert c.source == str(HERE / "bench-board.json")
    assert c.modules() == ("A",)
    assert [m.id for m in c.motors] == [
        "jaw", "eye_left", "eye_right", "tail", "neck_pan", "neck_tilt",
    ]  # fmt: skip
    jaw = c.motor("A", "0")
    assert (jaw.name, jaw.kind, jaw.min, jaw.max) == ("Jaw", MotorKind.SERVO, 1100, 1900)
    assert (jaw.smoothing, jaw.inverted, jaw.default_position) == (0.5, False, DefaultPosition.MIN)
    assert c.motor("A", "2").inverted is True
    tilt = c.motor("A", "D2")
    assert (tilt.id, tilt.kind, tilt.pin, tilt.min, tilt.max) == (
        "neck_tilt", MotorKind.DYNAMIXEL, 2, 1500, 2600,
    )  # fmt: skip
    assert c.needs_dynamixel("A")
    assert c.safety == Safety()
    assert c.config_for("A") == Config(
        (
            ServoConfig(0, 1100, 1900),
            ServoConfig(1, 1300, 1700),
            ServoConfig(2, 1300, 1700),
            ServoConfig(5, 900, 2100),
            DynamixelConfig(1, 1024, 3072, 160),
            DynamixelConfig(2, 1500, 2600, 160),
        )
    )


def test_two_board_heron_json_loads_unchanged() -> None:
    c = load_creature(HERE / "two-board-heron.json")
    assert c.name == "Heron"
    assert c.modules() == ("A", "B")
    assert [m.id for m in c.motors_for("A")] == ["beak", "head_tilt", "neck_rotate"]
    assert [m.id for m in c.motors_for("B")] == ["wing_left", "wing_right", "body_lean"]
    assert not c.needs_dynamixel("A") and not c.needs_dynamixel("B")
    # Pins repeat across modules: a motor is named by (module, pin).
    assert c.motor("A", "0").id == "beak"
    assert c.motor("B", "0").id == "wing_left"
    assert encode(c.config_for("B")) == (
        b"CONFIG\tSERVO 0 1000 2000\tSERVO 1 1000 2000\tSERVO 4 1450 1950\tCS 3282\n"
    )


@pytest.mark.skipif(not SHARED.is_dir(), reason="only inside the project workspace")
@pytest.mark.parametrize("name", ["bench-board.json", "two-board-heron.json"])
def test_fixture_copies_match_the_shared_files(name: str) -> None:
    assert filecmp.cmp(HERE / name, SHARED / name, shallow=False)


def test_reference_file_with_other_programs_fields_loads() -> None:
    """Real reference-host files carry voice, gaze, DMX and animation data, and duplicate keys."""
    c = load_creature(HERE / "reference-extras.json")
    assert [m.key for m in c.motors] == [("A", "3"), ("A", "D1")]
    # power_draw_* are the reference host's motor-power thresholds: honoured.
    assert c.safety.motor_power_w == Threshold(14.0, 15.0, 10.0)
    assert c.motor("A", "D1").profile_velocity == 27


def test_parse_creature_takes_in_memory_data() -> None:
    data = json.loads((HERE / "bench-board.json").read_text())
    from_file = load_creature(HERE / "bench-board.json")
    assert parse_creature(data, "bench.json") == replace(from_file, source="bench.json")
    yaml_data = {"motors": [{"id": "jaw", "pin": 0, "min": 1100, "max": 1900}]}
    c = parse_creature(yaml_data, "in-memory")
    assert c.name == "in-memory" and c.motors[0].module == "A"
    with pytest.raises(ConfigError):
        parse_creature(data, "in-memory", "yaml")  # JSON keys are unknown in our YAML


# ----------------------------------------------------------------- our YAML


def test_demo_creature_loads() -> None:
    c = load_creature(demo_creature_path())
    assert demo_creature_path().name == "demo-creature.yaml"
    assert c.modules() == ("A",)
    assert c.board_versions == {"A": 4}
    kinds = [m.kind for m in c.motors]
    assert kinds.count(MotorKind.SERVO) >= 4
    assert 2 <= kinds.count(MotorKind.DYNAMIXEL) <= 3
    assert c.needs_dynamixel("A")
    assert c.motor("A", "0").id == "jaw"
    assert c.safety == Safety()
    assert len(encode(c.config_for("A"))) - 1 <= limits.LINE_MAX_CHARS


def test_heron_example_matches_the_reference_heron() -> None:
    ours = load_creature(example_path("heron.yaml"))
    theirs = load_creature(HERE / "two-board-heron.json")
    assert ours.motors == theirs.motors
    assert ours.ports == {"A": "/dev/ttyACM0", "B": "/dev/ttyACM1"}
    assert ours.board_versions == {"A": 3, "B": 3}
    for module in ("A", "B"):
        assert encode(ours.config_for(module)) == encode(theirs.config_for(module))


def test_example_path_refuses_unknown_names() -> None:
    with pytest.raises(FileNotFoundError):
        example_path("no-such-creature.yaml")


def test_yaml_defaults(tmp_path: Path) -> None:
    path = tmp_path / "min.yml"
    path.write_text("motors:\n  - {id: jaw, pin: 0, min: 1100, max: 1900}\n")
    c = load_creature(path)
    jaw = c.motors[0]
    assert (c.name, c.description, c.ports, c.board_versions) == ("min", "", {}, {})
    assert (jaw.name, jaw.module, jaw.kind, jaw.smoothing, jaw.inverted) == (
        "jaw", "A", MotorKind.SERVO, 0.0, False,
    )  # fmt: skip
    assert jaw.default_position is DefaultPosition.CENTER


def test_yaml_partial_safety_override(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(
        "safety:\n  motor_power_w: {limit: 12, warning: 10}\n  board_temp_f: {hold_s: 2.5}\n"
        "  dynamixel_full_scale_load: 885\n"
        "motors:\n  - {id: n, dxl_id: 9, min: 0, max: 4095, smoothing: 1}\n"
    )
    s = load_creature(path).safety
    assert s.motor_power_w == Threshold(10, 12, 5)
    assert s.board_temp_f == Threshold(180, 200, 2.5)
    assert s.dynamixel_temp_f == Safety().dynamixel_temp_f
    assert s.dynamixel_full_scale_load == 885


# ----------------------------------------------------------------- bad files

BAD = [
    ("bad-min-max.yaml", [
        "motor 'jaw': min 1900 is not below max 1100",
        "motor 'neck': min 3000 is not below max 3000",
    ]),
    ("bad-unknown-fields.yaml", [
        "unknown field 'colour'",
        "motor 'jaw': unknown field 'smoth' (did you mean 'smoothing'?)",
    ]),
    ("bad-types.yaml", [
        "motor 'jaw': pin must be a whole number, not true",
        "motor 'eye': min must be a whole number, not 1100.5",
        "motor 'eye': max must be a whole number, not '1900'",
        "motor 'eye': smoothing must be a number, not false",
        "motor 'eye': inverted must be true or false, not 'yes'",
        "motor #3: id must be a non-empty string, not 7",
    ]),
    ("bad-ranges.yaml", [
        "motor 'jaw': module must be one of A, B, C, D, not 'E'",
        "motor 'jaw': pin 8 is outside 0-7",
        "motor 'jaw': min 0 is outside 1-20000",
        "motor 'jaw': max 20001 is outside 1-20000",
        "motor 'neck': dxl_id 254 is outside 1-253",
        "motor 'neck': min -1 is outside 0-4095",
        "motor 'neck': max 4096 is outside 0-4095",
        "motor 'tail': smoothing 1.5 is outside 0-1",
    ]),
    ("bad-duplicates.yaml", [
        "motor 'eye_right': module A pin 1 is already used by motor 'eye_left'",
        "motor #3: id 'eye_left' is already used by motor #1",
        "motor 'neck2': module A dxl_id 1 is already used by motor 'neck'",
    ]),
    ("bad-too-many-motors.yaml", [
        "module A: 28 motors, but a POS line carries at most 27; move some to another module",
    ]),
    ("bad-config-too-long.yaml", [
        "module A: the board would refuse its CONFIG line (CONFIG: line is 323 chars, the board "
        "discards lines over 255); move some motors to another module",
    ]),
    ("bad-safety.yaml", [
        "safety: unknown field 'dynamixel_tmp_f' (did you mean 'dynamixel_temp_f'?)",
        "safety.motor_power_w: warning 40 is not below limit 30 (the default)",
        "safety.board_temp_f: hold_s -1 must not be negative",
        "safety.dynamixel_load_pct: unknown field 'hold' (did you mean 'hold_s'?)",
        "safety.dynamixel_load_pct: warning 90 is not below limit 90",
    ]),
    ("bad-ports.yaml", [
        "ports: 'E' is not a module (modules are A, B, C, D)",
        "ports: module C has no motors (a board needs at least one motor in its CONFIG)",
        "board_version: module D has no motors (a board needs at least one motor in its CONFIG)",
    ]),
    ("bad-version.yaml", [
        "board_version: B must be 3 or 4, not 5",
        "motor 'neck': type dynamixel needs version 4 hardware, but board_version for module A "
        "is 3",
    ]),
    ("bad-type.yaml", [
        "motor 'jaw': type must be one of servo, dynamixel, not 'dynamixl' "
        "(did you mean 'dynamixel'?)",
        "motor 'eye': pin (for a servo) or dxl_id (for a Dynamixel) is missing",
        "motor 'ear': has both pin and dxl_id; a servo uses pin, a Dynamixel uses dxl_id",
        "motor 'neck': pin is only for servos; this motor is a dynamixel, it uses dxl_id",
    ]),
    ("bad-reference.json", [
        "servo_frequency 60 is not supported: the board runs servos at 50 Hz",
        "power_draw_warning_watts 20 is not below power_draw_limit_watts 15",
        "motor 'jaw': dxl_id is only for Dynamixels; this motor is a servo, it uses output_header",
        "motor 'neck': type must be one of servo, dynamixel, not 'dynamixl' "
        "(did you mean 'dynamixel'?)",
        "motor 'tail': output_module is missing",
        "motor 'tail': default_position must be one of center, min, max, not 'middle'",
    ]),
    ("bad-syntax.yaml", ["line 4, column 5: not valid YAML: expected ',' or '}', but got '{'"]),
    ("bad-syntax.json", ["line 4, column 35: not valid JSON: Expecting ',' delimiter"]),
    ("bad-duplicate-key.yaml", [
        "line 7, column 5: not valid YAML: min is given twice (first on line 5)",
    ]),
    ("bad-shape.yaml", ["the top level must be a mapping of fields, not a list"]),
    ("bad-no-motors.yaml", ["motors is empty: a creature needs at least one motor"]),
    ("empty.yaml", ["the file is empty"]),
    ("no-such-file.yaml", ["no such file"]),
    ("bench-board.txt", ["unknown file type: creature files end in .yaml, .yml or .json"]),
]  # fmt: skip


@pytest.mark.parametrize(("name", "expected"), BAD, ids=[name for name, _ in BAD])
def test_bad_file_gives_exactly_these_messages(name: str, expected: list[str]) -> None:
    path = HERE / name
    assert problems_of(path) == [f"{path}: {text}" for text in expected]


def test_messages_name_the_file_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "bench.yaml").write_text("motors:\n  - {id: jaw, pin: 0, min: 1900, max: 1100}\n")
    monkeypatch.chdir(tmp_path)
    assert problems_of("bench.yaml") == ["bench.yaml: motor 'jaw': min 1900 is not below max 1100"]


def test_json_number_that_is_not_finite() -> None:
    data = json.loads(
        '{"name": "x", "motors": [{"type": "servo", "id": "a", "output_module": "A", '
        '"output_header": 0, "min_pulse_us": 1000, "max_pulse_us": 2000, '
        '"smoothing_value": NaN}]}'
    )
    with pytest.raises(ConfigError) as info:
        parse_creature(data, "x.json")
    assert info.value.problems == ["x.json: motor 'a': smoothing_value must be a number, not nan"]


def test_directory_is_one_message(tmp_path: Path) -> None:
    folder = tmp_path / "creature.yaml"
    folder.mkdir()
    assert problems_of(folder) == [f"{folder}: is a directory, not a creature file"]


def test_the_documented_example_loads(tmp_path: Path) -> None:
    doc = (Path(__file__).parents[1] / "docs" / "creature-files.md").read_text()
    example = doc.split("```yaml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "doc.yaml"
    path.write_text(example)
    c = load_creature(path)
    assert c.modules() == ("A", "B")
    assert c.motor("B", "D1").smoothing == 0.4


def test_sections_with_every_entry_commented_out_are_absent(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text(
        "ports:\n#  A: /dev/ttyACM0\nsafety:\nboard_version:\n"
        "motors:\n  - {id: jaw, pin: 0, min: 1100, max: 1900}\n"
    )
    c = load_creature(path)
    assert (c.ports, c.board_versions, c.safety) == ({}, {}, Safety())


# ----------------------------------------------------------------- hostile files


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_deep_nesting_is_one_message_not_a_recursion_error(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"deep{suffix}"
    path.write_text("[" * 1000 + "]" * 1000)  # 2 kB that once raised RecursionError
    found = problems_of(path)
    assert len(found) == 1
    assert found[0].startswith(f"{path}: ")
    assert "nested more than 32 levels deep" in found[0]


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_nesting_past_the_bound_inside_a_motor_is_refused(tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"deep{suffix}"
    deep = "[" * 33 + "]" * 33
    path.write_text(f'{{"name": "x", "motors": {deep}}}')
    assert "nested more than 32 levels deep" in problems_of(path)[0]


@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_deep_nesting_through_the_cli(
    tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from creature_tui import cli

    path = tmp_path / f"deep{suffix}"
    path.write_text("[" * 1000 + "]" * 1000)
    assert cli.main(["--config", str(path), "--check"]) == 1
    assert cli.main(["--config", str(path), "--headless", "--duration", "0", "sim://"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3, err  # --check: the problem and its count; headless: one line
    assert err[2].startswith(f"creature-tui: {path}: ")
    assert "nested more than 32 levels deep" in err[2]


def test_a_file_over_one_mib_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    motor = "  - {id: m, pin: 0, min: 1000, max: 2000}\n"
    with path.open("w") as f:
        f.write("name: huge\nmotors:\n")
        f.write(motor * (2_000_000 // len(motor)))  # 2 MB; 50 MB once took 5 GB and 300 s
    assert problems_of(path) == [
        f"{path}: larger than 1 MiB (1,048,576 bytes), more than any creature needs "
        "(a real file is a few kB); not read"
    ]


def test_a_file_just_under_the_bound_is_parsed(tmp_path: Path) -> None:
    path = tmp_path / "padded.yaml"
    body = "name: padded\nmotors:\n  - {id: m, pin: 0, min: 1000, max: 2000}\n"
    path.write_text(body + "#" * (1024 * 1024 - len(body) - 1) + "\n")
    assert load_creature(path).name == "padded"
