"""Fault-test holes in the engine, each through the real path: a board on a real pty."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

import pytest
import test_session_live
from conftest import BoardPeer, wait_until
from test_session_live import DEMO, FAST, Events, wait_ready

from creature_tui.errors import TransportError
from creature_tui.protocol import LinkState
from creature_tui.session import EstopSent, Notice, Session, SessionOptions
from creature_tui.sim import SimOptions
from creature_tui.transport import port as port_module
from creature_tui.transport.opener import PortOpener

start = test_session_live.start  # the fixture: sessions with an Events listener


def test_estop_is_the_next_thing_a_wedged_board_reads(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    # A board that stops reading while its port stays open (a wedged USB task): the frames
    # queue in the kernel. When it reads again, ESTOP must come before the stale frames. A
    # pty's line discipline keeps the 4 KiB it has already taken from us (no call reaches
    # them); everything behind them is discarded (tcflush) or was never written.
    peer = board_factory("pty", FAST)
    session, events = start(DEMO, {"A": peer.url})
    wait_until(lambda: len(peer.lines(b"POS")) >= 3)
    peer.stalled = True
    time.sleep(0.05)  # the peer's loop has seen the flag
    seen = len(peer.arrivals)
    time.sleep(2.0)  # a hundred frames (6 kB) for the kernel, before the PING goes unanswered
    session.estop("wedged board")
    wait_until(lambda: events.of(EstopSent))
    peer.stalled = False
    wait_until(lambda: [line for line in peer.lines() if b"ESTOP" in line], timeout=3)
    after = [line for _, line in peer.arrivals[seen:]]
    first = next(i for i, line in enumerate(after) if b"ESTOP" in line)
    stale = sum(len(line) + 1 for line in after[:first])
    assert stale <= 4096, f"{stale} bytes of stale frames before ESTOP"
    assert b"\x07ESTOP" in after[first], "a bell first: a line cut in half cannot swallow it"


def test_ready_in_the_same_write_as_init_is_not_taken(
    board_factory: Callable[..., BoardPeer], start: Callable[..., Any]
) -> None:
    peer = board_factory("pty", SimOptions(silent_after=0.0))  # a scripted board
    session, events = start(DEMO, {"A": peer.url}, arm=False)
    peer.send_raw(b"INIT\t4\nREADY\t1\n")  # READY before our CONFIG could have been read
    wait_until(lambda: peer.lines(b"CONFIG"))
    time.sleep(0.3)
    assert LinkState.READY not in events.states()
    assert session.arm("test") is None
    time.sleep(0.1)
    assert not session.armed, "nothing is READY: arming is refused"
    peer.send_raw(b"READY\t1\n")  # the answer to our CONFIG
    wait_ready(session, events)


def test_an_open_stays_busy_until_its_result_is_taken(
    board_factory: Callable[..., BoardPeer],
) -> None:
    # The spurious "port busy" with two boards: the engine started a second open of a port
    # whose first open had finished but had not been picked up yet.
    peer = board_factory("pty", FAST)
    opener = PortOpener()
    try:
        opener.start("A", peer.url, None)
        wait_until(lambda: not opener._threads["A"].is_alive())
        assert opener.busy("A"), "its port waits to be taken: no second open"
        (result,) = opener.results()
        assert result.port is not None and not opener.busy("A")
        result.port.close()
    finally:
        opener.close()


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_two_boards_start_without_a_spurious_busy_port(
    mode: str, board_factory: Callable[..., BoardPeer]
) -> None:
    peers = {m: board_factory("pty", FAST) for m in "AB"}
    ports = {m: p.url for m, p in peers.items()}
    for _ in range(8):
        session = Session(None, ports, SessionOptions(mode=mode))  # type: ignore[arg-type]
        events = Events()
        session.subscribe(events)
        session.start()
        try:
            wait_until(lambda ev=events: all(LinkState.WAITING_INIT in ev.states(m) for m in "AB"))
            failed = [n.text for n in events.of(Notice) if n.kind == "open-failed"]
            assert not failed
        finally:
            session.stop()


def test_a_port_that_does_not_open_in_time_is_named(
    monkeypatch: pytest.MonkeyPatch, board_factory: Callable[..., BoardPeer]
) -> None:
    peer = board_factory("pty", FAST)
    real_open = port_module.open_port

    def slow_open(url: str) -> Any:
        time.sleep(1.0)  # a black-holed TCP port: the connect hangs
        return real_open(url)

    monkeypatch.setattr(port_module, "open_port", slow_open)
    session = Session(None, {"A": peer.url}, SessionOptions(open_timeout=0.3))
    with pytest.raises(TransportError) as info:
        session.start()
    assert peer.url in str(info.value) and "module A" in str(info.value)
    assert "did not open within 0.3 s" in str(info.value)
    assert os.path.exists(peer.link)
