"""`--check`: summary and exact CONFIG lines for a good file; messages and status for a bad one."""

from __future__ import annotations

import io
from pathlib import Path

from creature_tui.check import run_check
from creature_tui.config import example_path

HERE = Path(__file__).parent / "creatures"


def check(path: Path | str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    status = run_check(str(path), out, err)
    return status, out.getvalue(), err.getvalue()


def test_good_reference_file() -> None:
    path = HERE / "bench-board.json"
    status, out, err = check(path)
    assert (status, err) == (0, "")
    assert out.splitlines() == [
        f"Bench Board: 6 motors in {path}",
        "  One version-4 board on the bench: four PWM servos and two Dynamixels",
        "  module A: 4 servos, 2 Dynamixels (needs version 4)",
        "CONFIG lines:",
        "A  CONFIG\\tSERVO 0 1100 1900\\tSERVO 1 1300 1700\\tSERVO 2 1300 1700\\tSERVO 5 900 2100"
        "\\tDYNAMIXEL 1 1024 3072 160\\tDYNAMIXEL 2 1500 2600 160\\tCS 7032",
        f"{path}: OK",
    ]
    assert "\t" not in out


def test_good_two_module_yaml_file() -> None:
    path = example_path("heron.yaml")
    status, out, err = check(path)
    assert (status, err) == (0, "")
    lines = out.splitlines()
    assert "  module A: 3 servos; port /dev/ttyACM0, board version 3" in lines
    assert "  module B: 3 servos; port /dev/ttyACM1, board version 3" in lines
    assert (
        "A  CONFIG\\tSERVO 0 1500 2300\\tSERVO 1 1200 2000\\tSERVO 3 1350 1850\\tCS 3289" in lines
    )
    assert (
        "B  CONFIG\\tSERVO 0 1000 2000\\tSERVO 1 1000 2000\\tSERVO 4 1450 1950\\tCS 3282" in lines
    )


def test_bad_file_gives_status_1_and_the_messages_on_err() -> None:
    path = HERE / "bad-min-max.yaml"
    status, out, err = check(path)
    assert (status, out) == (1, "")
    assert err.splitlines() == [
        f"{path}: motor 'jaw': min 1900 is not below max 1100",
        f"{path}: motor 'neck': min 3000 is not below max 3000",
        f"{path}: 2 problems, not loaded",
    ]
    assert "Traceback" not in err


def test_unparsable_and_missing_files_are_one_message(tmp_path: Path) -> None:
    status, _, err = check(HERE / "bad-syntax.json")
    assert status == 1 and "line 4, column 35: not valid JSON" in err
    status, _, err = check(tmp_path / "gone.yaml")
    assert (status, err) == (1, f"{tmp_path / 'gone.yaml'}: no such file\n"
                                f"{tmp_path / 'gone.yaml'}: 1 problem, not loaded\n")  # fmt: skip
