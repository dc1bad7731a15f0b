"""Replay: the same events as live, cut-off and corrupted files, pause and seek, headless end."""

from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import serial

import creature_tui.examples
from creature_tui.config.load import load_creature
from creature_tui.errors import RecordingError
from creature_tui.headless import run_headless
from creature_tui.protocol import LinkState
from creature_tui.record import Recorder, RecordingControl, ReplaySession
from creature_tui.session import (
    BadLineReceived,
    Direction,
    Event,
    Level,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
    Session,
)

pytestmark = pytest.mark.usefixtures("no_leaks")  # threads, files, ports
EXAMPLES = Path(creature_tui.examples.__file__).parent
# Garbled and over-long lines too, so bad lines and the decoder's discard path are replayed.
SIM = (
    "sim://?board-version=4&seed=1&init-delay=0.05&garble-rate=0.1&overlong-after=0.5"
    "&bsense-period=0.2&stats-period=0.5"
)


class Collector:
    """Keeps every event; thread-safe enough for list.append and len()."""

    def __init__(self) -> None:
        self.events: list[Event] = []
        self.ready = threading.Event()

    def on_event(self, event: Event) -> None:
        self.events.append(event)
        if isinstance(event, LinkStateChanged) and event.state is LinkState.READY:
            self.ready.set()

    def lines(self) -> list[bytes]:
        return [e.raw for e in self.events if isinstance(e, LineIO)]

    def notices(self, kind: str) -> list[Notice]:
        return [e for e in self.events if isinstance(e, Notice) and e.kind == kind]


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def wait_for(predicate: Callable[[], bool], timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.005)


def pong_recording(path: Path, seconds: int = 10) -> Path:
    """One PONG line per second of recording time, t = 0, 1, … seconds."""
    with Recorder(path, creature_name="Bench", ports={"A": "/dev/null"}, clock=lambda: 100.0) as r:
        for i in range(seconds):
            r.on_event(LineIO("A", 100.0 + i, Direction.IN, b"PONG\t%d" % i))
    return path


def _comparable(events: list[Event]) -> list[Event]:
    # The replay's own notices (finished, bad rows, seeks) are not in the live stream.
    return [e for e in events if not (isinstance(e, Notice) and e.kind.startswith("replay"))]


def _same_events(live: list[Event], replayed: list[Event]) -> None:
    assert len(live) == len(replayed)
    for a, b in zip(live, replayed, strict=True):
        assert type(a) is type(b)
        assert b.t == pytest.approx(a.t, abs=1e-6)  # rows keep microseconds
        assert _fields(a) == _fields(b)


def _fields(event: Event) -> dict[str, object]:
    return {name: getattr(event, name) for name in event.__slots__ if name != "t"}  # type: ignore[union-attr]


@pytest.fixture(scope="module")
def live_recording(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Event]]:
    """About 2 s of a real session against the simulator, armed, recorded."""
    path = tmp_path_factory.mktemp("rec") / "live.jsonl"
    creature = load_creature(EXAMPLES / "demo-creature.yaml")
    session = Session(creature, {"A": SIM})
    live = Collector()
    session.subscribe(live)
    control = RecordingControl(session)
    control.start(path)
    session.start()
    try:
        assert live.ready.wait(10)
        session.arm("test")
        time.sleep(2.0)
    finally:
        session.stop()
        control.stop()
    return path, live.events


def test_round_trip_gives_the_same_events(live_recording: tuple[Path, list[Event]]) -> None:
    path, live = live_recording
    kinds = {type(e) for e in live}
    assert {LineIO, MessageReceived, BadLineReceived} <= kinds  # the test covers bad lines
    assert any(isinstance(e, LineIO) and e.direction is Direction.OUT for e in live)
    replay = ReplaySession(path, speed=0)
    got = Collector()
    replay.subscribe(got)
    replay.play_all()
    assert replay.finished and len(got.notices("replay-finished")) == 1
    _same_events(live, _comparable(got.events))
    assert replay.telemetry.snapshot("A").lines_in == sum(
        1 for e in live if isinstance(e, LineIO) and e.direction is Direction.IN
    )


def test_threaded_replay_as_fast_as_possible(live_recording: tuple[Path, list[Event]]) -> None:
    path, live = live_recording
    finished = threading.Event()
    replay = ReplaySession(path, speed=0, on_finished=finished.set)
    got = Collector()
    replay.subscribe(got)
    with replay:
        assert replay.running
        assert finished.wait(10)
        assert replay.position == pytest.approx(replay.duration)
    assert not replay.running
    _same_events(live, _comparable(got.events))


def test_replay_never_opens_a_port(
    live_recording: tuple[Path, list[Event]], monkeypatch: pytest.MonkeyPatch
) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("replay opened a port")

    monkeypatch.setattr(serial, "serial_for_url", refuse)
    monkeypatch.setattr(serial.Serial, "open", refuse)
    replay = ReplaySession(live_recording[0], speed=0)
    for intent in ("connect", "flush", "rearm", "arm", "estop", "set_target", "motors"):
        assert not hasattr(replay, intent), intent  # a source of events, not a session
    replay.play_all()
    assert replay.modules == ["A"]


def test_headless_replay_ends_at_the_end_of_the_file(
    live_recording: tuple[Path, list[Event]],
) -> None:
    out = io.StringIO()
    assert run_headless(replay=ReplaySession(live_recording[0], speed=0), duration=30, out=out) == 0
    printed = [json.loads(line) for line in out.getvalue().splitlines()]
    assert printed[-1]["event"] == "notice" and printed[-1]["kind"] == "replay-finished"
    assert any(p["event"] == "message" for p in printed)


def test_cut_off_recording_still_replays(tmp_path: Path) -> None:
    path = pong_recording(tmp_path / "rec.jsonl", seconds=5)
    data = path.read_bytes()
    body = data[: data.rindex(b"\n", 0, len(data) - 1) + 1]  # drop the end row
    path.write_bytes(body[:-12])  # and cut the last line mid-row
    replay = ReplaySession(path, speed=0)
    got = Collector()
    replay.subscribe(got)
    replay.play_all()
    assert got.lines() == [b"PONG\t0", b"PONG\t1", b"PONG\t2", b"PONG\t3"]
    [notice] = got.notices("replay-truncated")
    assert notice.level is Level.WARNING and "row 6" in notice.text and "cut off" in notice.text
    assert replay.finished and replay.duration == pytest.approx(3.0)


def test_corrupted_row_is_reported_and_skipped(tmp_path: Path) -> None:
    path = pong_recording(tmp_path / "rec.jsonl", seconds=5)
    lines = path.read_bytes().split(b"\n")
    lines[2] = b'{"t": 1.0, "m": "A", "d": "in", "li\x00ne": garbage'  # row 3 = PONG 1
    lines[4] = b'{"t": 3.0, "e": "link", "module": "A", "state": "NOWHERE"}'
    path.write_bytes(b"\n".join(lines))
    replay = ReplaySession(path, speed=0)
    got = Collector()
    replay.subscribe(got)
    replay.play_all()
    assert got.lines() == [b"PONG\t0", b"PONG\t2", b"PONG\t4"]
    bad = got.notices("replay-bad-row")
    assert [n.level for n in bad] == [Level.WARNING, Level.WARNING]
    assert "row 3" in bad[0].text and "row 5" in bad[1].text
    assert not got.notices("replay-truncated")


@pytest.mark.parametrize("content", [b"", b"hello\n", b'{"format": "other"}\n'])
def test_not_a_recording_is_refused(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "x.jsonl"
    path.write_bytes(content)
    with pytest.raises(RecordingError):
        ReplaySession(path)
    with pytest.raises(RecordingError, match="cannot read"):
        ReplaySession(tmp_path / "missing.jsonl")


def test_pause_resume_and_seek_with_an_injected_clock(tmp_path: Path) -> None:
    clock = FakeClock()
    replay = ReplaySession(pong_recording(tmp_path / "rec.jsonl"), speed=1.0, clock=clock)
    got = Collector()
    replay.subscribe(got)
    count = lambda: len(got.lines())  # noqa: E731
    with replay:
        wait_for(lambda: count() == 1)  # t = 0 is due at once
        clock.now = 2.0
        wait_for(lambda: count() == 3)
        replay.pause()
        clock.now = 7.0
        time.sleep(0.25)  # paused: the clock moved, playback did not
        assert count() == 3 and replay.paused and replay.position == pytest.approx(2.0)
        replay.resume()
        clock.now = 8.0
        wait_for(lambda: count() == 4)
        replay.seek(7.0)  # forward: rows up to 7 s at once
        wait_for(lambda: count() == 8)
        assert replay.position == pytest.approx(7.0)
        assert replay.now() == pytest.approx(replay.t0 + 7.0)  # the console's clock in replay
        replay.seek(1.0)  # back: telemetry restarts from the file's start
        wait_for(lambda: len(got.notices("replay-seek")) == 1 and count() == 10)
        assert got.lines()[-2:] == [b"PONG\t0", b"PONG\t1"]
        assert replay.telemetry.snapshot("A").lines_in == 2
        replay.set_speed(2.0)
        clock.now += 1.0  # two recorded seconds
        wait_for(lambda: count() == 12)
        replay.set_speed(0)
        wait_for(lambda: replay.finished)
    assert got.lines()[-1] == b"PONG\t9" and len(got.notices("replay-finished")) == 1


def test_seek_back_after_the_end_plays_again(tmp_path: Path) -> None:
    replay = ReplaySession(pong_recording(tmp_path / "rec.jsonl", seconds=3), speed=0)
    got = Collector()
    replay.subscribe(got)
    with replay:
        wait_for(lambda: replay.finished)
        replay.seek(0.0)
        wait_for(lambda: len(got.lines()) == 6 and replay.finished)
    assert len(got.notices("replay-finished")) == 2


_CHILD = """
import sys, time
from creature_tui.record import Recorder
from creature_tui.session import Direction, LineIO
rec = Recorder(sys.argv[1], creature_name="Crash", ports={"A": "x"})
print("recording", flush=True)
i = 0
while True:  # about 5,000 lines/s until SIGKILL
    for _ in range(50):
        rec.on_event(LineIO("A", time.monotonic(), Direction.IN, b"PONG\\t%d" % i))
        i += 1
    time.sleep(0.01)
"""


def test_a_killed_recorder_leaves_a_file_that_replays(tmp_path: Path) -> None:
    path = tmp_path / "crash.jsonl"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)], stdout=subprocess.PIPE)
    try:
        assert child.stdout is not None and child.stdout.readline() == b"recording\n"
        time.sleep(0.6)
        killed_at = time.monotonic()
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait(10)
        if child.stdout is not None:
            child.stdout.close()
    replay = ReplaySession(path, speed=0)
    got = Collector()
    replay.subscribe(got)
    replay.play_all()
    lines = got.lines()
    assert lines == [b"PONG\t%d" % i for i in range(len(lines))]  # none missing in between
    assert len(got.notices("replay-bad-row")) == 0 and replay.finished
    # Flushed every 40 ms: what reached the file is recent (generous bound: a loaded machine).
    last = [e for e in got.events if isinstance(e, LineIO)][-1]
    assert last.t > killed_at - 0.5
