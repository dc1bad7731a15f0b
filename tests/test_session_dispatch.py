"""Routing events by type: `accepts`, the route cache, LineIO only when wanted, line counts."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

import creature_tui.examples
from creature_tui.config.load import load_creature
from creature_tui.protocol import LinkState, Log, LogLevel, Stats
from creature_tui.record import RecordingControl, ReplaySession
from creature_tui.safety.handle import install_safety
from creature_tui.safety.reconcile import Reconciler
from creature_tui.session import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
    Session,
    SessionError,
)
from creature_tui.session.commands import Received, Sent
from creature_tui.session.dispatch import Dispatcher, takes
from creature_tui.session.events import EVENT_TYPES, Level, all_but
from creature_tui.session.ingest import Ingest
from creature_tui.ui.bridge import Bridge, LogLine

SIM = "sim://?board-version=4&seed=1&init-delay=0.05"
EXAMPLES = Path(creature_tui.examples.__file__).parent
LOG = MessageReceived("A", 1.0, Log(5, LogLevel.INFO, "hello"))
LINK = LinkStateChanged("A", 1.0, LinkState.READY)
NOTE = Notice("A", 1.0, Level.INFO, "note")


class Probe:
    """A listener that keeps what reaches it; `accepts` as given (absent when None given)."""

    def __init__(self, accepts: frozenset[type] | None = None, fail: bool = False) -> None:
        if accepts is not None:
            self.accepts = accepts
        self.fail = fail
        self.events: list[Event] = []

    def on_event(self, event: Event) -> None:
        self.events.append(event)
        if self.fail and not isinstance(event, SessionError):
            raise RuntimeError("boom")

    def kinds(self) -> list[type]:
        return [type(e) for e in self.events]


def dispatcher(*listeners: Any) -> Dispatcher:
    d = Dispatcher(listeners[0])
    for listener in listeners[1:]:
        d.subscribe(listener)
    return d


# ---------------------------------------------------------------------- routing
def test_a_listener_gets_only_the_types_it_accepts() -> None:
    some = Probe(frozenset({LinkStateChanged, Notice}))
    everything, absent = Probe(None), Probe()
    everything.accepts = None  # type: ignore[assignment]
    d = dispatcher(some, everything, absent)
    for event in (LOG, LINK, NOTE, LOG):
        d.emit(event)
    assert some.events == [LINK, NOTE]
    assert everything.events == absent.events == [LOG, LINK, NOTE, LOG]


def test_a_failing_listener_becomes_a_session_error_for_those_that_take_one() -> None:
    bad = Probe(frozenset({MessageReceived, SessionError}), fail=True)
    errors = Probe(frozenset({SessionError}))
    logs = Probe(frozenset({MessageReceived}))
    d = dispatcher(bad, errors, logs)
    d.emit(LOG)
    assert logs.events == [LOG]  # the others still got the event
    assert [e.text for e in errors.events] == ["listener failed: boom"]  # type: ignore[union-attr]
    assert bad.kinds() == [MessageReceived, SessionError]  # its own error reaches it too


def test_an_error_of_ours_from_a_listener_is_said_in_its_own_words() -> None:
    # A recording on a full disk: the log says so, not "listener failed: ..."
    from creature_tui.errors import RecordingError

    class FullDisk(Probe):
        def on_event(self, event: Any) -> None:
            raise RecordingError("recording to r.jsonl failed: No space left on device")

    errors = Probe(frozenset({SessionError}))
    dispatcher(FullDisk(frozenset({MessageReceived})), errors).emit(LOG)
    assert [e.text for e in errors.events] == [  # type: ignore[union-attr]
        "recording to r.jsonl failed: No space left on device"
    ]


def test_a_listener_may_change_what_it_takes_at_any_time() -> None:
    first = Probe(frozenset({Notice}))
    d = dispatcher(first)
    d.emit(LOG)
    late = Probe(frozenset({MessageReceived}))
    d.subscribe(late)
    d.emit(LOG)
    assert late.events == [LOG]
    late.accepts = frozenset({Notice})  # read at every event: no routes to refresh
    d.emit(LOG)
    d.emit(NOTE)
    assert late.events == [LOG, NOTE] and first.events == [NOTE]


def test_wants_received_lines_ignores_a_listener_that_takes_only_sent_ones() -> None:
    sent_only = Probe(frozenset({LineIO}))
    sent_only.received_lines = False  # type: ignore[attr-defined]
    d = dispatcher(sent_only, Probe(all_but(LineIO)))
    assert not d.wants_received_lines()
    d.subscribe(Probe(frozenset({LineIO})))
    assert d.wants_received_lines()


def test_all_but_and_event_types() -> None:
    assert LineIO in EVENT_TYPES and len(EVENT_TYPES) == 14
    assert all_but(LineIO) == EVENT_TYPES - {LineIO}


# ---------------------------------------------------------------------- the session's lines
def session() -> Session:
    return Session(load_creature(EXAMPLES / "demo-creature.yaml"), {"A": SIM})


CHUNK = b"LOG\t5\t[I]\thello\nPONG\t7\n\xff\xfe garbage\nLOG\t6\t[W]\tpart"
REST = b"ial\n"


def test_no_line_event_is_built_when_no_listener_takes_one() -> None:
    s = session()
    probe = Probe(all_but(LineIO))
    s.subscribe(probe)
    assert not s.wants_received_lines()
    s._handle_batch([Received("A", 1.0, CHUNK), Received("A", 1.1, REST)])
    assert probe.kinds() == [MessageReceived, MessageReceived, BadLineReceived, MessageReceived]
    counts = s.line_counts("A")
    assert (counts.lines_in, counts.bytes_in) == (4, len(CHUNK + REST))
    snap = s.telemetry.snapshot("A")
    assert (snap.lines_in, snap.bytes_in, snap.bad_total) == (4, len(CHUNK + REST), 1)
    assert s.telemetry.modules() == ["A"]


def test_lines_are_built_in_order_once_a_listener_takes_them() -> None:
    s = session()
    lines = Probe(frozenset({LineIO, MessageReceived}))
    s.subscribe(lines)
    s._handle_batch([Received("A", 1.0, CHUNK), Sent("A", 1.2, b"\x07PING\t1\n")])
    received = [LineIO, MessageReceived, LineIO, MessageReceived, LineIO]  # the bad line: no
    assert lines.kinds() == [*received, LineIO, LineIO]  # then the bell and PING sent
    assert [e.raw for e in lines.events if isinstance(e, LineIO)] == [
        b"LOG\t5\t[I]\thello", b"PONG\t7", b"\xff\xfe garbage", b"\x07", b"PING\t1"
    ]  # fmt: skip
    snap = s.telemetry.snapshot("A")  # counted once, by the Ingest, not again from LineIO
    assert (snap.lines_in, snap.lines_out, snap.bytes_out) == (3, 2, 2 + 7)


def test_a_listener_reading_the_counts_sees_its_own_line_counted() -> None:
    ingest = Ingest("A")
    seen: list[int] = []
    ingest.dispatch(1.0, CHUNK + REST, lambda e: seen.append(ingest.counts.lines_in), False)
    assert seen == [1, 2, 3, 4]
    assert len(ingest.received(2.0, b"PONG\t1\n")) == 2 and ingest.counts.lines_in == 5


def test_the_consoles_listeners_take_no_received_line() -> None:
    s = session()
    install_safety(s)
    RecordingControl(s)
    s.subscribe(Bridge())
    assert any(takes(x, LineIO) for x in s._listeners)  # the reconciler's sent lines
    assert not s.wants_received_lines()


def test_the_reconciler_counts_received_lines_from_the_session() -> None:
    counted = {"A": 0}
    events: list[Event] = []
    rec = Reconciler(events.append, lambda module: counted[module])
    assert not rec.received_lines
    rec.on_event(LineIO("A", 1.0, Direction.IN, b"LOG\t1\t[I]\tx"))  # ignored: counted already
    for t, lines in ((1.0, 10), (2.0, 30)):
        counted["A"] = lines
        values = {"USB_SENT": lines, "USB_MRECV": 0}
        rec.on_event(MessageReceived("A", t, _stats(values)))
    got = rec.latest("A")
    assert got is not None and (got.received, got.board_sent, got.missing) == (20, 20, 0)


def _stats(values: dict[str, int]) -> Stats:
    return Stats(dict(values))


# ---------------------------------------------------------------------- recording
def rows(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_bytes().splitlines()]


def test_a_recording_gets_every_line_both_ways_while_it_runs(tmp_path: Path) -> None:
    s = session()
    install_safety(s)
    control = RecordingControl(s, directory=tmp_path)
    s.subscribe(Bridge())
    s._handle_batch([Received("A", 1.0, b"LOG\t1\t[I]\tbefore\n")])
    path = control.start(tmp_path / "rec.jsonl")
    assert s.wants_received_lines()
    s._handle_batch([Received("A", 2.0, CHUNK), Sent("A", 2.1, b"PING\t1\n")])
    s._handle_batch([Received("A", 2.2, REST)])
    control.stop()
    assert not s.wants_received_lines()
    s._handle_batch([Received("A", 3.0, b"LOG\t1\t[I]\tafter\n")])
    lines = [(r["d"], r["line"] if "line" in r else r["b64"]) for r in rows(path) if "d" in r]
    assert lines == [
        ("in", "LOG\t5\t[I]\thello"), ("in", "PONG\t7"), ("in", "//4gZ2FyYmFnZQ=="),
        ("out", "PING\t1"), ("in", "LOG\t6\t[W]\tpartial"),
    ]  # fmt: skip
    assert s.telemetry.snapshot("A").lines_in == 6


@pytest.mark.usefixtures("no_leaks")
def test_a_live_recording_toggled_on_holds_lines_both_ways(tmp_path: Path) -> None:
    s = session()
    install_safety(s)
    control = RecordingControl(s, directory=tmp_path)
    ready = Probe(frozenset({LinkStateChanged}))
    s.subscribe(ready)
    s.subscribe(Bridge())
    s.start()
    try:
        deadline = time.monotonic() + 10
        while not any(getattr(e, "state", None) is LinkState.READY for e in ready.events):
            assert time.monotonic() < deadline, "no READY"
            time.sleep(0.01)
        assert not s.wants_received_lines()
        path = control.toggle()
        assert path is not None
        time.sleep(1.2)  # a PING goes out every second
        assert control.toggle() is None
    finally:
        s.stop()
        control.close()
    recorded = [r for r in rows(path) if "d" in r]
    assert {r["d"] for r in recorded} == {"in", "out"}
    replay = ReplaySession(path, speed=0)
    replay.play_all()
    ins = sum(1 for r in recorded if r["d"] == "in")
    assert replay.telemetry.snapshot("A").lines_in == ins > 0


# ---------------------------------------------------------------------- the short ways
def test_the_bridge_queues_a_log_line_relative_to_t0_and_flags_telemetry() -> None:
    bridge = Bridge(t0=0.5)
    bridge.on_event(LOG)
    bridge.on_event(MessageReceived("A", 2.0, Stats({"HEAP_FREE": 1})))
    bridge.on_event(LineIO("A", 2.0, Direction.IN, b"x"))  # ignored, if handed one directly
    drained = bridge.drain()
    assert drained.logs == [LogLine(int(LogLevel.INFO), "A", 0.5, "hello")]
    assert drained.logs[0].render() == "0.500 A    [I] hello"
    assert drained.telemetry and drained.events == [] and drained.dropped == 0


def test_the_store_keeps_each_log_arrival_time() -> None:
    s = session()
    for t in (1.0, 2.0, 3.5):  # the first one takes the long way, the rest the short one
        s.telemetry.on_event(MessageReceived("A", t, Log(5, LogLevel.INFO, "x")))
    assert s.telemetry.snapshot("A").last_seen == {"Log": 3.5}


def test_safety_counts_received_lines_once_whether_or_not_lines_are_built() -> None:
    def stats(sent: int) -> bytes:
        return b"LOG\t1\t[I]\tx\n" * 3 + b"STATS\tUSB_SENT %d\tUSB_MRECV 0\n" % sent

    for lines_built in (False, True):
        s = session()
        safety = install_safety(s)
        if lines_built:
            s.subscribe(Probe(frozenset({LineIO})))
        s._handle_batch([Received("A", 1.0, stats(4)), Received("A", 2.0, stats(8))])
        got = safety.reconciliation("A")
        assert got is not None and (got.received, got.missing) == (4, 0), lines_built
