"""The recorder: rows on disk within 100 ms, nothing lost, failures reported, runtime start/stop."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import Any

import pytest

import creature_tui.examples
from creature_tui.config.load import load_creature
from creature_tui.errors import RecordingError
from creature_tui.protocol import LinkState
from creature_tui.record import Recorder, RecordingControl, ReplaySession, open_recorder
from creature_tui.record.control import default_path
from creature_tui.session import (
    ArmedChanged,
    Direction,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Session,
)

pytestmark = pytest.mark.usefixtures("no_leaks")  # threads, files, ports
SIM = "sim://?board-version=4&seed=1&init-delay=0.05"
EXAMPLES = Path(creature_tui.examples.__file__).parent


def rows(path: Path) -> list[dict[str, Any]]:
    """Rows as another reader sees them right now (a separate handle)."""
    with path.open("rb") as f:
        return [json.loads(line) for line in f.read().splitlines()]


def test_header_then_rows_then_end(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    rec = open_recorder(path, creature_name="Heron", ports={"A": "/dev/ttyACM0"})
    rec.on_event(LineIO("A", rec.t0 + 0.5, Direction.IN, b"READY\t1"))
    rec.on_event(LinkStateChanged("A", rec.t0 + 0.5, LinkState.READY, "READY", 4))
    rec.close()
    head, line, link, end = rows(path)
    assert head["format"] == "creature-tui-recording"
    assert (head["creature"], head["ports"]) == ("Heron", {"A": "/dev/ttyACM0"})
    assert line == {"t": 0.5, "m": "A", "d": "in", "line": "READY\t1"}
    assert (link["e"], link["state"], link["version"]) == ("link", "READY", 4)
    assert end["e"] == "end" and end["rows"] == 4


def test_rows_reach_the_file_within_100_ms(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    with Recorder(path) as rec:
        for i in range(100):
            rec.on_event(LineIO("A", rec.t0 + i / 1000, Direction.IN, b"PONG\t%d" % i))
        time.sleep(0.15)
        seen = rows(path)
        assert len(seen) == 101  # header + every line, before close()
        assert seen[-1]["line"] == "PONG\t99"


def test_no_line_lost_from_a_fast_thread(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    rec = Recorder(path)
    n = 50_000

    def feed() -> None:
        for i in range(n):
            rec.on_event(LineIO("A", rec.t0, Direction.IN, b"LOG\t%d\t[I]\tx" % i))

    feeder = threading.Thread(target=feed)
    feeder.start()
    feeder.join()
    rec.close()
    got = rows(path)[1:-1]
    assert [r["line"] for r in got] == [f"LOG\t{i}\t[I]\tx" for i in range(n)]
    assert rec.bytes_written > 0 and rec.flushes >= 1


def test_decoded_events_are_not_recorded_twice(tmp_path: Path) -> None:
    from creature_tui.protocol import Ready

    path = tmp_path / "rec.jsonl"
    with Recorder(path) as rec:
        rec.on_event(MessageReceived("A", rec.t0, Ready()))
    assert [r.get("e") for r in rows(path)[1:]] == ["end"]


def test_close_is_idempotent_and_later_events_are_ignored(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    rec = Recorder(path)
    rec.close()
    rec.close()
    rec.on_event(LineIO("A", 0.0, Direction.IN, b"late"))
    assert len(rows(path)) == 2
    assert not rec.active


def test_unwritable_path_raises_recording_error(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="cannot record"):
        Recorder(tmp_path / "no-such-dir" / "rec.jsonl")


def test_a_refused_relative_path_names_its_folder(tmp_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # ctrl+r records to a bare file name in the current folder: the message says which one
    monkeypatch.chdir(tmp_path)
    with pytest.raises(RecordingError, match=f"cannot record to {tmp_path}/no-such-dir/rec.jsonl"):
        Recorder("no-such-dir/rec.jsonl")


def test_a_write_failure_is_raised_once_then_recording_stops(tmp_path: Path) -> None:
    rec = Recorder(tmp_path / "rec.jsonl")
    rec._file.close()
    # /dev/full fails every flush with ENOSPC, as a full disk does; rec.close() closes it
    rec._file = Path("/dev/full").open("wb")  # noqa: SIM115
    rec.on_event(LineIO("A", 0.0, Direction.IN, b"x" * 100))
    deadline = time.monotonic() + 5
    while rec.error is None and time.monotonic() < deadline:
        time.sleep(0.01)
    with pytest.raises(RecordingError, match="failed"):
        rec.on_event(LineIO("A", 0.0, Direction.IN, b"y"))
    rec.on_event(LineIO("A", 0.0, Direction.IN, b"z"))  # reported once, not on every line
    assert not rec.active
    rec.close()


def test_default_path_never_overwrites(tmp_path: Path) -> None:
    first = default_path(tmp_path, "Heron")
    first.write_text("taken")
    second = default_path(tmp_path, "Heron")
    assert second != first and second.name.startswith("Heron-") and second.suffix == ".jsonl"


class _Waiter:
    """Sets `ready` when a module reports READY."""

    def __init__(self) -> None:
        self.ready = threading.Event()

    def on_event(self, event: Event) -> None:
        if isinstance(event, LinkStateChanged) and event.state is LinkState.READY:
            self.ready.set()


def test_control_started_mid_session_records_the_current_state(tmp_path: Path) -> None:
    creature = load_creature(EXAMPLES / "demo-creature.yaml")
    session = Session(creature, {"A": SIM})
    waiter = _Waiter()
    session.subscribe(waiter)
    control = RecordingControl(session, directory=tmp_path)
    assert not control.active and control.path is None
    session.start()
    try:
        assert waiter.ready.wait(10)
        path = control.toggle()
        assert path is not None and control.active and control.path == path
        time.sleep(0.4)
        assert control.toggle() is None and not control.active
    finally:
        session.stop()
        control.close()
    first = rows(path)[1]
    assert (first["e"], first["state"]) == ("link", "READY")
    assert first["detail"] == "state when the recording started"
    assert rows(path)[0]["ports"] == {"A": SIM}
    replay = ReplaySession(path, speed=0)
    replay.play_all()
    assert replay.telemetry.snapshot("A").state == LinkState.READY.value
    assert replay.telemetry.snapshot("A").lines_in > 0


def pong_file(path: Path) -> Path:
    with Recorder(path) as rec:
        rec.on_event(LineIO("A", rec.t0, Direction.IN, b"PONG\t1"))
    return path


def test_control_with_a_path_records_at_once_and_keeps_state_from_events(tmp_path: Path) -> None:
    host = ReplaySession(pong_file(tmp_path / "host.jsonl"))  # any object with subscribe()
    first, second = tmp_path / "one.jsonl", tmp_path / "two.jsonl"
    control = RecordingControl(host, creature_name="Heron", ports={"A": "x"}, path=first)
    assert control.active and control.path == first
    control.on_event(LinkStateChanged("A", 1.0, LinkState.READY, "READY", 4))
    control.on_event(LinkStateChanged("B", 1.0, LinkState.DISCONNECTED, "closed"))
    control.on_event(ArmedChanged(2.0, True, "operator"))
    assert control.stop() == first and not control.active
    assert control.start(second) == second
    control.close()
    head, link, armed, end = rows(second)
    assert head["creature"] == "Heron"
    assert (link["e"], link["module"], link["state"], link["version"]) == ("link", "A", "READY", 4)
    assert (armed["e"], armed["armed"]) == ("armed", True)
    assert armed["reason"] == "state when the recording started"
    assert end["e"] == "end"
    assert [r.get("e") for r in rows(first)[1:]] == ["link", "link", "armed", "end"]
