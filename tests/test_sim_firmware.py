"""The simulator behaves as the real firmware does (issue 15): one test per rule, over a pty."""

from __future__ import annotations

import re
import threading
import time
from collections.abc import Callable

import pytest
import simfixtures
from simfixtures import CONFIG, PortReader, handshake, wait_until
from test_sim_pty import line_of_length

from creature_tui.protocol import checksum, frame
from creature_tui.protocol.messages import Init, Pong, Ready
from creature_tui.sim import BoardState, PtyBoardServer

pytestmark = pytest.mark.usefixtures("no_leaks")
connect = simfixtures.connect  # fixtures, shared with the other sim test modules
make_server = simfixtures.make_server
Connect = Callable[..., PortReader]

ACTIVATED = b"EMERGENCY STOP ACTIVATED - powering down all motors"
COMPLETE = b"emergency stop complete - system waiting for power cycle"
WAITING = b"system in emergency stop state - waiting for power cycle"


def raw_line(body: str) -> bytes:
    """`body\\tCS n\\n` without the encoder's checks, for lines the encoder would refuse."""
    return f"{body}\tCS {checksum(body)}\n".encode("latin-1")


def lines(reader: PortReader) -> list[bytes]:
    return bytes(reader.raw).split(b"\n")[:-1]


def logs(reader: PortReader, level: bytes | None = None) -> list[bytes]:
    """Every LOG message the board sent, as raw bytes (`level` b"W" keeps only warnings)."""
    out = []
    for line in lines(reader):
        parts = line.split(b"\t", 3)
        if parts[0] == b"LOG" and len(parts) == 4 and level in (None, parts[2][1:2]):
            out.append(parts[3])
    return out


def wait_raw(reader: PortReader, needle: bytes, count: int = 1) -> None:
    end = time.monotonic() + simfixtures.TIMEOUT_S
    while bytes(reader.raw).count(needle) < count:
        if time.monotonic() > end:
            raise AssertionError(
                f"timed out waiting for {needle!r}; got {bytes(reader.raw)[-400:]!r}"
            )
        reader.pump()


def server_of(reader: PortReader) -> PtyBoardServer:
    assert reader.server is not None
    return reader.server


def sent_and_answered(reader: PortReader, line: bytes) -> None:
    """Send `line`, then a PING: once its PONG is back, the board has handled `line`."""
    pongs = reader.count(Pong)
    reader.port.write(line + frame("PING\t1"))
    reader.wait_for(lambda ms: sum(isinstance(m, Pong) for m in ms) > pongs)


# ---------------------------------------------------------------- 1: ESTOP is final
def estopped(connect: Connect, **options: object) -> PortReader:
    reader = connect(estop_warn_period=0.2, **options)
    handshake(reader)
    reader.port.write(frame("POS\t0 1500"))
    wait_raw(reader, b"We've received our first frame")
    reader.port.write(frame("ESTOP\t1"))
    wait_raw(reader, COMPLETE)
    return reader


def test_estop_logs_the_firmware_words_and_halts_every_message(connect: Connect) -> None:
    reader = estopped(connect)
    assert logs(reader, b"F")[-2:] == [ACTIVATED, COMPLETE]
    board = server_of(reader).board
    targets, pos_proc = board.targets(), board.stats()["POS_PROC"]
    reader.port.write(frame("PING\t1") + CONFIG + frame("POS\t0 1900"))
    wait_raw(reader, b"[W]\t" + WAITING, 2)  # every estop-warn-period
    assert not reader.of(Pong) and reader.count(Ready) == 1
    assert board.targets() == targets and board.stats()["POS_PROC"] == pos_proc
    assert board.state is BoardState.ESTOP and board.halted


def test_estop_framing_logs_still_come(connect: Connect) -> None:
    reader = estopped(connect)
    reader.port.write(b"\x07" + b"x" * 300 + b"\n" + b"\n")
    for text in (
        b"[I]\tWe heard the bell! The incoming buffer has been reset!",
        b"[W]\tdiscarding over-length input line from sender",
        b"[W]\tskipping blank input line from sender",
    ):
        wait_raw(reader, text)


@pytest.mark.parametrize("use_inotify", [True, False], ids=["inotify", "pollhup"])
def test_reopening_the_port_does_not_clear_estop(connect: Connect, use_inotify: bool) -> None:
    reader = estopped(connect, init_period=0.1, use_inotify=use_inotify)
    server = server_of(reader)
    reader.port.close()
    wait_until(lambda: not server.client_connected)
    reader.port.open()
    again = PortReader(reader.port, server)
    again.wait_for(lambda ms: ms.count(Init(4)) >= 2)  # INIT still comes, every period
    again.port.write(b"\x07" + CONFIG + frame("PING\t1"))
    wait_raw(again, WAITING)
    again.wait_for(lambda ms: ms.count(Init(4)) >= 4)  # CONFIG is never answered
    assert not again.of(Ready) and not again.of(Pong)
    assert server.board.state is BoardState.ESTOP


def test_power_cycle_from_another_thread_brings_the_board_back(connect: Connect) -> None:
    reader = estopped(connect)
    board = server_of(reader).board
    cycler = threading.Thread(target=board.power_cycle)
    cycler.start()
    cycler.join()
    assert board.state is BoardState.WAITING_CONFIG and not board.halted
    assert board.targets() == {}  # the configuration is gone
    after = PortReader(reader.port, reader.server)
    after.wait_for(lambda ms: Init(4) in ms)  # INIT resumes on the port that stayed open
    after.port.write(b"\x07" + frame("PING\t1"))
    after.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    assert after.of(Pong)[-1].board_ms < 1000  # board time restarted near 0
    handshake(after)
    assert board.state is BoardState.READY and board.power_cycles == 1


def test_power_cycle_is_safe_while_the_host_streams_frames(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    board = server_of(reader).board
    stop = threading.Event()

    def cycle() -> None:
        while not stop.is_set():
            board.power_cycle()
            time.sleep(0.01)

    cycler = threading.Thread(target=cycle)
    cycler.start()
    try:
        for _ in range(30):
            reader.port.write(CONFIG + frame("POS\t0 1500") + frame("PING\t1"))
            reader.pump()
    finally:
        stop.set()
        cycler.join()
    assert server_of(reader).running and server_of(reader).error is None
    handshake(reader)


# ---------------------------------------------------------------- 2.1: INIT timing
def test_first_init_one_second_after_open(connect: Connect) -> None:
    opened = time.monotonic()
    reader = connect(init_delay=None)  # the firmware's delay: one 1000 ms timer period
    reader.wait_for(lambda ms: Init(4) in ms)
    first = time.monotonic() - opened
    assert 1.0 <= first < 1.5, first  # 1.0-1.1 s on the board; the slack is for a busy CI
    assert b"[D]\tsent init request" in bytes(reader.raw)


def test_init_every_period_and_a_rejected_config_restarts_the_timer(connect: Connect) -> None:
    # The same timer as above at a third of its period (the real 1 s is timed just above).
    period = 0.3
    opened = time.monotonic()
    reader = connect(init_delay=None, init_period=period)
    reader.wait_for(lambda ms: Init(4) in ms)
    first = time.monotonic() - opened
    assert period <= first < period + 0.4, first
    reader.wait_for(lambda ms: ms.count(Init(4)) >= 2)
    second = time.monotonic() - opened
    assert 0.9 * period <= second - first < period + 0.4
    time.sleep(period / 2)  # half way to the next INIT...
    rejected = time.monotonic()
    reader.port.write(frame("CONFIG\tSTEPPER 1"))  # ...a rejected CONFIG restarts the timer
    reader.wait_for(lambda ms: ms.count(Init(4)) >= 3)
    assert time.monotonic() - rejected >= 0.95 * period, "the timer was not restarted"


# ---------------------------------------------------------------- 2.2: close and open
def test_close_keeps_the_map_and_the_relay_but_drops_torque(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    reader.port.write(frame("POS\t0 1200\tD5 2000"))
    reader.wait_log("We've received our first frame")
    server = server_of(reader)
    board = server.board
    assert board.body.powered and board.body.torque
    reader.port.close()
    wait_until(lambda: board.state is BoardState.CLOSED)
    assert not board.safe_to_run and not board.body.torque  # Dynamixel torque off
    assert board.body.powered  # the PWM power relay stays on
    assert board.targets() == {"0": 1200, "1": 1300, "D5": 2000}  # the map is kept
    reader.port.open()
    again = PortReader(reader.port, server)
    again.port.write(frame("POS\t0 1500"))
    again.wait_log("dropping position message because we haven't been told it's safe")
    assert board.targets()["0"] == 1200 and board.state is BoardState.WAITING_CONFIG


# ---------------------------------------------------------------- 2.3: CONFIG
def test_config_accepts_what_the_firmware_accepts(connect: Connect) -> None:
    reader = connect()
    reader.wait_for(lambda ms: ms)
    # min > max, a pin read from its first character, extra values, velocity over 267
    reader.port.write(
        frame("CONFIG\tSERVO 0 2000 1000\tSERVO 17 1000 2000 9 9\tDYNAMIXEL 5 0 4095 300")
    )
    reader.wait_for(lambda ms: Ready() in ms)
    board = server_of(reader).board
    assert (board.body.pwm[0].min_us, board.body.pwm[0].max_us) == (2000, 1000)
    assert set(board.body.pwm) == {0, 1} and board.body.dxl[5].velocity == 267
    assert b"Profile Velocity 300 for Dynamixel 5 exceeds the maximum of 267, clamping" in logs(
        reader, b"W"
    )


@pytest.mark.parametrize(
    ("fields", "error"),
    [
        ("DYNAMIXEL 5 0 4095 100\tDYNAMIXEL 5 0 4095 100", b"Dynamixel ID 5 already configured"),
        ("SERVO 0 70000 2000", b"min_us can't be parsed to u16: 70000"),
        ("DYNAMIXEL 65536 0 4095 100", b"DYNAMIXEL id 0 out of range [1-253]"),
        ("DYNAMIXEL 261 0 4095 100", b"DYNAMIXEL id 261 out of range [1-253]"),  # not id 5
        ("DYNAMIXEL 5 4096 4095 100", b"DYNAMIXEL 5 min_position 4096 out of range [0-4095]"),
        ("DYNAMIXEL 5 0 5000 100", b"DYNAMIXEL 5 max_position 5000 out of range [0-4095]"),
        (
            "DYNAMIXEL 5 3000 1000 100",
            b"DYNAMIXEL 5 min_position 3000 greater than max_position 1000",
        ),
        ("SERVO 9 1000 2000", b"unable to configure servo: 9"),
        ("STEPPER 1 2 3", b"unknown motor type: STEPPER"),
    ],
)
def test_config_rejects_what_the_firmware_rejects(
    connect: Connect, fields: str, error: bytes
) -> None:
    reader = connect()
    reader.wait_for(lambda ms: ms)
    sent_and_answered(reader, frame(f"CONFIG\t{fields}"))
    assert error in logs(reader, b"E")
    assert b"message handler failed! type: CONFIG" in logs(reader, b"W")
    assert not reader.of(Ready) and server_of(reader).board.state is BoardState.WAITING_CONFIG
    if b"70000" in error:  # stringToU16 reads it as 0, and says so
        assert b'Failed to convert string to u16: "70000"' in logs(reader, b"W")


def test_bad_config_while_ready_keeps_safe_to_run(connect: Connect) -> None:
    reader = connect(init_period=0.1)
    handshake(reader)
    sent_and_answered(reader, frame("CONFIG\tSERVO 0 1000 2000\tSTEPPER 1"))
    board = server_of(reader).board
    assert board.state is BoardState.READY  # still safe to run
    inits = reader.count(Init)
    reader.wait_for(lambda ms: sum(isinstance(m, Init) for m in ms) > inits)  # INIT resumes
    sent_and_answered(reader, frame("POS\t0 1500"))  # configured before the bad field: moves
    sent_and_answered(reader, frame("POS\t1 1000"))  # after it: the map was reset
    assert board.targets() == {"0": 1500}
    assert b"Invalid position requested for 1: 1000 (valid is: 0 - 0)" in logs(reader, b"E")


# ---------------------------------------------------------------- 2.4: POS
def test_pos_is_not_atomic_and_names_the_bad_field(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    sent_and_answered(reader, frame("POS\t0 1200\tD5 2000\t1 5000\t0 1900"))
    board = server_of(reader).board
    assert board.targets() == {"0": 1200, "1": 1300, "D5": 2000}  # moved before the bad one
    assert logs(reader)[-4:-1] == [
        b"Invalid position requested for 1: 5000 (valid is: 800 - 1800)",
        b"rejecting POS frame: requestServoPosition(1, 5000) failed",
        b"message handler failed! type: POS",
    ]
    assert board.stats()["POS_PROC"] == 0


def test_empty_pos_is_accepted(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    sent_and_answered(reader, frame("POS"))
    assert server_of(reader).board.stats()["POS_PROC"] == 1
    assert b"We've received our first frame from the controller!" in logs(reader, b"I")


def test_pos_before_ready_is_dropped_and_counted(connect: Connect) -> None:
    reader = connect()
    reader.wait_for(lambda ms: ms)
    sent_and_answered(reader, frame("POS\t0 1500"))
    assert b"dropping position message because we haven't been told it's safe" in logs(reader, b"W")
    assert server_of(reader).board.stats()["POS_PROC"] == 1


# ---------------------------------------------------------------- 2.5: version 3
def test_version_3_knows_no_dynamixel(connect: Connect) -> None:
    reader = connect(board_version=3)
    reader.wait_for(lambda ms: Init(3) in ms)
    sent_and_answered(reader, frame("CONFIG\tSERVO 0 1000 2000\tDYNAMIXEL 5 0 4095 100"))
    assert b"unknown motor type: DYNAMIXEL" in logs(reader, b"E")
    handshake(reader, frame("CONFIG\tSERVO 0 1000 2000"))
    sent_and_answered(reader, frame("POS\tD5 2048"))
    assert logs(reader, b"W")[-4:] == [
        b"Invalid motor ID: D5",
        b"Invalid motor ID: D5",  # the firmware says it twice
        b"rejecting POS frame: requestServoPosition(D5, 2048) failed",
        b"message handler failed! type: POS",
    ]


# ---------------------------------------------------------------- 2.6: telemetry by version
STATS_ORDER = [
    "HEAP_FREE",
    "USB_CRECV",
    "USB_MRECV",
    "USB_SENT",
    "UART_CRECV",
    "UART_MRECV",
    "UART_SENT",
    "MP_RECV",
    "MP_SENT",
    "S_PARSE",
    "F_PARSE",
    "CHKFAIL",
    "OUT_DROP",
    "IN_DROP",
    "POS_PROC",
    "PWM_WRAPS",
    "TEMP",
]
DXL_STATS = ["DXL_TX", "DXL_RX", "DXL_ERR", "DXL_CRC", "DXL_TO"]
FLOAT = {2: r"\d+\.\d\d", 3: r"\d+\.\d\d\d", 1: r"\d+\.\d"}


@pytest.mark.parametrize("version", [2, 3, 4])
def test_telemetry_by_version(connect: Connect, version: int) -> None:
    reader = connect(board_version=version, bsense_period=0.1, msense_period=0.1,
                     dsense_period=0.1, stats_period=0.3)  # fmt: skip
    reader.wait_for(lambda ms: Init(version) in ms)
    handshake(reader, CONFIG if version == 4 else frame("CONFIG\tSERVO 0 1000 2000"))
    wait_raw(reader, b"STATS\t")
    reader.drain(0.15)
    kinds = {line.split(b"\t", 1)[0] for line in lines(reader)}
    assert (b"MSENSE" in kinds) == (version == 2)  # never on 3 or 4
    assert (b"DSENSE" in kinds) == (version == 4)
    f2, f3 = FLOAT[2], FLOAT[3]
    rails = ["VBUS", "MP_IN", "3V3", *(["5V"] if version == 2 else [])]
    bsense = rf"BSENSE\tTEMP {f2}" + "".join(rf"\t{r} {f3} {f3} {f3}" for r in rails)
    stats_names = STATS_ORDER + (DXL_STATS if version == 4 else [])
    for line in lines(reader):
        text = line.decode()
        if text.startswith("BSENSE"):
            assert re.fullmatch(bsense, text), text
        elif text.startswith("MSENSE"):
            motor = rf"\d+ {f2} {f2} {f2}"
            assert re.fullmatch("MSENSE" + "".join(rf"\tM{n} {motor}" for n in range(8)), text)
        elif text.startswith("DSENSE"):
            assert re.fullmatch(rf"DSENSE\tD5 {FLOAT[1]} -?\d+ \d+00 -?\d+ 1", text), text
        elif text.startswith("STATS"):
            fields = [f.split(" ") for f in text.split("\t")[1:]]
            assert [name for name, _ in fields] == stats_names  # no UP_HRS / MTR_HRS
            assert re.fullmatch(f2, dict(fields)["TEMP"])


# ---------------------------------------------------------------- 2.7: counters
def test_checksum_failure_counts_as_parsed_and_unknown_type_is_silent(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    board = server_of(reader).board
    before = board.stats()
    log_count = len(logs(reader))
    sent_and_answered(reader, raw_line("WIBBLE\t1 2"))
    assert len(logs(reader)) == log_count + 1  # only the PING's own debug line
    sent_and_answered(reader, b"PING\t1\tCS 1\n")
    after = board.stats()
    assert after["S_PARSE"] - before["S_PARSE"] == 4  # WIBBLE, PING, bad PING, PING
    assert (after["CHKFAIL"], after["F_PARSE"]) == (before["CHKFAIL"] + 1, before["F_PARSE"])


# ---------------------------------------------------------------- 2.8: debug logs, board time
def test_ping_debug_log_and_pong_counts_from_power_on(connect: Connect) -> None:
    reader = connect()
    started = time.monotonic()  # the board was powered on before this (the server's start)
    reader.wait_for(lambda ms: Init(4) in ms)
    reader.port.close()
    time.sleep(0.3)
    reader.port.open()
    again = PortReader(reader.port, reader.server)
    again.wait_for(lambda ms: ms)
    opened = time.monotonic()
    again.port.write(frame("PING\t1734200000"))
    again.wait_for(lambda ms: any(isinstance(m, Pong) for m in ms))
    pong = again.of(Pong)[0].board_ms
    assert pong is not None and pong >= (opened - started) * 1000 - 50  # not since the open
    wait_raw(again, b"[D]\treceived ping with time: 1734200000")
    raw = bytes(again.raw)
    assert raw.index(b"PONG\t") < raw.index(b"received ping with time")


def test_every_init_is_followed_by_its_debug_log(connect: Connect) -> None:
    reader = connect(init_period=0.1)
    reader.wait_for(lambda ms: ms.count(Init(4)) >= 3)
    wait_raw(reader, b"sent init request", 3)
    kinds = [line.split(b"\t")[0] + line.split(b"\t")[-1][-17:] for line in lines(reader)]
    inits = [i for i, k in enumerate(kinds) if k.startswith(b"INIT")]
    assert all(kinds[i + 1].endswith(b"sent init request") for i in inits if i + 1 < len(kinds))


# ---------------------------------------------------------------- 2.9: framing
def test_board_sends_bare_newlines(connect: Connect) -> None:
    reader = connect(bsense_period=0.1)
    handshake(reader)
    reader.drain(0.3)
    assert b"\r" not in bytes(reader.raw)


def test_a_lone_cr_fails_to_parse(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    sent_and_answered(reader, b"\r\n")
    assert b"unable to parse incoming message: \r" in logs(reader, b"E")
    assert server_of(reader).board.stats()["F_PARSE"] == 1


def test_255_characters_plus_cr_is_over_long(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    sent_and_answered(reader, line_of_length(254) + b"\r\n")  # 255 with its \r: accepted
    assert reader.count(Pong) == 2
    sent_and_answered(reader, line_of_length(255) + b"\r\n")  # 256 with its \r: over-long
    assert reader.count(Pong) == 3
    assert server_of(reader).board.stats()["IN_DROP"] == 1
    assert b"discarding over-length input line from sender" in logs(reader, b"W")


# ---------------------------------------------------------------- 2.10: raw bytes in LOG
def test_a_log_quoting_a_bad_line_quotes_its_raw_bytes(connect: Connect) -> None:
    reader = connect()
    handshake(reader)
    sent_and_answered(reader, b"\xe9\xff noise\n")
    assert b"unable to parse incoming message: \xe9\xff noise" in logs(reader, b"E")
    assert b"?" not in b"".join(logs(reader, b"E"))
