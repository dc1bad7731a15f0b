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
