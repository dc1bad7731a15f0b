"""Shared helpers for the console tests: a fixed event script, a fixed clock, `until`."""

from __future__ import annotations

import contextlib
import inspect
import time
import weakref
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any, TypeVar

from textual.css.query import NoMatches
from textual.pilot import Pilot
from textual.screen import Screen
from textual.widget import Widget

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


def make_app(session: Session | None, tmp_path: Path, **kwargs: object) -> CreatureApp:
    kwargs.setdefault("clock", lambda: T0 + 2.0)
    kwargs.setdefault("t0", T0)
    app = CreatureApp(session, settings_dir=tmp_path / "settings", **kwargs)  # type: ignore[arg-type]
    _keep_notes(app)
    return app


_NOTES: weakref.WeakKeyDictionary[CreatureApp, list[str]] = weakref.WeakKeyDictionary()


def _keep_notes(app: CreatureApp) -> None:
    """Keep every notification the app shows: Textual forgets one once it has timed out
    (5 s), which a busy host can take between a key and the test's look."""
    notes: list[str] = []
    show = app.notify

    def notify(message: str, *args: Any, **kwargs: Any) -> None:
        notes.append(str(message))
        show(message, *args, **kwargs)

    app.notify = notify  # type: ignore[method-assign]
    _NOTES[app] = notes


def said(app: CreatureApp) -> list[str]:
    """The notifications the console has shown, oldest first (all of them, for an app from
    make_app; the ones not yet timed out otherwise)."""
    if app in _NOTES:
        return list(_NOTES[app])
    return [n.message for n in app._notifications]


class ScriptedConsole:
    """The console on a session nothing runs, fed by the test (`script`, `session.emit`):
    the set-up most console tests share, as the `scripted` fixture.

    Set `creature` (the demo creature by default) before the first use of `session`;
    change the session (stand-ins for its intents) before `make` or `run`.
    """

    def __init__(self, tmp_path: Path) -> None:
        self.tmp_path = tmp_path
        self.creature: Creature | None = demo_creature()
        self._session: Session | None = None
        self._app: CreatureApp | None = None

    @property
    def session(self) -> Session:
        if self._session is None:
            self._session = unstarted_session(self.creature)
        return self._session

    @property
    def app(self) -> CreatureApp:
        assert self._app is not None, "make() or run() the console first"
        return self._app

    def make(self, **kwargs: object) -> CreatureApp:
        """The app on `session` (make_app's fixed clock and settings folder)."""
        self._app = make_app(self.session, self.tmp_path, **kwargs)
        return self._app

    @contextlib.asynccontextmanager
    async def run(
        self, size: tuple[int, int] = (120, 40), *, feed: bool = True, **kwargs: object
    ) -> AsyncIterator[Pilot[int]]:
        """Run the app (made now from `kwargs` unless `make` made it) headless at `size`;
        with `feed`, the fixed `script` goes in first and is drawn (`refresh_now`)."""
        app = self._app if self._app is not None else self.make(**kwargs)
        async with app.run_test(headless=True, size=size) as pilot:
            if feed:
                script(self.session)
                app.refresh_now()
            yield pilot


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


UNTIL_S = 10.0  # a deadline, not a delay: `until` returns as soon as its condition holds
PUMP_S = 0.01  # how long each turn lets the app's messages, timers and workers run

T = TypeVar("T")
S = TypeVar("S", bound=Screen[Any])


def _described(condition: Callable[[], object]) -> str:
    """The condition as the test wrote it (a lambda's source), for the failure message."""
    try:
        source = " ".join(inspect.getsource(condition).split())
    except (OSError, TypeError):
        return repr(condition)
    at = source.find("lambda")
    return source[at:] if at >= 0 else source


async def until(
    pilot: Pilot[Any],
    condition: Callable[[], T],
    what: str | Callable[[], str] = "",
    timeout: float = UNTIL_S,
) -> T:
    """Pump the app until `condition()` is truthy and return its value; after `timeout`
    seconds fail the test, saying what it waited for and what it saw last.

    The console's tests wait for the effect they are about to assert (a value on the
    screen, an event from the session, a line at the board), never for the app to look
    idle: a process waiting for a CPU looks idle too. A widget not mounted yet (NoMatches)
    counts as "not yet".
    """
    deadline = time.monotonic() + timeout
    while True:
        try:
            value = condition()
        except NoMatches as err:
            value, seen = None, f"no widget yet ({err})"  # type: ignore[assignment]
        else:
            seen = repr(value)
        if value:
            return value
        if time.monotonic() > deadline:
            said = what() if callable(what) else what  # a callable says the state it sees
            raise AssertionError(
                f"waited {timeout} s for {said or _described(condition)}; last saw {seen}"
            )
        await pilot.pause(PUMP_S)  # its queued messages first, then its timers


async def screen_of(pilot: Pilot[Any], kind: type[S]) -> S:
    """Wait until the app shows a screen of `kind` with its widgets mounted; return it."""
    app = pilot.app

    def up() -> S | None:
        screen = app.screen
        return screen if isinstance(screen, kind) and screen.is_mounted else None

    return await until(pilot, up, f"a mounted {kind.__name__}")


async def shown(pilot: Pilot[Any], selector: str) -> Widget:
    """Wait until the current screen has a widget matching `selector` laid out with room on
    the screen (where a click lands on it); return it."""
    return await until(pilot, lambda: _laid_out(pilot.app.screen.query_one(selector)), selector)


def _laid_out(widget: Widget) -> Widget | None:
    return widget if widget.region else None
