"""Shared helpers for the console tests: a fixed event script, a fixed clock, wait_until."""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator, Callable
from pathlib import Path

from textual.pilot import Pilot

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.config.model import Creature
from creature_tui.protocol import (
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    LinkState,
    Log,
    LogLevel,
    MotorSensors,
    Stats,
)
from creature_tui.session import (
    LinkStateChanged,
    MessageReceived,
    Notice,
    PingMeasured,
    Session,
    SessionOptions,
)
from creature_tui.session.events import Level
from creature_tui.ui.app import CreatureApp

SIM_URL = "sim://?board-version=4&seed=1&init-delay=0.05"
T0 = 1000.0  # the fixed clock of scripted tests: events happen just after it


def demo_creature() -> Creature:
    return load_creature(demo_creature_path())


def unstarted_session(creature: Creature | None = None) -> Session:
    """A session whose events the test feeds by hand (`session.emit`): nothing runs."""
    return Session(creature, {"A": SIM_URL}, SessionOptions(mode="thread"))


def sim_session(creature: Creature | None = None, url: str = SIM_URL) -> Session:
    """A real session on the simulator, its engine (and the sim:// board) in a child process
    as the console has it; the caller stops it. In the test's own process the board would
    keep Pilot from ever seeing the app idle: each key press would wait out its 1 s limit."""
    return Session(creature, {"A": url}, SessionOptions(mode="process"))


@contextlib.asynccontextmanager
async def running(
    session: Session, app: CreatureApp, size: tuple[int, int]
) -> AsyncIterator[Pilot[int]]:
    """Start `session`, run `app` headless at `size`; however the test ends, stop `session`."""
    session.start()
    try:
        async with app.run_test(headless=True, size=size) as pilot:
            yield pilot
    finally:
        session.stop()


def make_app(session: Session, tmp_path: Path, **kwargs: object) -> CreatureApp:
    kwargs.setdefault("clock", lambda: T0 + 2.0)
    kwargs.setdefault("t0", T0)
    return CreatureApp(session, settings_dir=tmp_path / "settings", **kwargs)  # type: ignore[arg-type]


def dsense(temp: float = 90.0, load: int = 100, online: bool = True) -> DynamixelSensors:
    return DynamixelSensors({
        "D1": DynamixelReading(temp, load, 7400, 2048, True),
        "D2": DynamixelReading(temp + 1, -load, 7400, 2050, online),
        "D3": DynamixelReading(temp, 0, 7400, 2050, True),
    })  # fmt: skip


def script(session: Session, *, ready: bool = True, t: float = T0) -> None:
    """Feed a fixed, plausible second of a version-4 board into the session's listeners."""
    emit = session.emit
    emit(LinkStateChanged("A", t, LinkState.WAITING_INIT, "port open"))
    emit(LinkStateChanged("A", t + 0.1, LinkState.CONFIGURING, "INIT 4", 4))
    if ready:
        emit(LinkStateChanged("A", t + 0.2, LinkState.READY, "READY", 4))
    for i in range(10):
        emit(MessageReceived("A", t + 0.1 * i, BoardSensors(
            82.0 + i * 0.1, {"VBUS": (5.0, 0.2, 1.0 + i * 0.01), "MP_IN": (7.4, 0.4, 2.7 + i * 0.1),
                             "3V3": (3.3, 0.05, 0.17)})))  # fmt: skip
        emit(MessageReceived("A", t + 0.1 * i, MotorSensors(
            {"M0": (1100.0, 5.0, 0.03, 0.16), "M1": (1500.0, 5.0, 0.03, 0.15)})))  # fmt: skip
        emit(MessageReceived("A", t + 0.1 * i, dsense(86.0 + i, 20 + 10 * i)))
    emit(PingMeasured("A", t + 0.5, 0.004))
    emit(MessageReceived("A", t + 0.6, Stats({"HEAP_FREE": 1000, "CHKFAIL": 0, "TEMP": 82.1})))
    emit(MessageReceived("A", t + 0.7, Stats({"HEAP_FREE": 990, "CHKFAIL": 2, "TEMP": 82.3,
                                              "NEW_ONE": 7})))  # fmt: skip
    emit(MessageReceived("A", t + 0.8, Log(800, LogLevel.INFO, "We heard the bell!")))
    emit(MessageReceived("A", t + 0.9, Log(900, LogLevel.WARNING, "voltage sagging")))
    emit(MessageReceived("A", t + 0.95, Log(950, LogLevel.VERBOSE, "tick")))
    emit(Notice("A", t + 0.99, Level.INFO, "module A: CONFIG sent", "config-sent"))


async def wait_until(condition: Callable[[], bool], timeout: float = 5.0) -> None:
    """Poll `condition` on the event loop until true; fail after `timeout` seconds.

    pilot.pause() waits for the app to go idle, which a busy background thread delays.
    """
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {condition}")
        await asyncio.sleep(0.02)
