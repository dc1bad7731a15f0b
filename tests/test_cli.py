"""The command line: which port is which module, finding the board, one-line failures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from serial.tools import list_ports, list_ports_common

from creature_tui import cli
from creature_tui.config import demo_creature_path, example_path, load_creature
from creature_tui.errors import CreatureError
from creature_tui.protocol import LogLevel

HERON = example_path("heron.yaml")
ONLY_B = """
name: Tail
motors:
  - {id: tail, module: B, pin: 2, min: 1000, max: 2000}
"""


def ports_for(argv: list[str], creature: Any = None) -> dict[str, str]:
    args = cli._parser().parse_args(argv)
    return cli._ports(args, creature)


@pytest.fixture
def listed(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    found: list[Any] = []
    monkeypatch.setattr(list_ports, "comports", lambda: list(found))
    return found


def board(device: str, vid: int | None = 0x2E8A, serial: str = "E661") -> Any:
    info = list_ports_common.ListPortInfo(device, skip_link_detection=True)
    info.vid, info.pid, info.serial_number = vid, 0x000A, serial
    return info


@pytest.fixture
def only_b(tmp_path: Path) -> Any:
    path = tmp_path / "tail.yaml"
    path.write_text(ONLY_B)
    return load_creature(path)


def test_a_single_port_is_module_a() -> None:
    assert ports_for(["/dev/ttyACM5"]) == {"A": "/dev/ttyACM5"}
    assert ports_for(["socket://127.0.0.1:7000"]) == {"A": "socket://127.0.0.1:7000"}


def test_a_single_port_is_the_creatures_only_module(only_b: Any) -> None:
    assert ports_for(["/dev/ttyACM5"], only_b) == {"B": "/dev/ttyACM5"}


def test_port_flags_and_the_creature_file(listed: list[Any]) -> None:
    heron = load_creature(HERON)
    assert ports_for([], heron) == {"A": "/dev/ttyACM0", "B": "/dev/ttyACM1"}
    got = ports_for(["--port", "b=rfc2217://pi:2217", "/dev/ttyX"], heron)
    assert got == {"A": "/dev/ttyX", "B": "rfc2217://pi:2217"}
    with pytest.raises(CreatureError, match="expected M=PATH"):
        ports_for(["--port", "E=/dev/x"])


def test_no_port_finds_the_board_by_vendor_id(listed: list[Any], only_b: Any) -> None:
    listed += [board("/dev/ttyS0", vid=None), board("/dev/ttyACM2")]
    assert ports_for([]) == {"A": "/dev/ttyACM2"}
    assert ports_for([], only_b) == {"B": "/dev/ttyACM2"}


def test_no_port_and_no_board_is_one_line(
    listed: list[Any], capsys: pytest.CaptureFixture[str]
) -> None:
    listed += [board("/dev/ttyS0", vid=None)]
    assert cli.main(["--headless", "--duration", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no creature board found" in err and "/dev/ttyS0" in err


def test_several_boards_is_one_line(listed: list[Any], capsys: pytest.CaptureFixture[str]) -> None:
    listed += [board("/dev/ttyACM0", serial="AAA"), board("/dev/ttyACM1", serial="BBB")]
    assert cli.main(["--headless"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "several boards" in err and "AAA" in err


def test_a_module_without_a_port_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "heron.yaml"
    path.write_text(HERON.read_text().replace("  B: /dev/ttyACM1\n", ""))
    creature = load_creature(path)
    args = cli._parser().parse_args(["/dev/ttyACM0"])
    with pytest.raises(CreatureError, match="module B has motors but no port"):
        cli._session(args, creature, "thread")


def test_a_bad_creature_file_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    bad = Path(__file__).parent / "creatures" / "bad-ranges.yaml"
    assert cli.main(["--headless", "--config", str(bad), "/dev/null"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "more problems" in err and "--check" in err


def test_board_versions_reach_the_session() -> None:
    args = cli._parser().parse_args(["--board-version", "5", "sim://"])
    session = cli._session(args, None, "thread")
    assert session.options.accepted_versions == (5,)
    assert session.plans[0].accepted_versions == (5,)
    default = cli._session(cli._parser().parse_args(["sim://"]), None, "thread")
    assert default.options.accepted_versions == (3, 4)


def test_the_demo_drives_a_simulated_board() -> None:
    args = cli._parser().parse_args(["--demo"])
    creature = cli._load_creature(args)
    assert cli._ports(args, creature) == {"A": cli.DEMO_PORT}
    assert creature.name and creature.modules() == ("A",)
    assert str(demo_creature_path()).endswith(".yaml")


def test_version_is_the_version_alone(capsys: pytest.CaptureFixture[str]) -> None:
    # one pure Python decoder: there is no speed-up to report
    with pytest.raises(SystemExit) as done:
        cli.main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == "creature-tui 0.1.0\n"


def test_log_level_names_the_console_log_s_lowest_level() -> None:
    assert cli._parser().parse_args([]).log_level == "info"
    args = cli._parser().parse_args(["--log-level", "debug", "--demo"])
    assert cli.LOG_LEVELS.index(args.log_level) == LogLevel.DEBUG
    with pytest.raises(SystemExit):
        cli._parser().parse_args(["--log-level", "loud"])


@pytest.mark.parametrize(
    ("flag", "value"),
    [("--duration", "-5"), ("--duration", "nan"), ("--duration", "abc"),
     ("--speed", "-1"), ("--speed", "x")],
)  # fmt: skip
def test_a_duration_or_speed_out_of_range_is_a_usage_error(
    flag: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    # --duration -5 ran a headless session that ended at once with status 0
    with pytest.raises(SystemExit) as exit_:
        cli._parser().parse_args(["--demo", "--headless", flag, value])
    assert exit_.value.code == 2
    assert f"argument {flag}: '{value}'" in capsys.readouterr().err


def test_a_duration_and_a_speed_in_range_are_taken() -> None:
    args = cli._parser().parse_args(["--duration", "0.5", "--speed", "0"])
    assert (args.duration, args.speed) == (0.5, 0.0)
    assert cli._parser().parse_args(["--duration", "0"]).duration == 0.0  # start, then stop
