"""What the real firmware does, through a session and the simulator on a real pty: a board
power-cycled after an ESTOP comes back whatever it logs, and a version-4 board's reset
request (INIT on the open port) leaves its Dynamixels with torque once armed again."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from conftest import BoardPeer, wait_until
from test_session_live import Events, start  # noqa: F401 (start: a fixture)

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import LinkState
from creature_tui.session import Notice, Session
from creature_tui.sim import SimOptions

DEMO = load_creature(demo_creature_path())  # module A: a version-4 board, servos and Dynamixels


@pytest.fixture
def armed_demo(
    board_factory: Callable[..., BoardPeer],
    start: Callable[..., Any],  # noqa: F811 (test_session_live's fixture)
) -> Callable[[SimOptions], tuple[Session, Events, BoardPeer]]:
    """The demo creature on a simulated board over a pty, READY and armed."""

    def make(options: SimOptions) -> tuple[Session, Events, BoardPeer]:
        peer = board_factory("pty", options)
        session, events = start(DEMO, {"A": peer.url})
        return session, events, peer

    return make


def notices(events: Events, kind: str) -> list[Notice]:
    return [n for n in events.of(Notice) if n.kind == kind]


def test_a_power_cycled_board_that_logs_at_info_comes_back_ready(
    armed_demo: Callable[..., Any],
) -> None:
    # A board at info says nothing timed before its INIT: the host's CONFIG goes out first and
    # the restarted clock shows in the CONFIG's own logs, ahead of the READY that answers it.
    session, events, peer = armed_demo(SimOptions(init_delay=0.05, log_level="info"))
    wait_until(lambda: len(peer.lines(b"POS")) >= 5)
    session.estop("test")
    wait_until(lambda: session.halted() == ["A"] and peer.board.halted)  # the board has it
    peer.board.power_cycle()  # the operator unplugs the board's power
    wait_until(lambda: events.states().count(LinkState.READY) >= 2)
    assert session.halted() == [] and not session.armed, "back, READY, and not armed"
    assert notices(events, "power-cycled")
    assert peer.board.state.value == "ready"


def test_a_reset_request_reopens_the_port_so_the_dynamixels_get_torque(
    armed_demo: Callable[..., Any],
) -> None:
    session, events, peer = armed_demo(SimOptions(init_delay=0.05, init_period=0.2))
    wait_until(lambda: len(peer.lines(b"POS")) >= 5 and peer.board.body.torque)
    configs = len(peer.lines(b"CONFIG"))
    peer.board.inject("reset_request")  # INIT again on the open port, the first frame kept
    wait_until(lambda: events.states().count(LinkState.READY) >= 2)
    assert not session.armed, "a board reset disarms"
    session.arm("again")
    session.set_target("A", "D1", 1500)
    frames = len(peer.lines(b"POS"))
    wait_until(lambda: len(peer.lines(b"POS")) >= frames + 10)
    assert peer.board.body.torque, "torque back with the first frame of a new connection"
    wait_until(lambda: abs(peer.board.body.dxl[1].position - 1500) < 50)
    assert notices(events, "reopen"), "the port was closed and opened before the CONFIG"
    after_reset = events.states()[events.states().index(LinkState.READY) + 1 :]
    assert after_reset[:2] == [LinkState.CONFIGURING, LinkState.DISCONNECTED]
    assert len(peer.lines(b"CONFIG")) == configs + 1, "one CONFIG, after the reopen"
    # The board's log said it at once: it dropped the frames of a moment, not of its INIT's
    # timer period (0.2 s here: ten frames).
    dropped = [line for line in events.board_logs() if "dropping position message" in line]
    assert len(dropped) <= 3, dropped
