"""Safety thresholds are bounded per reading: a level no sensor reports turns a check off."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from creature_tui import cli
from creature_tui.config import Threshold, load_creature
from creature_tui.errors import ConfigError

MOTORS = "motors:\n  - {id: jaw, pin: 0, min: 1000, max: 2000}\n"


def yaml_with(tmp_path: Path, safety: str) -> Path:
    path = tmp_path / "bench.yaml"
    path.write_text(f"name: Bench\nsafety:\n  {safety}\n{MOTORS}")
    return path


def problems(path: Path) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_creature(path)
    return info.value.problems


@pytest.mark.parametrize(
    ("safety", "expected"),
    [
        ("board_temp_f: {limit: 1.0e+308}",
         "safety.board_temp_f: limit 1e+308 is above 257 °F, the most the board's temperature "
         "sensor reports (MCP9808: 125 °C): a check with that level could never trip"),
        ("motor_power_w: {limit: 501}", "safety.motor_power_w: limit 501 is above 500 W"),
        ("dynamixel_temp_f: {limit: 213}", "safety.dynamixel_temp_f: limit 213 is above 212 °F"),
        ("dynamixel_load_pct: {limit: 150}",
         "safety.dynamixel_load_pct: limit 150 is above 100 %, 100 % is a Dynamixel's "
         "full-scale load"),
        ("dynamixel_load_pct: {warning: 101, limit: 100}",
         "safety.dynamixel_load_pct: warning 101 is above 100 %"),
        ("board_temp_f: {hold_s: 1.0e+308}",
         "safety.board_temp_f: hold_s 1e+308 is over 60 s"),
        ("board_temp_f: {warning: 0}",
         "safety.board_temp_f: warning 0 is below 32 °F"),
        ("motor_power_w: {warning: 0.1}",
         "safety.motor_power_w: warning 0.1 is below 0.5 W"),
    ],
)  # fmt: skip
def test_a_threshold_out_of_its_range_is_refused_and_says_why(
    tmp_path: Path, safety: str, expected: str
) -> None:
    path = yaml_with(tmp_path, safety)
    found = problems(path)
    assert len(found) == 1, found
    assert found[0].startswith(f"{path}: {expected}")


def test_the_bounds_themselves_are_accepted(tmp_path: Path) -> None:
    path = yaml_with(
        tmp_path,
        "board_temp_f: {warning: 250, limit: 257, hold_s: 60}\n"
        "  dynamixel_temp_f: {warning: 32, limit: 212}\n"
        "  dynamixel_load_pct: {warning: 1, limit: 100, hold_s: 0}\n"
        "  motor_power_w: {warning: 0.5, limit: 500}",
    )
    s = load_creature(path).safety
    assert s.board_temp_f == Threshold(250.0, 257.0, 60.0)
    assert s.dynamixel_temp_f == Threshold(32.0, 212.0, 10.0)
    assert s.dynamixel_load_pct == Threshold(1.0, 100.0, 0.0)
    assert s.motor_power_w == Threshold(0.5, 500.0, 5.0)


def test_reference_json_power_limit_is_bounded(tmp_path: Path) -> None:
    path = tmp_path / "bench.json"
    motor = {"type": "servo", "id": "jaw", "output_module": "A", "output_header": 0,
             "min_pulse_us": 1000, "max_pulse_us": 2000}  # fmt: skip
    path.write_text(json.dumps({"name": "Bench", "motors": [motor],
                                "power_draw_limit_watts": 1e308,
                                "power_draw_response_seconds": 3600}))  # fmt: skip
    assert problems(path) == [
        f"{path}: power_draw_limit_watts 1e+308 is above 500 W, far beyond what a creature "
        "board's motor supply carries: a check with that level could never trip",
        f"{path}: power_draw_response_seconds 3600 is over 60 s: a reading over its "
        "limit for that long has done its damage before ESTOP",
    ]


def test_check_refuses_a_limit_that_switches_the_check_off(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = yaml_with(tmp_path, "board_temp_f: {limit: 1.0e+308}")
    assert cli.main(["--config", str(path), "--check"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith(f"{path}: safety.board_temp_f: limit 1e+308 is above 257 °F")
    assert err[1] == f"{path}: 1 problem, not loaded"
