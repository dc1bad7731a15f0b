"""`Session.set_port`: one session for the whole run, a module moved to another port by a
command to its engine (headless: the engine in a thread), against simulated boards on ptys."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

import pytest
from conftest import BoardPeer, wait_until
from test_session_live import DEMO, Events, pos_of

from creature_tui.protocol import LinkState
from creature_tui.record.control import RecordingControl
from creature_tui.record.reader import read_header
from creature_tui.session import ArmedChanged, LinkStateChanged, Notice, Session, SessionOptions

MOVED = "port-changed"


@pytest.fixture
def sessions() -> Iterator[Callable[..., tuple[Session, Events]]]:
    made: list[Session] = []

    def make(ports: dict[str, str], mode: str = "thread") -> tuple[Session, Events]:
        session = Session(DEMO, ports, SessionOptions(mode=mode))  # type: ignore[arg-type]
        events = Events()
        session.subscribe(events)
        made.append(session)
        return session, events

    yield make
    for session in made:
        session.stop()


def _ready(events: Events, count: int) -> None:
    wait_until(lambda: events.states().count(LinkState.READY) >= count)


def _ready_on_old(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any], mode: str = "thread"
) -> tuple[BoardPeer, BoardPeer, Session, Events]:
    """Two boards; a session started on the first, READY there."""
    old, new = board_factory(), board_factory()
    session, events = sessions({"A": old.url}, mode=mode)
    session.start()
    _ready(events, 1)
    return old, new, session, events


def _arm(session: Session) -> None:
    assert session.arm("test") is None
    wait_until(lambda: session.armed)


def test_a_new_port_is_a_command_to_the_same_session(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any]
) -> None:
    old, new, session, events = _ready_on_old(board_factory, sessions)
    _arm(session)
    wait_until(lambda: len(old.lines(b"POS")) >= 5)

    session.set_port("A", new.url)
    assert [p.port for p in session.plans] == [new.url]  # at once, for whoever asks
    _ready(events, 2)  # READY again: the handshake ran on the new port
    notice = next(n for n in events.of(Notice) if n.kind == MOVED)
    assert new.url in notice.text and old.url in notice.text and "disarmed" in notice.text
    disarm = [e for e in events.of(ArmedChanged) if not e.armed]
    assert disarm and "another port" in disarm[0].reason
    assert not session.armed  # nothing moves on a board nobody armed
    after = events.items[events.items.index(notice) :]  # in the order the session told it
    states = [e for e in after if isinstance(e, LinkStateChanged)]
    assert [e.state for e in states][:2] == [LinkState.DISCONNECTED, LinkState.WAITING_INIT]
    assert new.raw.startswith(b"\x07") and len(new.lines(b"CONFIG")) == 1

    # Frames go to the new port only: the old board hears nothing more.
    heard = len(old.lines())
    _arm(session)
    session.set_target("A", "0", 1234)
    wait_until(lambda: any(pos_of(p).get("0") == 1234 for p in new.lines(b"POS")))
    wait_until(lambda: len(new.lines(b"POS")) >= 20)
    assert len(old.lines()) == heard
    assert not any(pos_of(p).get("0") == 1234 for p in old.lines(b"POS"))
    assert session.targets()[("A", "0")] == 1234


def test_set_port_before_start_opens_the_new_port_only(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any]
) -> None:
    old, new = board_factory(), board_factory()
    session, events = sessions({"A": old.url})
    session.set_port("A", new.url)
    session.start()
    _ready(events, 1)
    assert old.raw == b"" and new.lines(b"CONFIG")


def test_a_module_that_never_opened_moves_to_a_port_that_does(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any], tmp_path: Any
) -> None:
    new = board_factory()
    session, events = sessions({"A": str(tmp_path / "no-such-port")})
    session.start(wait_open=False)
    wait_until(lambda: any(n.kind == "open-failed" for n in events.of(Notice)))
    session.set_port("A", new.url)
    _ready(events, 1)
    assert session.telemetry.snapshot("A").state == "READY"


def test_a_halted_module_on_a_fresh_board_comes_back_ready_disarmed(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any]
) -> None:
    _, new, session, events = _ready_on_old(board_factory, sessions)
    session.estop("test")
    wait_until(lambda: session.halted() == ["A"])
    session.set_port("A", new.url)  # the halted board stays behind; this one never was
    _ready(events, 2)
    assert session.halted() == [] and not session.armed
    assert len(new.lines(b"ESTOP")) == 0


def test_an_unknown_module_is_a_key_error(sessions: Callable[..., Any]) -> None:
    session, _ = sessions({"A": "sim://?seed=1"})
    with pytest.raises(KeyError):
        session.set_port("B", "sim://?seed=2")
    assert [p.port for p in session.plans] == ["sim://?seed=1"]


def test_the_engine_in_a_child_process_moves_too(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any]
) -> None:
    old, new, session, events = _ready_on_old(board_factory, sessions, mode="process")
    session.set_port("A", new.url)
    _ready(events, 2)
    heard = len(old.lines())
    _arm(session)
    wait_until(lambda: len(new.lines(b"POS")) >= 10)
    assert len(old.lines()) == heard


def test_a_recording_started_after_a_switch_names_the_new_port(
    board_factory: Callable[..., BoardPeer], sessions: Callable[..., Any], tmp_path: Any
) -> None:
    old, new = board_factory(), board_factory()
    session, events = sessions({"A": old.url})
    control = RecordingControl(session, directory=tmp_path)
    session.start()
    session.set_port("A", new.url)
    _ready(events, 1)
    path = control.start(tmp_path / "after.jsonl")
    control.stop()
    assert dict(read_header(path).ports) == {"A": new.url}


def test_targets_is_a_copy_of_every_motor_target(sessions: Callable[..., Any]) -> None:
    session, _ = sessions({"A": "sim://?seed=1"})
    targets = session.targets()
    assert targets == {k: m.default for k, m in session.motors.items()}
    targets[("A", "0")] = 0
    assert session.target("A", "0") == DEMO.motor_by_id("jaw").default_value
