"""SimBoard, sans-IO with an injected clock: every firmware rule, exactly and fast."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from creature_tui.protocol import Decoder, checksum, frame
from creature_tui.protocol.messages import (
    BadLine,
    BoardSensors,
    DynamixelSensors,
    Init,
    Log,
    LogLevel,
    MotorSensors,
    Pong,
    Ready,
    Stats,
)
from creature_tui.sim import SimBoard, SimOptions, options_from_query

CONFIG = frame("CONFIG\tSERVO 0 1000 2000\tSERVO 1 800 1800\tDYNAMIXEL 5 1000 3000 100")


def raw_line(body: str) -> bytes:
    """`body\tCS n\n` without the encoder's checks, for lines the encoder would refuse."""
    return f"{body}\tCS {checksum(body)}\n".encode("latin-1")


def decode(data: bytes) -> list[object]:
    return Decoder(max_line_bytes=1 << 20).feed(data)


def logs(msgs: list[object], level: LogLevel | None = None) -> list[str]:
    return [m.message for m in msgs if isinstance(m, Log) and level in (None, m.level)]


def of(msgs: list[object], kind: type) -> list:
    return [m for m in msgs if isinstance(m, kind)]


def ready_board(**opts: object) -> SimBoard:
    board = SimBoard(SimOptions(**opts))  # type: ignore[arg-type]
    board.open(0.0)
    board.feed(CONFIG, 0.01)
    assert of(decode(board.poll(0.01)), Ready)
    return board


def test_init_at_open_and_every_second_until_config() -> None:
    board = SimBoard()
    board.open(10.0)
    assert decode(board.poll(10.0)) == [Init(4)]
    assert of(decode(board.poll(10.999)), Init) == []
    assert of(decode(board.poll(11.0)), Init) == [Init(4)]
    assert len(of(decode(board.poll(15.0)), Init)) == 4
    board.feed(CONFIG, 15.1)
    assert of(decode(board.poll(30.0)), Init) == []


def test_init_period_and_version_are_options() -> None:
    board = SimBoard(SimOptions(board_version=3, init_period=0.25))
    board.open(0.0)
    assert of(decode(board.poll(1.0)), Init) == [Init(3)] * 5


def test_good_config_logs_then_ready() -> None:
    board = SimBoard()
    board.open(0.0)
    board.poll(0.0)
    board.feed(CONFIG, 0.5)
    msgs = decode(board.poll(0.5))
    assert logs(msgs, LogLevel.INFO) == [
        "We've received a valid configuration from the controller!"
    ]
    assert msgs[-1] == Ready()
    assert board.poll(0.5) == b""


def test_bad_config_field_rejects_whole_config_and_init_resumes() -> None:
    board = SimBoard()
    board.open(0.0)
    board.poll(0.0)
    board.feed(frame("CONFIG\tSERVO 0 1000 2000\tSTEPPER 1 2 3"), 0.2)
    msgs = decode(board.poll(0.2))
    assert logs(msgs, LogLevel.ERROR) == ["unknown motor type: STEPPER"]
    assert not of(msgs, Ready)
    assert of(decode(board.poll(1.0)), Init) == [Init(4)]
    board.feed(frame("POS\t0 1500"), 1.1)
    assert "dropping position message" in logs(decode(board.poll(1.1)))[0]


def test_config_resets_motor_map_first() -> None:
    board = ready_board()
    board.feed(frame("CONFIG\tSERVO 9 1000 2000"), 0.1)
    assert logs(decode(board.poll(0.1)), LogLevel.ERROR)
    board.feed(frame("POS\t0 1500"), 0.2)
    assert logs(decode(board.poll(0.2))) == [
        "dropping position message because we haven't been told it's safe"
    ]
    assert of(decode(board.poll(1.5)), Init)


def test_version_3_refuses_dynamixel() -> None:
    board = SimBoard(SimOptions(board_version=3))
    board.open(0.0)
    board.feed(CONFIG, 0.1)
    msgs = decode(board.poll(0.1))
    assert not of(msgs, Ready)
    assert "not supported on version 3" in logs(msgs, LogLevel.ERROR)[0]


def test_pos_before_ready_is_dropped_with_warning() -> None:
    board = SimBoard()
    board.open(0.0)
    board.feed(frame("POS\t0 1500"), 0.1)
    assert logs(decode(board.poll(0.1)), LogLevel.WARNING) == [
        "dropping position message because we haven't been told it's safe"
    ]


def test_out_of_range_rejects_whole_frame() -> None:
    board = ready_board()
    before = board.targets()
    board.feed(frame("POS\t1 1000\t0 2500"), 0.1)
    assert logs(decode(board.poll(0.1))) == [
        "Invalid position requested for 0: 2500 (valid is: 1000 - 2000)"
    ]
    assert board.targets() == before
    assert board.stats()["POS_PROC"] == 0


@pytest.mark.parametrize("pin", ["3", "D9", "X1"])
def test_unconfigured_or_unknown_pin_rejects_frame(pin: str) -> None:
    board = ready_board()
    board.feed(raw_line(f"POS\t0 1500\t{pin} 1500"), 0.1)
    assert logs(decode(board.poll(0.1)), LogLevel.ERROR) == [
        f"Invalid position requested for {pin}: 1500 (no such motor is configured)"
    ]


def test_first_frame_logged_once_and_targets_set() -> None:
    board = ready_board()
    board.feed(frame("POS\t0 1900\tD5 2500") * 2, 0.1)
    assert logs(decode(board.poll(0.1))) == ["We've received our first frame from the controller!"]
    assert board.targets() == {"0": 1900, "1": 1300, "D5": 2500}
    assert board.stats()["POS_PROC"] == 2


def test_ping_answered_with_board_ms() -> None:
    board = SimBoard()
    board.open(100.0)
    board.poll(100.0)
    board.feed(frame("PING\t1734200000"), 101.234)
    assert of(decode(board.poll(101.234)), Pong) == [Pong(1234)]


def test_estop_latches_until_reopen() -> None:
    board = ready_board()
    board.feed(frame("ESTOP\t1"), 1.0)
    assert logs(decode(board.poll(1.0)), LogLevel.FATAL) == [
        "EMERGENCY STOP ACTIVATED - powering down all motors",
        "emergency stop complete - system waiting for power cycle",
    ]
    board.feed(frame("PING\t1") + b"\x07" + CONFIG + frame("POS\t0 1500"), 2.0)
    msgs = decode(board.poll(11.0))
    assert not of(msgs, Pong) and not of(msgs, Ready)
    assert logs(msgs) == ["system in emergency stop state - waiting for power cycle"] * 2
    board.close(12.0)
    board.open(13.0)
    board.feed(frame("PING\t1"), 13.5)
    assert of(decode(board.poll(13.5)), Pong)


def test_bell_drops_partial_line() -> None:
    board = ready_board()
    board.feed(b"POS\t0 15" + b"\x07" + frame("PING\t5"), 0.1)
    msgs = decode(board.poll(0.1))
    assert logs(msgs) == ["We heard the bell! The incoming buffer has been reset!"]
    assert of(msgs, Pong)
    assert board.stats()["F_PARSE"] == 0


def line_of_length(n: int) -> bytes:
    for k in range(1, 400):
        parts = ["PING", *(["9" * 30] * (k // 30)), *(["9" * (k % 30)] if k % 30 else [])]
        body = "\t".join(parts)
        line = f"{body}\tCS {checksum(body)}"
        if len(line) == n:
            return line.encode()
    raise AssertionError(n)


def test_line_of_255_accepted_256_discarded_whole() -> None:
    board = ready_board()
    board.feed(line_of_length(255) + b"\n", 0.1)
    assert of(decode(board.poll(0.1)), Pong)
    board.feed(line_of_length(256) + b"\n", 0.2)
    msgs = decode(board.poll(0.2))
    assert logs(msgs) == ["discarding over-length input line from sender"]
    assert not of(msgs, Pong)
    assert board.stats()["IN_DROP"] == 1
    board.feed(b"x" * 5000 + b"\n" + frame("PING\t1"), 0.3)  # the next line is intact
    assert of(decode(board.poll(0.3)), Pong)


def test_crlf_accepted_even_at_255() -> None:
    board = ready_board()
    board.feed(frame("PING\t7")[:-1] + b"\r\n" + line_of_length(255) + b"\r\n", 0.1)
    assert len(of(decode(board.poll(0.1)), Pong)) == 2


def test_blank_line_skipped_with_warning() -> None:
    board = ready_board()
    board.feed(b"\n\r\n", 0.1)
    assert logs(decode(board.poll(0.1))) == ["skipping blank input line from sender"] * 2


def test_runs_of_tabs_are_one_separator() -> None:
    board = ready_board()
    board.feed(raw_line("PING\t\t123\t"), 0.1)  # the body is everything before the last tab
    assert of(decode(board.poll(0.1)), Pong)


def test_more_than_29_fields_fails() -> None:
    board = ready_board()
    board.feed(raw_line("PING\t1\t" + "\t".join(["7 7"] * 28)), 0.1)  # 30 fields: CS unseen
    msgs = decode(board.poll(0.1))
    assert not of(msgs, Pong)
    assert logs(msgs, LogLevel.WARNING)[0].startswith("checksum mismatch: 7 != ")
    assert board.stats()["CHKFAIL"] == 1


def test_field_over_39_chars_is_cut_short() -> None:
    board = ready_board()
    field = "0 " + "0" * 37 + "1500"  # 43 chars: the board reads "0 000…0" = 0
    board.feed(raw_line(f"POS\t{field}"), 0.1)
    assert logs(decode(board.poll(0.1))) == [
        "Invalid position requested for 0: 0 (valid is: 1000 - 2000)"
    ]


def test_a_nul_ends_the_line_as_in_c() -> None:
    board = ready_board()
    board.feed(frame("PING\t1")[:-1] + b"\0junk\n", 0.1)
    assert of(decode(board.poll(0.1)), Pong)


def test_checksum_mismatch_wording_and_count() -> None:
    board = ready_board()
    board.feed(b"PING\t1\tCS 1\n", 0.1)
    assert logs(decode(board.poll(0.1))) == [
        f"checksum mismatch: 1 != {checksum('PING' + chr(9) + '1')}"
    ]
    assert board.stats()["CHKFAIL"] == 1


@pytest.mark.parametrize("line", [b"garbage", b"HELLO\tCS 1", raw_line("WIBBLE")[:-1]])
def test_unparseable_lines(line: bytes) -> None:
    board = ready_board()
    board.feed(line + b"\n", 0.1)
    out = board.poll(0.1)
    if line.startswith(b"HELLO"):
        assert board.stats()["CHKFAIL"] == 1
        return
    # Raw bytes: a quoted host line ends in `\tCS n`, which host decoders read as a checksum.
    assert out == b"LOG\t100\t[E]\tunable to parse incoming message: " + line + b"\n"
    assert board.stats()["F_PARSE"] == 1


def test_close_forgets_config() -> None:
    board = ready_board()
    board.close(1.0)
    assert board.poll(5.0) == b""
    board.open(6.0)
    assert decode(board.poll(6.0)) == [Init(4)]
    board.feed(frame("POS\t0 1500"), 6.1)
    assert "dropping position message" in logs(decode(board.poll(6.1)))[0]


def test_stats_counters_are_true() -> None:
    board = ready_board(stats_period=10.0)
    sent = [frame("POS\t0 1500"), frame("PING\t1"), b"PING\t1\tCS 2\n", b"junk\n", b"\n"]
    for data in sent:
        board.feed(data, 1.0)
    out = board.poll(9.99)
    last = board.poll(10.0)
    out += last[: last.index(b"STATS")]
    stats = of(decode(last), Stats)[0].values
    assert stats["USB_CRECV"] == len(CONFIG) + sum(map(len, sent))
    assert stats["USB_MRECV"] == 6
    assert (stats["S_PARSE"], stats["F_PARSE"], stats["CHKFAIL"], stats["POS_PROC"]) == (3, 1, 1, 1)
    assert stats["USB_SENT"] == 1 + 2 + out.count(b"\n")  # INIT, LOG + READY, the rest
    assert isinstance(stats["TEMP"], float)


def test_telemetry_periods_and_shape() -> None:
    board = ready_board()
    msgs = decode(board.poll(2.0))
    assert not [m for m in msgs if isinstance(m, BadLine)]
    assert len(of(msgs, BoardSensors)) == 2
    msense = of(msgs, MotorSensors)
    assert len(msense) == 10 and set(msense[0].motors) == {"M0", "M1"}
    dsense = of(msgs, DynamixelSensors)
    assert len(dsense) == 10 and dsense[0].servos["D5"].online is True
    assert set(of(msgs, BoardSensors)[0].rails) == {"VBUS", "MP_IN", "3V3"}


def test_version_3_boards_add_a_5v_rail() -> None:
    board = SimBoard(SimOptions(board_version=3))
    board.open(0.0)
    assert set(of(decode(board.poll(1.0)), BoardSensors)[0].rails) == {"VBUS", "MP_IN", "3V3", "5V"}


def test_positions_follow_with_lag_and_load_rises_while_moving() -> None:
    board = ready_board(msense_period=0.05, dsense_period=0.05)
    board.poll(1.0)
    board.feed(frame("POS\t0 1900\tD5 2900"), 1.0)
    early = decode(board.poll(1.06))
    m0 = of(early, MotorSensors)[-1].motors["M0"][0]
    d5 = of(early, DynamixelSensors)[-1].servos["D5"]
    assert 1500 < m0 < 1900 and 2000 < d5.position < 2900  # moving, not there yet
    assert d5.load > 200
    late = decode(board.poll(3.0))
    assert abs(of(late, MotorSensors)[-1].motors["M0"][0] - 1900) <= 2
    settled = of(late, DynamixelSensors)[-1].servos["D5"]
    assert abs(settled.position - 2900) <= 2 and abs(settled.load) < 100


def test_temperatures_drift_slowly_and_heat_under_load() -> None:
    board = ready_board(dsense_period=1.0)
    temps = [m.temperature for m in of(decode(board.poll(20.0)), BoardSensors)]
    assert max(temps) - min(temps) < 3 and 70 < temps[0] < 100
    t = 20.0
    for i in range(150):  # five minutes of sweeping end to end
        t += 2.0
        board.feed(frame(f"POS\tD5 {1000 if i % 2 else 3000}"), t)
    hot = of(decode(board.poll(t)), DynamixelSensors)[-1].servos["D5"].temperature_f
    assert hot > 100


def test_power_rises_with_motion() -> None:
    board = ready_board()
    idle = of(decode(board.poll(2.0)), BoardSensors)[-1].rails["MP_IN"][2]
    t = 2.0
    moving = []
    for i in range(100):
        t += 0.05
        board.feed(
            frame(f"POS\t0 {1000 if i % 4 < 2 else 2000}\tD5 {1000 if i % 4 < 2 else 3000}"), t
        )
        moving += [m.rails["MP_IN"][2] for m in of(decode(board.poll(t)), BoardSensors)]
    assert max(moving) > idle + 3


@pytest.mark.parametrize("timed", [False, True])
def test_overheat_and_overpower(timed: bool) -> None:
    opts = {"overheat_after": 1.0, "overpower_after": 1.0} if timed else {}
    board = ready_board(**opts)
    if not timed:
        board.inject("overheat", 1.0)
        board.inject("overpower", 1.0)
    last = of(decode(board.poll(4.0)), BoardSensors)[-1]
    assert last.temperature > 200 and last.rails["MP_IN"][2] > 30
    board.clear_fault("overheat")


def test_dynamixel_offline_reports_zeros() -> None:
    board = ready_board()
    board.inject("dxl_offline", 0.5)
    reading = of(decode(board.poll(1.0)), DynamixelSensors)[-1].servos["D5"]
    assert (reading.temperature_f, reading.load, reading.voltage_mv, reading.position) == (
        0,
        0,
        0,
        0,
    )
    assert reading.online is False
    assert board.stats()["DXL_TO"] > 0


def test_reset_sends_init_while_configured_and_forgets() -> None:
    board = ready_board(reset_after=2.0)
    board.feed(frame("POS\t0 1500"), 1.0)
    msgs = decode(board.poll(2.5))
    assert of(msgs, Init) == [Init(4)]
    assert board.stats()["POS_PROC"] == 0  # a reboot zeroes its counters
    board.feed(frame("PING\t1"), 2.5)
    assert decode(board.poll(2.5)) == [Pong(500)]  # and its clock


def test_silent_and_hangup() -> None:
    board = ready_board()
    board.poll(0.5)
    board.inject("silent", 0.5)
    assert board.poll(5.0) == b""
    board.clear_fault("silent")
    assert board.poll(6.0)
    board.inject("hangup", 6.0)
    assert board.hung_up
    assert board.poll(9.0) == b""


def test_overlong_and_garble() -> None:
    board = ready_board()
    board.poll(0.5)
    board.inject("overlong", 0.5)
    board.inject("garble", 0.5)
    board.feed(frame("PING\t1"), 0.5)
    out = board.poll(0.5)
    lines = out.split(b"\n")
    assert len(lines[0]) > 4096
    assert any(b > 0x7F for b in lines[1])


def test_drop_loses_one_character_of_the_next_line() -> None:
    board = ready_board()
    board.poll(0.5)
    board.inject("drop", 0.5)
    board.feed(frame("PING\t1"), 0.5)
    assert len(board.poll(0.5)) == len(b"PONG\t500\n") - 1


def test_garble_and_drop_rates() -> None:
    board = ready_board(garble_rate=0.5, drop_rate=0.01)
    msgs = decode(board.poll(20.0))
    bad = len([m for m in msgs if isinstance(m, BadLine)])
    assert 0.2 * len(msgs) < bad < 0.9 * len(msgs)


def test_flood_is_smooth() -> None:
    board = ready_board(flood=5000.0)
    board.poll(1.0)
    counts = [board.poll(1.0 + i / 1000).count(b"\n") for i in range(1, 1001)]
    assert 4900 < sum(counts) < 5200
    assert max(counts) <= 12  # a few lines a millisecond, not one burst a second


def test_same_seed_same_bytes() -> None:
    def run(seed: int) -> bytes:
        board = ready_board(seed=seed)
        board.feed(frame("POS\t0 1900\tD5 2500"), 0.5)
        return board.poll(10.0)

    assert run(3) == run(3) != run(4)


def test_host_line_hook_sees_every_line() -> None:
    board = SimBoard()
    seen: list[str] = []
    board.on_host_line = seen.append
    board.open(0.0)
    board.feed(b"\x07" + CONFIG + frame("POS\t0 1500") + b"\n" + b"y" * 300 + b"\n", 0.1)
    assert seen == ["BELL", "CONFIG", "POS", "BLANK", "OVERLONG"]


def test_options_from_query() -> None:
    opts = options_from_query("sim://?board-version=3&seed=7&stats-period=2&overheat-after=5")
    assert (opts.board_version, opts.seed, opts.stats_period, opts.overheat_after) == (
        3,
        7,
        2.0,
        5.0,
    )
    assert options_from_query("") == SimOptions()
    with pytest.raises(ValueError, match="unknown sim:// option 'bogus'"):
        options_from_query("bogus=1")
    with pytest.raises(ValueError, match="board-version"):
        options_from_query("board-version=5")
    with pytest.raises(ValueError, match="unknown fault"):
        SimBoard().inject("lightning")


def test_every_host_vector_line_passes_the_board_parser() -> None:
    vectors = json.loads((Path(__file__).parent / "vectors.json").read_text())["encode"]
    lines = sorted((v["line"].encode() for v in vectors), key=lambda raw: raw.startswith(b"ESTOP"))
    board = SimBoard()
    board.open(0.0)
    for raw in lines:
        board.feed(raw, 0.1)
    stats = board.stats()
    assert (stats["S_PARSE"], stats["CHKFAIL"], stats["F_PARSE"]) == (len(lines), 0, 0)


def test_estop_cuts_motor_power_even_when_over_the_limit() -> None:
    board = ready_board()
    board.inject("overpower", 0.1)
    assert of(decode(board.poll(2.0)), BoardSensors)[-1].rails["MP_IN"][2] > 30
    board.feed(frame("ESTOP\t1"), 2.0)
    assert of(decode(board.poll(4.0)), BoardSensors)[-1].rails["MP_IN"][2] < 0.1
