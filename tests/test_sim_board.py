"""SimBoard, sans-IO with an injected clock: every firmware rule, exactly and fast."""

from __future__ import annotations

import json
import random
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
from creature_tui.sim import BoardState, SimBoard, SimOptions, options_from_query
from creature_tui.sim.commands import configure
from creature_tui.sim.firmware_input import to_u16
from creature_tui.sim.physics import Body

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


def test_first_init_one_period_after_open_then_every_second() -> None:
    board = SimBoard()
    board.open(10.0)
    assert logs(decode(board.poll(10.0))) == ["started asking the computer for our configuration"]
    assert of(decode(board.poll(10.999)), Init) == []
    msgs = [m for m in decode(board.poll(11.0)) if not isinstance(m, BoardSensors)]
    assert msgs == [Init(4), Log(1000, LogLevel.DEBUG, "sent init request")]
    assert of(decode(board.poll(12.0)), Init) == [Init(4)]
    assert len(of(decode(board.poll(15.0)), Init)) == 3
    board.feed(CONFIG, 15.1)
    assert of(decode(board.poll(30.0)), Init) == []


def test_init_delay_is_an_option_defaulting_to_one_period() -> None:
    assert SimOptions().first_init_delay == 1.0
    assert SimOptions(init_period=0.2).first_init_delay == 0.2
    assert options_from_query("init-delay=0.05").init_delay == 0.05
    board = SimBoard(SimOptions(init_delay=0.05))
    board.open(0.0)
    assert of(decode(board.poll(0.05)), Init) == [Init(4)]
    assert of(decode(board.poll(1.04)), Init) == []
    assert of(decode(board.poll(1.05)), Init) == [Init(4)]


def test_rejected_config_restarts_the_init_timer() -> None:
    board = SimBoard()
    board.open(0.0)
    assert of(decode(board.poll(1.0)), Init) == [Init(4)]
    board.feed(frame("CONFIG\tSTEPPER 1"), 1.7)
    assert of(decode(board.poll(2.69)), Init) == []  # not at 2.0: the timer started again
    assert of(decode(board.poll(2.7)), Init) == [Init(4)]


def test_init_period_and_version_are_options() -> None:
    board = SimBoard(SimOptions(board_version=3, init_period=0.25))
    board.open(0.0)
    assert of(decode(board.poll(1.0)), Init) == [Init(3)] * 4


def test_good_config_logs_then_ready() -> None:
    board = SimBoard()
    board.open(0.0)
    board.poll(0.0)
    board.feed(CONFIG, 0.5)
    msgs = decode(board.poll(0.5))
    assert logs(msgs, LogLevel.INFO) == [
        "updated the motor map to allow motor 0 to move between 1000 and 2000 microseconds",
        "updated the motor map to allow motor 1 to move between 800 and 1800 microseconds",
        "configured Dynamixel servo 5: pos range [1000-3000], profile velocity 100 (confirmed)",
        "We've received a valid configuration from the controller!",
    ]
    assert msgs[-1] == Ready()
    assert board.poll(0.5) == b""


def test_bad_config_field_stops_there_and_init_resumes() -> None:
    board = SimBoard()
    board.open(0.0)
    board.poll(0.0)
    board.feed(frame("CONFIG\tSERVO 0 1000 2000\tSTEPPER 1 2 3"), 0.2)
    msgs = decode(board.poll(0.2))
    assert logs(msgs, LogLevel.ERROR) == ["unknown motor type: STEPPER"]
    assert logs(msgs, LogLevel.WARNING) == ["message handler failed! type: CONFIG"]
    assert not of(msgs, Ready)
    assert board.targets() == {"0": 1500}  # the field before the bad one was configured
    assert of(decode(board.poll(1.2)), Init) == [Init(4)]
    board.feed(frame("POS\t0 1500"), 1.3)
    assert "dropping position message" in logs(decode(board.poll(1.3)))[0]


def test_config_resets_motor_map_first_and_a_bad_one_keeps_safe_to_run() -> None:
    board = ready_board()
    board.feed(frame("CONFIG\tSERVO 9 1000 2000"), 0.1)
    assert logs(decode(board.poll(0.1)), LogLevel.ERROR) == ["unable to configure servo: 9"]
    assert board.state is BoardState.READY and board.targets() == {}
    board.feed(frame("POS\t0 1500"), 0.2)
    assert logs(decode(board.poll(0.2)), LogLevel.ERROR) == [
        "Invalid position requested for 0: 1500 (valid is: 0 - 0)"
    ]
    assert of(decode(board.poll(1.5)), Init)


def test_version_3_refuses_dynamixel() -> None:
    board = SimBoard(SimOptions(board_version=3))
    board.open(0.0)
    board.feed(CONFIG, 0.1)
    msgs = decode(board.poll(0.1))
    assert not of(msgs, Ready)
    assert logs(msgs, LogLevel.ERROR) == ["unknown motor type: DYNAMIXEL"]


def test_pos_before_ready_is_dropped_with_warning() -> None:
    board = SimBoard()
    board.open(0.0)
    board.feed(frame("POS\t0 1500"), 0.1)
    assert logs(decode(board.poll(0.1)), LogLevel.WARNING) == [
        "dropping position message because we haven't been told it's safe"
    ]


def test_out_of_range_stops_the_frame_after_the_fields_before_it_moved() -> None:
    board = ready_board()
    board.feed(frame("POS\t1 1000\t0 2500\t1 1100"), 0.1)
    assert logs(decode(board.poll(0.1))) == [
        "Invalid position requested for 0: 2500 (valid is: 1000 - 2000)",
        "rejecting POS frame: requestServoPosition(0, 2500) failed",
        "message handler failed! type: POS",
    ]
    assert board.targets() == {"0": 1500, "1": 1000, "D5": 2000}
    assert board.stats()["POS_PROC"] == 0


@pytest.mark.parametrize(
    ("pin", "words"),
    [
        ("3", ["Invalid position requested for 3: 1500 (valid is: 0 - 0)",
               "rejecting POS frame: requestServoPosition(3, 1500) failed"]),
        ("D9", ["Dynamixel ID 9 not found in motor map",
                "rejecting POS frame: requestDynamixelPosition(9, 1500) failed"]),
        ("D5", ["Dynamixel 5 position 4000 out of range [1000-3000]",
                "rejecting POS frame: requestDynamixelPosition(5, 4000) failed"]),
        ("D300", ["rejecting POS frame: Dynamixel ID 300 out of range [1-253]"]),
        ("X1", ["Invalid motor ID: X1", "Invalid motor ID: X1",
                "rejecting POS frame: requestServoPosition(X1, 1500) failed"]),
    ],
)  # fmt: skip
def test_unconfigured_or_unknown_pin_stops_the_frame(pin: str, words: list[str]) -> None:
    board = ready_board()
    value = 4000 if pin == "D5" else 1500
    board.feed(raw_line(f"POS\t0 1200\t{pin} {value}"), 0.1)
    assert logs(decode(board.poll(0.1))) == [*words, "message handler failed! type: POS"]
    assert board.targets()["0"] == 1200


def test_an_unconfigured_pin_takes_0_and_a_pin_is_its_first_character() -> None:
    board = ready_board()
    board.feed(frame("POS\t3 0\t12 1200\t0 0x5dc"), 0.1)  # 3 is 0-0; 12 is motor 1; hex
    assert logs(decode(board.poll(0.1)), LogLevel.INFO) == [
        "We've received our first frame from the controller!"
    ]
    assert board.targets() == {"0": 1500, "1": 1200, "D5": 2000}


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


def test_estop_halts_until_a_power_cycle_not_a_reopen() -> None:
    board = ready_board()
    board.feed(frame("ESTOP\t1"), 1.0)
    assert logs(decode(board.poll(1.0)), LogLevel.FATAL) == [
        "EMERGENCY STOP ACTIVATED - powering down all motors",
        "emergency stop complete - system waiting for power cycle",
    ]
    board.feed(frame("PING\t1") + b"\x07" + CONFIG + frame("POS\t0 1500"), 2.0)
    msgs = decode(board.poll(11.0))
    assert not of(msgs, Pong) and not of(msgs, Ready)
    assert logs(msgs) == [
        "We heard the bell! The incoming buffer has been reset!",
        "system in emergency stop state - waiting for power cycle",
        "system in emergency stop state - waiting for power cycle",
    ]
    board.close(12.0)
    board.open(13.0)
    board.feed(frame("PING\t1") + CONFIG, 13.5)
    msgs = decode(board.poll(16.5))
    assert not of(msgs, Pong) and not of(msgs, Ready) and len(of(msgs, Init)) == 3
    assert logs(msgs, LogLevel.WARNING) == [
        "system in emergency stop state - waiting for power cycle"  # at 16, in step since 1
    ]
    assert board.state is BoardState.ESTOP and board.stats()["S_PARSE"] == 2  # CONFIG, ESTOP
    board.power_cycle(20.0)
    assert board.state is BoardState.WAITING_CONFIG and board.targets() == {}
    assert board.stats()["S_PARSE"] == 0
    board.feed(frame("PING\t1"), 20.25)
    assert of(decode(board.poll(20.25)), Pong) == [Pong(250)]  # board time restarted
    assert of(decode(board.poll(21.0)), Init) == [Init(4)]
    board.feed(CONFIG, 21.1)
    assert of(decode(board.poll(21.1)), Ready)


def test_estop_while_waiting_for_config_keeps_sending_init() -> None:
    board = SimBoard()
    board.open(0.0)
    board.feed(frame("ESTOP\t1"), 0.5)
    msgs = decode(board.poll(3.0))
    assert len(of(msgs, Init)) == 3 and board.halted


def test_version_2_estop_cannot_cut_the_motor_power() -> None:
    board = SimBoard(SimOptions(board_version=2))
    board.open(0.0)
    board.feed(frame("ESTOP\t1"), 0.5)
    assert logs(decode(board.poll(0.5)), LogLevel.FATAL) == [
        "EMERGENCY STOP ACTIVATED - powering down all motors",
        "CC_VER2 hardware detected - cannot power off motors, manual power disconnect required",
        "emergency stop complete - system waiting for power cycle",
    ]


def test_bell_drops_partial_line() -> None:
    board = ready_board()
    board.feed(b"POS\t0 15" + b"\x07" + frame("PING\t5"), 0.1)
    msgs = decode(board.poll(0.1))
    assert logs(msgs, LogLevel.INFO) == ["We heard the bell! The incoming buffer has been reset!"]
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


def test_crlf_accepted_but_the_cr_counts_toward_255() -> None:
    board = ready_board()
    board.feed(frame("PING\t7")[:-1] + b"\r\n" + line_of_length(254) + b"\r\n", 0.1)
    assert len(of(decode(board.poll(0.1)), Pong)) == 2
    board.feed(line_of_length(255) + b"\r\n", 0.2)
    assert logs(decode(board.poll(0.2))) == ["discarding over-length input line from sender"]


def test_blank_line_skipped_with_warning_but_a_lone_cr_fails_to_parse() -> None:
    board = ready_board(dsense_period=10.0)
    board.feed(b"\n\n", 0.1)
    assert logs(decode(board.poll(0.1))) == ["skipping blank input line from sender"] * 2
    board.feed(b"\r\n", 0.2)
    assert board.poll(0.2) == (
        b"LOG\t200\t[W]\tnot enough tokens in message: \r\n"
        b"LOG\t200\t[E]\tunable to parse incoming message: \r\n"
    )
    assert board.stats()["F_PARSE"] == 1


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
    assert logs(decode(board.poll(0.1)), LogLevel.ERROR) == [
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


def test_unparseable_lines_quote_the_raw_bytes() -> None:
    board = ready_board(dsense_period=10.0)
    board.feed(b"garb\xe9ge\n", 0.1)
    assert board.poll(0.1) == (
        b"LOG\t100\t[W]\tnot enough tokens in message: garb\xe9ge\n"
        b"LOG\t100\t[E]\tunable to parse incoming message: garb\xe9ge\n"
    )
    board.feed(b"PING\t1\tCS\n", 0.2)  # no number after a space: no warning first
    assert board.poll(0.2) == b"LOG\t200\t[E]\tunable to parse incoming message: PING\t1\tCS\n"
    assert board.stats()["F_PARSE"] == 2 and board.stats()["S_PARSE"] == 1


def test_checksum_failure_counts_in_s_parse_and_unknown_types_are_silent() -> None:
    board = ready_board()
    board.feed(b"HELLO\tCS 1\n" + raw_line("WIBBLE\t1"), 0.1)
    assert logs(decode(board.poll(0.1))) == [f"checksum mismatch: 1 != {checksum('HELLO')}"]
    stats = board.stats()
    assert (stats["S_PARSE"], stats["CHKFAIL"], stats["F_PARSE"]) == (3, 1, 0)


def test_checksum_is_read_as_stringtou16_reads_it() -> None:
    board = ready_board()
    body = "PING\t1"
    board.feed(f"{body}\tCS {hex(checksum(body))}junk\n".encode(), 0.1)  # hex, trailing junk
    assert of(decode(board.poll(0.1)), Pong)
    board.feed(b"PING\t1\tCS 70000\n", 0.2)
    assert logs(decode(board.poll(0.2))) == [
        'Failed to convert string to u16: "70000"',
        f"checksum mismatch: 0 != {checksum(body)}",
    ]


def test_close_keeps_the_map_but_the_next_open_is_not_safe_to_run() -> None:
    board = ready_board()
    board.feed(frame("POS\t0 1200"), 0.5)
    board.close(1.0)
    assert board.poll(5.0) == b"" and board.state is BoardState.CLOSED
    assert board.targets()["0"] == 1200 and board.body.powered and not board.body.torque
    board.open(6.0)
    assert of(decode(board.poll(7.0)), Init) == [Init(4)]
    board.feed(frame("POS\t0 1500"), 7.1)
    assert "dropping position message" in logs(decode(board.poll(7.1)))[0]
    board.feed(CONFIG + frame("POS\t0 1500"), 7.2)
    assert (
        logs(decode(board.poll(7.2)))[-1] == "We've received our first frame from the controller!"
    )


def test_stats_counters_are_true() -> None:
    board = SimBoard(SimOptions(stats_period=10.0))
    board.open(0.0)
    board.feed(CONFIG, 0.01)
    out = board.poll(0.01)
    sent = [frame("POS\t0 1500"), frame("PING\t1"), b"PING\t1\tCS 2\n", b"junk\n", b"\n"]
    for data in sent:
        board.feed(data, 1.0)
    out += board.poll(9.99)
    last = board.poll(10.0)
    out += last[: last.index(b"STATS")]
    stats = of(decode(last), Stats)[0].values
    assert stats["USB_CRECV"] == len(CONFIG) + sum(map(len, sent))
    assert stats["USB_MRECV"] == 6
    assert (stats["S_PARSE"], stats["F_PARSE"], stats["CHKFAIL"], stats["POS_PROC"]) == (4, 1, 1, 1)
    assert stats["USB_SENT"] == out.count(b"\n")
    assert isinstance(stats["TEMP"], float)
    assert "UP_HRS" not in stats and "DXL_TO" in stats


def test_telemetry_periods_and_shape() -> None:
    board = ready_board()
    msgs = decode(board.poll(2.0))
    assert not [m for m in msgs if isinstance(m, BadLine)]
    assert len(of(msgs, BoardSensors)) == 2
    assert not of(msgs, MotorSensors)  # version 4: no sensed PWM positions
    dsense = of(msgs, DynamixelSensors)
    assert len(dsense) == 10 and dsense[0].servos["D5"].online is True
    assert set(of(msgs, BoardSensors)[0].rails) == {"VBUS", "MP_IN", "3V3"}


def test_version_2_boards_add_a_5v_rail_and_sense_all_eight_motors() -> None:
    board = SimBoard(SimOptions(board_version=2))
    board.open(0.0)
    msgs = decode(board.poll(1.0))
    assert of(msgs, Init) == [Init(2)]
    assert set(of(msgs, BoardSensors)[0].rails) == {"VBUS", "MP_IN", "3V3", "5V"}
    assert list(of(msgs, MotorSensors)[0].motors) == [f"M{n}" for n in range(8)]
    v3 = SimBoard(SimOptions(board_version=3))
    v3.open(0.0)
    msgs = decode(v3.poll(1.0))
    assert set(of(msgs, BoardSensors)[0].rails) == {"VBUS", "MP_IN", "3V3"}
    assert not of(msgs, MotorSensors) and not of(msgs, DynamixelSensors)
    assert "DXL_TX" not in v3.stats()


def test_positions_follow_with_lag_and_load_rises_while_moving() -> None:
    board = ready_board(dsense_period=0.05)
    board.poll(1.0)
    board.feed(frame("POS\t0 1900\tD5 2900"), 1.0)
    early = decode(board.poll(1.06))
    m0 = board.body.pwm[0].position
    d5 = of(early, DynamixelSensors)[-1].servos["D5"]
    assert 1500 < m0 < 1900 and 2000 < d5.position < 2900  # moving, not there yet
    assert d5.load > 200
    late = decode(board.poll(3.0))
    assert abs(board.body.pwm[0].position - 1900) <= 2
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
    assert of(decode(board.poll(2.5)), Init) == []
    assert of(decode(board.poll(3.0)), Init) == [Init(4)]  # one timer period after the reset
    assert board.stats()["POS_PROC"] == 0  # a reboot zeroes its counters
    board.feed(frame("PING\t1"), 3.5)
    assert of(decode(board.poll(3.5)), Pong) == [Pong(1500)]  # and its clock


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
    assert len(board.poll(0.5).split(b"\n")[0]) == len(b"PONG\t500") - 1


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
    with pytest.raises(ValueError, match="board-version must be 3 or 4"):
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


def test_pong_counts_from_power_on_not_from_open() -> None:
    board = SimBoard()
    board.power_on(0.0)
    board.open(5.0)
    board.feed(frame("PING\t1734200000"), 5.5)
    msgs = decode(board.poll(5.5))
    assert msgs[-2:] == [
        Pong(5500),
        Log(5500, LogLevel.DEBUG, "received ping with time: 1734200000"),
    ]
    board.feed(frame("PING"), 5.6)  # no time: the firmware prints the checksum field
    assert logs(decode(board.poll(5.6)))[-1] == f"received ping with time: CS {checksum('PING')}"


def test_string_to_u16_as_the_firmware_reads_it() -> None:
    warned: list[str] = []

    def say(level: str, message: str) -> None:
        warned.append(f"{level} {message}")

    assert [to_u16(t, say) for t in ("1500", " 42x", "0x5DC", "+7", "0")] == [1500, 42, 1500, 7, 0]
    assert warned == []
    assert [to_u16(t, say) for t in ("70000", "-5", "abc")] == [0, 0, 0]
    assert warned == [f'W Failed to convert string to u16: "{t}"' for t in ("70000", "-5", "abc")]


def test_more_than_16_dynamixels_are_refused() -> None:
    # Not reachable on the wire: 17 DYNAMIXEL fields never fit in a 255-character line.
    said: list[str] = []
    body = Body(random.Random(0))
    fields = tuple(f"DYNAMIXEL {i} 0 4095 100" for i in range(1, 18))
    assert not configure(fields, 4, body, lambda level, m: said.append(m))
    assert len(body.dxl) == 16
    assert said[-2:] == [
        "Dynamixel motor map full (16 max)",
        "unable to configure Dynamixel servo: 17",
    ]


def test_estop_reminder_comes_every_5_seconds_by_default() -> None:
    board = ready_board()
    board.feed(frame("ESTOP\t1"), 1.0)
    board.poll(1.0)
    assert logs(decode(board.poll(5.99))) == []
    assert logs(decode(board.poll(6.0))) == [
        "system in emergency stop state - waiting for power cycle"
    ]


def test_power_cycle_uses_the_board_clock_when_given_no_time() -> None:
    board = ready_board()
    board.clock = lambda: 50.0
    board.power_cycle()
    assert board.board_ms(50.25) == 250 and board.power_cycles == 1


def test_a_resent_config_releases_the_dynamixels_until_the_port_closes() -> None:
    # The firmware's resetDynamixelMotorMap: torque off first, and back only with a
    # connection's first frame; after frames on this connection, not before a reopen.
    board = ready_board()
    board.feed(frame("POS\t0 1500\t1 1300\tD5 2000"), 0.02)
    assert board.body.torque
    board.poll(0.02)
    board.feed(CONFIG, 0.03)
    said = logs(decode(board.poll(0.03)), LogLevel.INFO)
    assert said[:2] == [
        "disabling torque on 1 Dynamixel servos",
        "torque disabled on all 1 Dynamixel servos",
    ]
    board.feed(frame("POS\t0 1500\t1 1300\tD5 2000"), 0.04)
    assert board.state is BoardState.READY and not board.body.torque, "READY, and limp"
    board.close(0.05)
    board.open(0.5)
    board.feed(CONFIG, 0.6)
    board.feed(frame("POS\t0 1500\t1 1300\tD5 2000"), 0.61)
    assert board.body.torque, "a new connection's first frame"


def test_a_config_with_no_dynamixels_configured_says_nothing_of_torque() -> None:
    board = SimBoard()
    board.open(0.0)
    board.feed(CONFIG, 0.01)
    assert not [m for m in logs(decode(board.poll(0.01))) if "torque" in m]


def test_a_reset_request_asks_again_on_the_open_port_and_keeps_the_rest() -> None:
    board = ready_board(init_period=0.5)
    board.feed(frame("POS\t0 1500\t1 1300\tD5 2000"), 0.02)
    board.poll(0.1)
    board.inject("reset_request", 1.0)
    assert board.state is BoardState.WAITING_CONFIG and board.body.torque and board.first_frame
    msgs = decode(board.poll(1.5))
    assert of(msgs, Init) == [Init(4)], "one timer period after the request"
    assert "Controller reset request received" in logs(msgs, LogLevel.INFO)
    assert board.board_ms(1.5) == 1500, "the clock goes on: no power cycle"
    board.inject("reset_request", 1.6)  # still configuring: nothing to do
    assert "doing nothing since we're in the configuring state" in logs(decode(board.poll(1.6)))
    assert SimOptions(reset_request_after=2.0).reset_request_after == 2.0


def test_log_level_leaves_out_the_lower_levels() -> None:
    board = SimBoard(SimOptions(log_level="info", init_delay=0.05))
    board.open(0.0)
    msgs = decode(board.poll(0.05))
    assert of(msgs, Init) == [Init(4)] and logs(msgs) == [], "no [D] lines at info"
    board.feed(CONFIG, 0.1)
    assert logs(decode(board.poll(0.1)))[-1] == (
        "We've received a valid configuration from the controller!"
    )
    assert options_from_query("log-level=WARNING").log_level == "warning"
    with pytest.raises(ValueError, match="log-level must be one of"):
        SimOptions(log_level="loud")
