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
    wait_until(lambda: session.halted() == ["A"])
    peer.board.power_cycle()  # the operator unplugs the board's power
    wait_until(lambda: events.states().count(LinkState.READY) >= 2)
    assert session.halted() == [] and not session.armed, "back, READY, and not armed"
    assert notices(events, "power-cycled")
    assert peer.board.state.value == "ready"
