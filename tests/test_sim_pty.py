"""The simulator over a real pty with real pyserial: every firmware rule and every fault."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import pytest
import serial
import simfixtures
from simfixtures import CONFIG, PortReader, handshake, open_port, wait_until

from creature_tui.protocol import checksum, frame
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
from creature_tui.sim import BoardState, PtyBoardServer

pytestmark = pytest.mark.usefixtures("no_leaks")
connect = simfixtures.connect  # fixtures, shared with the other sim test modules
make_server = simfixtures.make_server

Connect = Callable[..., PortReader]


def server_of(reader: PortReader) -> PtyBoardServer:
    assert reader.server is not None
    return reader.server


def test_init_repeats_until_config_then_ready(connect: Connect) -> None:
    reader = connect(init_period=0.1)
    reader.wait_for(lambda ms: ms.count(Init(4)) >= 3)
    reader.port.write(b"\x07" + CONFIG)
    log = reader.wait_log("We've received a valid configuration from the controller!")
    assert log.level is LogLevel.INFO
    reader.wait_for(lambda ms: Ready() in ms)
    inits = reader.count(Init)
    reader.drain(0.4)
    assert reader.count(Init) == inits  # no INIT once configured


def test_slave_is_raw(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(b"\x07")  # would be eaten or echoed by a cooked tty
    reader.wait_log("We heard the bell!")
    assert b"\r\n" not in reader.raw  # no \n -> \r\n mapping
    assert server_of(reader).board.received_lines()[0].startswith(b"CONFIG")


def test_pos_before_ready_dropped(connect: Connect) -> None:
    reader = connect()
    reader.wait_for(lambda ms: Init(4) in ms)
    reader.port.write(frame("POS\t0 1500"))
    log = reader.wait_log("dropping position message because we haven't been told it's safe")
    assert log.level is LogLevel.WARNING


def test_pos_out_of_range_stops_the_frame_there(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(frame("POS\t1 1000\t0 2500"))
    log = reader.wait_log("Invalid position requested for 0: 2500 (valid is: 1000 - 2000)")
    assert log.level is LogLevel.ERROR
    board = server_of(reader).board
    assert board.stats()["POS_PROC"] == 0
    assert board.targets()["1"] == 1000  # the field before the bad one has moved
    reader.port.write(frame("POS\t0 1900\tD5 2500"))
    reader.wait_log("We've received our first frame from the controller!")
    reader.wait_for(
        lambda ms: any(
            isinstance(m, DynamixelSensors) and m.servos["D5"].position > 2400 for m in ms
        )
    )


def test_ping_pong(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(frame("PING\t1734200000"))
    reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    assert reader.of(Pong)[0].board_ms is not None


@pytest.mark.parametrize("use_inotify", [True, False], ids=["inotify", "pollhup"])
def test_estop_latches_until_power_cycle(connect: Connect, use_inotify: bool) -> None:
    reader = connect(estop_warn_period=0.2, use_inotify=use_inotify)
    handshake(reader)
    reader.port.write(frame("ESTOP\t1"))
    reader.wait_log("emergency stop complete - system waiting for power cycle")
    fatal = [m.message for m in reader.of(Log) if m.level is LogLevel.FATAL]
    assert fatal[0] == "EMERGENCY STOP ACTIVATED - powering down all motors"
    reader.port.write(frame("PING\t1") + b"\x07" + CONFIG)
    reader.wait_log("system in emergency stop state - waiting for power cycle")
    reader.drain(0.2)
    assert not reader.of(Pong) and reader.count(Ready) == 1
    server = server_of(reader)
    reader.port.close()
    wait_until(lambda: not server.client_connected)
    reader.port.open()
    again = PortReader(reader.port, server)
    again.wait_for(lambda ms: Init(4) in ms)
    again.port.write(frame("PING\t1"))
    again.wait_log("system in emergency stop state")
    assert not again.of(Pong)  # still halted: a reopen is not a power cycle
    server.board.power_cycle()
    after = PortReader(reader.port, server)
    handshake(after)
    after.port.write(frame("PING\t1"))
    after.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))


def test_bell_drops_partial_line(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(b"POS\t0 15")
    time.sleep(0.02)  # the partial line reaches the board on its own
    reader.port.write(b"\x07" + frame("PING\t2"))
    reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    bells = [
        m
        for m in reader.of(Log)
        if m.message == "We heard the bell! The incoming buffer has been reset!"
    ]
    assert len(bells) == 2
    assert server_of(reader).board.stats()["F_PARSE"] == 0


def line_of_length(n: int) -> bytes:
    for k in range(1, 400):
        body = "\t".join(["PING", *(["9" * 30] * (k // 30)), *(["9" * (k % 30)] if k % 30 else [])])
        line = f"{body}\tCS {checksum(body)}"
        if len(line) == n:
            return line.encode()
    raise AssertionError(n)


def test_line_limit_255(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(line_of_length(256) + b"\n")
    reader.wait_log("discarding over-length input line from sender")
    reader.port.write(line_of_length(254) + b"\r\n")  # the \r counts: 255 in all
    reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    assert server_of(reader).board.stats()["IN_DROP"] == 1


def test_crlf_and_blank_line(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(b"\n" + frame("PING\t3")[:-1] + b"\r\n")
    reader.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    assert reader.wait_log("skipping blank input line from sender").level is LogLevel.WARNING


def test_checksum_mismatch_warning(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(b"PING\t1\tCS 1\n")
    want = checksum("PING\t1")
    assert reader.wait_log(f"checksum mismatch: 1 != {want}").level is LogLevel.WARNING
    assert server_of(reader).board.stats()["CHKFAIL"] == 1


def test_unparseable_line(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(b"hello there\n")
    assert reader.wait_log("unable to parse incoming message: hello there").level is LogLevel.ERROR


@pytest.mark.parametrize("use_inotify", [True, False], ids=["inotify", "pollhup"])
def test_close_forgets_config(connect: Connect, use_inotify: bool) -> None:
    reader = connect(use_inotify=use_inotify)
    handshake(reader)
    server = server_of(reader)
    assert server.board.state is BoardState.READY
    reader.port.close()
    wait_until(lambda: server.board.state is BoardState.CLOSED)
    reader.port.open()
    again = PortReader(reader.port, server)
    again.wait_for(lambda ms: Init(4) in ms)
    again.port.write(frame("POS\t0 1500"))
    again.wait_log("dropping position message")
    assert not [m for m in again.messages if isinstance(m, (MotorSensors, Ready))]
    assert server.connections == 2


def test_immediate_reopen_gets_a_fresh_handshake(connect: Connect) -> None:
    """A reconnect (close, then open at once) never shows POLLHUP; inotify still sees it."""
    reader = connect()
    handshake(reader)
    server = server_of(reader)
    reader.port.close()
    reader.port.open()
    again = PortReader(reader.port, server)
    again.wait_for(lambda ms: Init(4) in ms)
    assert server.connections == 2
    handshake(again)


def test_two_clients_board_stays_open_until_last_closes(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    server = server_of(reader)
    second = open_port(server.path)
    second.close()
    time.sleep(0.1)
    assert server.board.state is BoardState.READY
    reader.port.close()
    wait_until(lambda: server.board.state is BoardState.CLOSED)


def test_version_3_refuses_dynamixel(connect: Connect) -> None:
    reader = connect(board_version=3)
    reader.wait_for(lambda ms: Init(3) in ms)
    reader.port.write(CONFIG)
    reader.wait_log("unknown motor type: DYNAMIXEL")
    reader.port.write(frame("CONFIG\tSERVO 0 1000 2000"))
    reader.wait_for(lambda ms: Ready() in ms)


def test_telemetry_and_true_stats(connect: Connect) -> None:
    reader = connect(stats_period=0.5, bsense_period=0.2)
    handshake(reader)
    reader.port.write(frame("POS\t0 1500"))
    reader.wait_for(lambda ms: any(isinstance(m, Stats) and m.values["POS_PROC"] == 1 for m in ms))
    stats = next(m for m in reader.of(Stats) if m.values["POS_PROC"] == 1).values
    assert stats["USB_CRECV"] == 1 + len(CONFIG) + len(frame("POS\t0 1500"))
    assert stats["S_PARSE"] == 2 and stats["F_PARSE"] == 0
    assert reader.of(BoardSensors) and reader.of(DynamixelSensors)
    assert not reader.of(MotorSensors)  # a version 4 board senses no PWM motors
    assert not reader.of(BadLine)


def test_fault_garble_and_drop(connect: Connect) -> None:
    reader = connect(garble_rate=0.3, drop_rate=0.005, dsense_period=0.02)
    reader.wait_for(lambda ms: ms)
    reader.port.write(b"\x07" + CONFIG)  # its READY may be garbled too: do not wait for it
    reader.wait_for(lambda ms: sum(isinstance(m, BadLine) for m in ms) >= 5)


def test_fault_overlong_line(connect: Connect) -> None:
    reader = connect(overlong_after=0.1)
    reader.wait_for(lambda ms: any(isinstance(m, Log) and len(m.message) > 4096 for m in ms))
    longest = max(len(line) for line in bytes(reader.raw).split(b"\n"))
    assert longest > 4096


def test_fault_reset(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    inits = reader.count(Init)
    server_of(reader).board.inject("reset")
    reader.wait_for(lambda ms: sum(isinstance(m, Init) for m in ms) > inits)
    reader.port.write(frame("POS\t0 1500"))
    reader.wait_log("dropping position message")


def test_fault_silent(connect: Connect) -> None:
    reader = connect(silent_after=0.3)
    reader.wait_for(lambda ms: Init(4) in ms)
    time.sleep(0.4)
    reader.drain(0.1)
    before = len(reader.raw)
    reader.port.write(frame("PING\t1"))
    reader.drain(1.2)
    assert len(reader.raw) == before


def test_fault_hangup(connect: Connect) -> None:
    reader = connect(hangup_after=0.2)
    reader.wait_for(lambda ms: Init(4) in ms)
    # As on a real unplug: read() raises SerialException, in_waiting a bare OSError (EIO).
    with pytest.raises((serial.SerialException, OSError)):
        end = time.monotonic() + 5
        while time.monotonic() < end:
            reader.pump()
    wait_until(lambda: not server_of(reader).running)


def test_fault_dynamixel_offline(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    server_of(reader).board.inject("dxl_offline")

    def offline(m: object) -> bool:
        return isinstance(m, DynamixelSensors) and m.servos["D5"].online is False

    reader.wait_for(lambda ms: any(offline(m) for m in ms))
    off = next(m for m in reader.messages if offline(m)).servos["D5"]  # type: ignore[attr-defined]
    assert (off.temperature_f, off.load, off.voltage_mv, off.position) == (0, 0, 0, 0)


def test_fault_overpower_and_overheat_by_time(connect: Connect) -> None:
    reader = connect(overpower_after=0.1, overheat_after=0.1, bsense_period=0.1)
    reader.wait_for(
        lambda ms: any(
            isinstance(m, BoardSensors) and m.temperature > 200 and m.rails["MP_IN"][2] > 30
            for m in ms
        )
    )


def test_flood(connect: Connect) -> None:
    reader = connect(flood=2000.0)
    handshake(reader)
    start = len(reader.messages)
    t0 = time.monotonic()
    reader.wait_for(lambda ms: len(ms) - start >= 1000)
    assert time.monotonic() - t0 < 4.0  # 1000 lines at 2000/s: about half a second


def test_timing_log(connect: Connect, tmp_path: object) -> None:
    path = os.path.join(str(tmp_path), "timing.tsv")
    reader = connect(timing_log=path)
    before = time.monotonic_ns()
    handshake(reader)
    reader.port.write(frame("POS\t0 1500") + frame("ESTOP\t1"))
    reader.wait_log("emergency stop complete")
    server_of(reader).stop()
    with open(path) as f:
        rows = [line.split("\t") for line in f.read().splitlines()]
    assert [kind for _, kind in rows] == ["BELL", "CONFIG", "POS", "ESTOP"]
    stamps = [int(ns) for ns, _ in rows]
    assert before <= stamps[0] <= stamps[-1] <= time.monotonic_ns()


def test_out_drop_when_host_does_not_read(make_server: Callable[..., PtyBoardServer]) -> None:
    server = make_server(flood=50000.0)
    port = open_port(server.path)
    try:
        wait_until(lambda: server.board.stats()["OUT_DROP"] > 0, timeout=10)
    finally:
        port.close()
