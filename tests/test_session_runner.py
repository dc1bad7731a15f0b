"""The engine's handle: a child process that outlives no session and leaves no port open."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from conftest import BoardPeer, wait_until

from creature_tui.session import EngineOptions, ModulePlan
from creature_tui.session.runner import EngineHandle
from creature_tui.sim import SimOptions


def _events_until(handle: EngineHandle, kind: str, timeout: float = 5.0) -> list[object]:
    """Read the engine's event batches until an item of `kind` ("opened", ...) arrives."""
    seen: list[object] = []

    def arrived() -> bool:
        while handle.events.poll(0.01):
            seen.extend(handle.events.recv() or [])
        return any(isinstance(i, tuple) and i[0] == kind for i in seen)

    wait_until(arrived, timeout=timeout)
    return seen


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_the_engine_ends_when_the_session_goes_away(
    mode: str, board_factory: Callable[..., BoardPeer]
) -> None:
    peer = board_factory("pty", SimOptions(init_period=0.2))
    handle = EngineHandle([ModulePlan("A", peer.url)], EngineOptions(), mode)  # type: ignore[arg-type]
    try:
        _events_until(handle, "opened")
        wait_until(lambda: peer.board.state.value != "closed")
        handle._ctrl.close()  # as if the session died: no "stop", just a closed pipe
        handle._estop.close()
        assert handle.join(5.0), "the engine noticed and ended"
        wait_until(lambda: peer.board.state.value == "closed")  # and it closed the port
    finally:
        handle.close()


def test_a_session_that_stops_reading_never_holds_a_frame_or_an_estop(
    board_factory: Callable[..., BoardPeer],
) -> None:
    from creature_tui.config import demo_creature_path, load_creature
    from creature_tui.session import build_plans

    peer = board_factory("pty", SimOptions(init_period=0.2, flood=5000))
    plans = build_plans(load_creature(demo_creature_path()), {"A": peer.url}, (3, 4))
    handle = EngineHandle(plans, EngineOptions(), "thread")
    try:
        seen = _events_until(handle, "opened")
        wait_until(lambda: peer.lines(b"CONFIG"))
        handle.send("arm", True, "test")
        wait_until(lambda: peer.lines(b"POS"))
        del seen
        # From here on nobody reads the event pipe: its 64 KiB fill in a few ms of flood.
        start = len(peer.lines(b"POS"))
        wait_until(lambda: len(peer.lines(b"POS")) >= start + 100, timeout=10)
        handle.estop("test")
        wait_until(lambda: peer.lines(b"ESTOP"), timeout=2)
    finally:
        handle.send("stop")
        while handle.events.poll(0.05):  # let the engine finish its end of stream
            if handle.events.recv() is None:
                break
        handle.join(5.0)
        handle.close()
