"""The engine's handle: a child process that outlives no session and leaves no port open."""

from __future__ import annotations

import contextlib
import queue
from collections.abc import Callable

import pytest
from conftest import BoardPeer, wait_until

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol.state import LinkState
from creature_tui.session import (
    ArmedChanged,
    EngineOptions,
    LinkStateChanged,
    ModulePlan,
    Notice,
    build_plans,
    runner,
)
from creature_tui.session.commands import Arm, PortOpened, Stop
from creature_tui.session.runner import EngineHandle
from creature_tui.sim import SimOptions


def _events_until(
    handle: EngineHandle,
    kind: type,
    timeout: float = 5.0,
    where: Callable[[object], bool] = lambda item: True,
) -> list[object]:
    """Read the engine's event batches until an item of `kind` (PortOpened, ...) arrives."""
    seen: list[object] = []

    def arrived() -> bool:
        with contextlib.suppress(queue.Empty):
            seen.extend(handle.events.get(timeout=0.01) or [])
        return any(isinstance(i, kind) and where(i) for i in seen)

    wait_until(arrived, timeout=timeout)
    return seen


@pytest.mark.parametrize("mode", ["thread", "process"])
def test_the_engine_ends_when_the_session_goes_away(
    mode: str, board_factory: Callable[..., BoardPeer]
) -> None:
    peer = board_factory("pty", SimOptions(init_period=0.2))
    handle = EngineHandle([ModulePlan("A", peer.url)], EngineOptions(), mode)  # type: ignore[arg-type]
    try:
        _events_until(handle, PortOpened)
        wait_until(lambda: peer.board.state.value != "closed")
        handle._commands.close()  # as if the session died: no Stop, just a closed pipe
        handle._estop.close()
        assert handle.join(5.0), "the engine noticed and ended"
        wait_until(lambda: peer.board.state.value == "closed")  # and it closed the port
    finally:
        handle.close()


def test_a_session_that_stops_reading_never_holds_a_frame_or_an_estop(
    board_factory: Callable[..., BoardPeer],
) -> None:
    peer = board_factory("pty", SimOptions(init_period=0.2, flood=5000))
    plans = build_plans(load_creature(demo_creature_path()), {"A": peer.url}, (3, 4))
    handle = EngineHandle(plans, EngineOptions(), "thread")
    try:
        # Arming is refused until a module is READY, so wait for the engine to see READY
        # (not just for the board to see CONFIG: under load the board's READY is still in flight).
        seen = _events_until(
            handle,
            LinkStateChanged,
            where=lambda i: i.state is LinkState.READY,  # type: ignore[attr-defined]
        )
        handle.send(Arm(True, "test"))
        wait_until(lambda: peer.lines(b"POS"))
        del seen
        # From here on nobody reads the events: the engine must neither wait nor grow for ever.
        start = len(peer.lines(b"POS"))
        wait_until(lambda: len(peer.lines(b"POS")) >= start + 100, timeout=10)
        handle.estop("test")
        wait_until(lambda: peer.lines(b"ESTOP"), timeout=2)
    finally:
        handle.send(Stop())
        with contextlib.suppress(queue.Empty):  # let the engine finish its end of stream
            while handle.events.get(timeout=1.0) is not None:
                pass
        handle.join(5.0)
        handle.close()


def test_an_arm_asked_before_an_estop_never_arms_after_it(
    board_factory: Callable[..., BoardPeer],
) -> None:
    # ESTOP has its own channel and is read first: an arm asked (its guards passed) just
    # before a watchdog's ESTOP can reach the engine after it.
    peer = board_factory("pty", SimOptions(init_period=0.2))
    plans = build_plans(load_creature(demo_creature_path()), {"A": peer.url}, (3, 4))
    handle = EngineHandle(plans, EngineOptions(), "thread")
    try:
        _events_until(handle, LinkStateChanged, where=lambda i: i.state is LinkState.READY)  # type: ignore[attr-defined]
        handle.estop("watchdog")
        handle.send(Arm(True, "asked before the ESTOP", 0))
        words = "cannot arm: an ESTOP came after the arm was asked"
        seen = _events_until(handle, Notice, where=lambda i: i.text == words)  # type: ignore[attr-defined]
        assert not [i for i in seen if isinstance(i, ArmedChanged) and i.armed]
    finally:
        handle.send(Stop())
        handle.join(5.0)
        handle.close()


def test_engines_fork_from_a_server_on_linux_and_spawn_elsewhere(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(runner.sys, "platform", "linux")
    assert runner._context().get_start_method() == "forkserver"
    for platform in ("darwin", "win32"):
        monkeypatch.setattr(runner.sys, "platform", platform)
        assert runner._context().get_start_method() == "spawn"
