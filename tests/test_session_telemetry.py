"""The telemetry store: latest values, bounded history, STATS deltas, counters, staleness."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from itertools import pairwise
from typing import Any

from conftest import BoardPeer, wait_until

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import (
    BadLine,
    BadLineReason,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    LinkState,
    Pos,
    Stats,
    Unknown,
    decode_line,
    encode,
)
from creature_tui.session import (
    BadLineReceived,
    Direction,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    PingMeasured,
    Session,
    SessionOptions,
    TelemetryStore,
)
from creature_tui.session.ingest import LineCounts
from creature_tui.session.telemetry import HISTORY, TARGET_HISTORY
from creature_tui.sim import SimOptions

DEMO = load_creature(demo_creature_path())


def bsense(temp: float, watts: float = 2.0) -> BoardSensors:
    return BoardSensors(temp, {"VBUS": (5.0, 0.2, 1.0), "MP_IN": (7.4, watts / 7.4, watts)})


def test_latest_values_and_bounded_history() -> None:
    store = TelemetryStore()
    for i in range(HISTORY + 100):
        store.on_event(MessageReceived("A", float(i), bsense(80.0 + i / 100)))
    snap = store.snapshot("A")
    assert snap.board == bsense(80.0 + (HISTORY + 99) / 100)
    assert len(snap.series["temp"]) == HISTORY, "bounded"
    assert snap.series["temp"][0] == (100.0, 81.0), "the oldest points go first"
    assert set(snap.series) >= {"temp", "VBUS.V", "MP_IN.W", "MP_IN.A"}
    assert snap.last_seen["BoardSensors"] == float(HISTORY + 99)
    assert store.modules() == ["A"]


def test_snapshots_are_private_copies() -> None:
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, bsense(80.0)))
    snap = store.snapshot("A")
    store.on_event(MessageReceived("A", 2.0, bsense(90.0)))
    assert len(snap.series["temp"]) == 1 and snap.board == bsense(80.0)


def test_stats_deltas_keep_unknown_names() -> None:
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, Stats({"POS_PROC": 10, "TEMP": 80.5})))
    assert store.snapshot("A").stats_delta == {}
    store.on_event(MessageReceived("A", 21.0, Stats({"POS_PROC": 1010, "TEMP": 81.0, "NEW": 3})))
    snap = store.snapshot("A")
    assert snap.stats == {"POS_PROC": 1010, "TEMP": 81.0, "NEW": 3}
    assert snap.stats_delta == {"POS_PROC": 1000, "TEMP": 0.5}


def test_host_counters() -> None:
    store = TelemetryStore()
    store.on_event(LineIO("A", 1.0, Direction.IN, b"INIT\t4"))
    store.on_event(LineIO("A", 1.0, Direction.OUT, b"CONFIG\tCS 1"))
    store.on_event(LineIO("A", 1.0, Direction.OUT, b"POS\tCS 1"))
    for reason in (BadLineReason.CHECKSUM, BadLineReason.CHECKSUM, BadLineReason.MALFORMED):
        store.on_event(BadLineReceived("A", 1.0, BadLine(b"x", reason)))
    store.on_event(MessageReceived("A", 1.0, Unknown("WHAT")))
    snap = store.snapshot("A")
    assert (snap.lines_in, snap.lines_out) == (1, 2)
    assert (snap.bytes_in, snap.bytes_out) == (7, 12 + 9)
    assert snap.bad_lines == {"checksum": 2, "malformed": 1} and snap.bad_total == 3
    assert snap.checksum_failures == 2 and snap.unknown_types == {"WHAT": 1}


def test_link_rtt_and_lost() -> None:
    store = TelemetryStore()
    store.on_event(LinkStateChanged("A", 1.0, LinkState.READY, "", 4))
    for rtt in (0.002, 0.004, 0.003):
        store.on_event(PingMeasured("A", 2.0, rtt))
    store.on_event(ModuleLost("A", 5.0, True, 3.0))
    snap = store.snapshot("A")
    assert (snap.state, snap.version, snap.lost) == ("READY", 4, True)
    assert snap.rtt.last == 0.003 and snap.rtt.worst == 0.004
    assert abs(snap.rtt.mean - 0.003) < 1e-12  # type: ignore[operator]


def test_offline_dynamixel_zeros_are_not_readings() -> None:
    store = TelemetryStore()
    offline = DynamixelReading(0.0, 0, 0, 0, False)
    online = DynamixelReading(90.0, -12, 7300, 2048, True)
    store.on_event(MessageReceived("A", 1.0, DynamixelSensors({"D1": offline, "D2": online})))
    series = store.snapshot("A").series
    assert "D1.temp" not in series and series["D1.online"][-1] == (1.0, 0.0)
    assert series["D2.load"][-1] == (1.0, -12) and series["D2.pos"][-1] == (1.0, 2048)


# ---------------------------------------------------------------- against the simulator
def test_live_telemetry_from_a_sim_url() -> None:
    # A version-4 board, as the firmware: BSENSE, DSENSE and STATS, no MSENSE (version 2 only)
    url = "sim://?init-delay=0.05&bsense-period=0.1&dsense-period=0.05&stats-period=0.3"
    session = Session(DEMO, {"A": url})
    session.start()
    try:
        wait_until(lambda: session.telemetry.snapshot("A").stats_delta, timeout=10)
        wait_until(lambda: len(session.telemetry.snapshot("A").series.get("temp", ())) >= 3)
        wait_until(lambda: "D1.temp" in session.telemetry.snapshot("A").series)
        snap = session.telemetry.snapshot("A")
    finally:
        session.stop()
    assert {"BoardSensors", "DynamixelSensors", "Stats", "Init"} <= set(snap.last_seen)
    assert "MotorSensors" not in snap.last_seen and snap.motors is None
    assert snap.board is not None and snap.dynamixels is not None
    assert snap.stats_delta["USB_MRECV"] >= 0 and "HEAP_FREE" in snap.stats
    assert "D1.temp" in snap.series
    assert snap.lines_in > 5 and snap.lines_out >= 1 and snap.bad_total == 0
    assert max(snap.last_seen.values()) <= snap.series["temp"][-1][0] + 1.0


def test_live_bad_lines_are_counted_by_reason(
    board_factory: Callable[..., BoardPeer],
) -> None:
    peer = board_factory("pty", SimOptions(init_period=0.2))
    session = Session(DEMO, {"A": peer.url}, SessionOptions())
    session.start()
    try:
        wait_until(lambda: session.telemetry.snapshot("A").state == "READY")
        peer.send_raw(b"PONG\tCS 1\n")  # the checksum is wrong
        peer.send_raw(b"WHAT\t1 2\n")  # a type this host does not know
        peer.send_raw(b"BSENSE\tTEMP hot\n")  # not a number
        peer.board.inject("overlong")  # and its 5000-character line

        def counted() -> Any:
            snap = session.telemetry.snapshot("A")
            return snap.checksum_failures and snap.unknown_types and snap.bad_total >= 3 and snap

        wait_until(counted)
        snap = session.telemetry.snapshot("A")
    finally:
        session.stop()
    assert snap.checksum_failures == 1 and snap.unknown_types == {"WHAT": 1}
    assert snap.bad_lines.get("too_long") == 1 and snap.bad_lines.get("malformed", 0) >= 1


def test_bad_fields_are_counted_and_the_good_readings_kept() -> None:
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, bsense(90.0)))
    line = decode_line(b"BSENSE\tTEMP hot\tVBUS 5.0 x 1.0\tMP_IN 7.4 0.5 3.7")
    store.on_event(MessageReceived("A", 2.0, line))  # type: ignore[arg-type]
    snap = store.snapshot("A")
    assert snap.bad_fields == 2
    assert snap.last_bad_field == "BSENSE VBUS: amps 'x' is not a number"
    assert snap.board is not None and snap.board.temperature == 90.0  # the last good one
    assert snap.board.rails == {"VBUS": (5.0, 0.2, 1.0), "MP_IN": (7.4, 0.5, 3.7)}
    assert [v for _, v in snap.series["temp"]] == [90.0]  # no point for a bad field
    assert [v for _, v in snap.series["MP_IN.W"]] == [2.0, 3.7]
    dsense = decode_line(b"DSENSE\tD1 86.0 nan 7400 2048 1\tD2 160.0 20 7400 2048 1")
    store.on_event(MessageReceived("A", 3.0, dsense))  # type: ignore[arg-type]
    snap = store.snapshot("A")
    assert snap.bad_fields == 3 and snap.last_bad_field is not None
    assert snap.last_bad_field.startswith("DSENSE D1: load 'nan'")
    assert snap.dynamixels is not None and list(snap.dynamixels.servos) == ["D2"]


def test_a_stats_with_a_nan_counter_keeps_its_last_good_value() -> None:
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, Stats({"CHKFAIL": 3, "S_PARSE": 100})))
    bad = decode_line(b"STATS\tCHKFAIL nan\tS_PARSE 150")
    store.on_event(MessageReceived("A", 21.0, bad))  # type: ignore[arg-type]
    snap = store.snapshot("A")
    assert snap.stats == {"CHKFAIL": 3, "S_PARSE": 150}
    assert snap.stats_delta == {"S_PARSE": 50} and not snap.stats_reset
    assert snap.bad_fields == 1


def test_a_board_reset_shows_as_reset_not_as_a_negative_change() -> None:
    # issue 18 bug 10: USB_CRECV -20025 after a board reset
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, Stats({"USB_CRECV": 20125, "HEAP_FREE": 9000})))
    store.on_event(MessageReceived("A", 21.0, Stats({"USB_CRECV": 100, "HEAP_FREE": 9100})))
    snap = store.snapshot("A")
    assert snap.stats_reset and snap.stats_delta == {}
    assert snap.stats["USB_CRECV"] == 100
    store.on_event(MessageReceived("A", 41.0, Stats({"USB_CRECV": 300, "HEAP_FREE": 8900})))
    snap = store.snapshot("A")
    assert not snap.stats_reset
    assert snap.stats_delta == {"USB_CRECV": 200, "HEAP_FREE": -200}  # a gauge may fall


def test_a_counter_that_wraps_at_32_bits_is_no_reset() -> None:
    store = TelemetryStore()
    store.on_event(MessageReceived("A", 1.0, Stats({"USB_CRECV": 2**32 - 100})))
    store.on_event(MessageReceived("A", 21.0, Stats({"USB_CRECV": 400})))
    snap = store.snapshot("A")
    assert not snap.stats_reset and snap.stats_delta == {"USB_CRECV": 500}


def _pos_line(module: str, t: float, **pins: int) -> LineIO:
    raw = encode(Pos(tuple(pins.items()))).rstrip(b"\n")
    return LineIO(module, t, Direction.OUT, raw)


def test_commanded_targets_are_a_held_series_of_at_most_ten_points_a_second() -> None:
    store = TelemetryStore({"A": LineCounts()})  # as a Session has it: lines counted elsewhere
    assert LineIO in store.accepts and not store.received_lines
    for i in range(100):  # two seconds of frames: D1 sweeps, pin 0 stays put
        store.on_event(_pos_line("A", 10 + i / 50, **{"0": 1500, "D1": 1024 + 10 * i}))
    store.on_event(LineIO("A", 12.0, Direction.OUT, b"PING\t1\tCS 1"))  # no POS: nothing
    store.on_event(LineIO("A", 12.0, Direction.OUT, b"POS\tD1 1\tCS 9"))  # bad checksum
    sweep = list(store.snapshot("A").series["D1.target"])
    assert store.snapshot("A").series["M0.target"] == deque([(10.0, 1500)])  # held, one point
    assert 15 <= len(sweep) <= 21, sweep
    assert sweep[0] == (10.0, 1024) and sweep[-1] == (10 + 99 / 50, 1024 + 990)
    assert all(b[0] - a[0] >= 0.099 for a, b in pairwise(sweep[:-1]))
    assert store.snapshot("A").lines_out == 0  # the counts are the Ingests'


def test_targets_are_bounded_apart_from_the_readings() -> None:
    store = TelemetryStore()
    for i in range(TARGET_HISTORY + 50):
        store.on_event(_pos_line("A", i * 0.2, D1=1024 + i % 2))
    series = store.snapshot("A").series["D1.target"]
    assert len(series) == TARGET_HISTORY and series[-1] == ((TARGET_HISTORY + 49) * 0.2, 1025)


def test_live_targets_come_from_the_frames_sent_and_need_no_received_lines() -> None:
    url = "sim://?init-delay=0.05&dsense-period=0.05"
    session = Session(DEMO, {"A": url})
    session.start()
    try:
        wait_until(lambda: session.telemetry.snapshot("A").state == "READY", timeout=10)
        assert session.arm() is None

        def last(name: str) -> float:
            return session.telemetry.snapshot("A").series.get(name, [(0.0, 0.0)])[-1][1]

        wait_until(lambda: last("D1.target") == 2048)  # the frames start once armed
        session.set_target("A", "D1", 3072)  # Neck Pan to its max
        wait_until(lambda: last("D1.target") == 3072)
        wait_until(lambda: last("D1.pos") > 3000)
        snap = session.telemetry.snapshot("A")
        assert not session.wants_received_lines()
    finally:
        session.stop()
    targets, sensed = snap.series["D1.target"], snap.series["D1.pos"]
    assert targets[0][1] == 2048  # the default, sent from the first frame
    # The servo lags the command: a reading after the target moved, still short of it.
    moved = next(t for t, v in targets if v > 2048)
    assert any(t > moved and v < 3000 for t, v in sensed)
