"""Installing the safety listeners on a session: watchdog, stale data, reconciliation."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from typing import Protocol

from creature_tui.config.model import Creature, Safety
from creature_tui.safety.reconcile import Reconciler, Reconciliation
from creature_tui.safety.stale import StaleTracker
from creature_tui.safety.watchdog import Reading, Watchdog
from creature_tui.session.events import (
    Direction,
    Event,
    LineIO,
    Listener,
    MessageReceived,
)
from creature_tui.session.ingest import LineCounts
from creature_tui.session.plan import ModulePlan

_IN = Direction.IN
CHECK_PERIOD = 0.1  # how often held limits and overdue types are judged, seconds


class SafetySession(Protocol):
    """What the safety listeners need of a session (creature_tui.session.Session has it)."""

    plans: list[ModulePlan]
    creature: Creature | None

    def subscribe(self, listener: Listener) -> None: ...
    def emit(self, event: Event) -> None: ...
    def every(self, period: float, callback: Callable[[float], None]) -> None: ...
    def estop(self, reason: str = ...) -> None: ...
    def line_counts(self, module: str) -> LineCounts: ...
    def add_arm_guard(self, guard: Callable[[], str | None]) -> None: ...


class _Part(Listener, Protocol):
    """One of the handle's parts: the events and the message types it reads."""

    accepts: frozenset[type]
    MESSAGES: frozenset[type]


class SafetyHandle:
    """The session's safety listeners behind one listener, and the queries the console needs.

    It judges; it does not hold the creature still. The engine disarms on a lost link
    (ModuleLost), and the watchdog's latch is kept by one arm guard (`install_safety`):
    while `tripped`, `Session.arm` refuses until `reset()`. An ESTOP has already halted
    every open board, and a board back from its power cycle comes back disarmed: it needs
    no second ESTOP (each one costs the operator another power cycle).

    Events and the timer arrive on the dispatch thread; the queries and `reset()` come from
    the UI's: one re-entrant lock keeps them apart (re-entrant, since what the handle
    emits comes back to it through the session).
    """

    def __init__(
        self,
        session: SafetySession,
        safety: Safety,
        clock: Callable[[], float] = time.monotonic,
        periods: Mapping[str, float] | None = None,
    ) -> None:
        self.session = session
        self.clock = clock
        emit = session.emit
        self.watchdog = Watchdog(safety, emit, session.estop)
        dxl = [p.module for p in session.plans if p.needs_dynamixel]
        self.staleness = StaleTracker(emit, periods, dxl)
        self.reconciler = Reconciler(emit, lambda module: session.line_counts(module).lines_in)
        # Which parts take which event, by exact type, and which message types each reads:
        # at 20,000 lines a second most events are LOG messages that no part reads, and
        # asking every part about each cost more than all the judging.
        parts: tuple[_Part, ...] = (self.watchdog, self.staleness, self.reconciler)
        kinds = {k for p in parts for k in p.accepts}
        self._routes: dict[type, tuple[Listener, ...]] = {
            k: tuple(p for p in parts if k in p.accepts) for k in kinds
        }
        self._parts = tuple(p for p in parts if MessageReceived in p.accepts)
        self._by_message: dict[type, tuple[Listener, ...]] = {}
        self.accepts: frozenset[type] = frozenset(kinds)
        # Only sent lines as LineIO: the session counts the received ones for the reconciler.
        self.received_lines = False
        self._lock = threading.RLock()

    @property
    def tripped(self) -> str | None:
        """The watchdog's ESTOP reason while latched, else None."""
        return self.watchdog.tripped

    def reset(self) -> None:
        """Release the watchdog's latch; the console calls this when the operator re-arms."""
        with self._lock:
            self.watchdog.reset(self.clock())

    def stale(self, module: str) -> dict[str, float]:
        """The module's overdue message types (BSENSE, DSENSE, STATS, PONG) and their ages."""
        with self._lock:
            return self.staleness.stale(module, self.clock())

    def ages(self, module: str) -> dict[str, float]:
        """Seconds since each expected message type last arrived."""
        with self._lock:
            return self.staleness.ages(module, self.clock())

    def reconciliation(self, module: str) -> Reconciliation | None:
        """The figures of the module's latest STATS interval (None before two STATS)."""
        with self._lock:
            return self.reconciler.latest(module)

    def readings(self) -> list[Reading]:
        """The watchdog's latest readings, with their warning and hold state."""
        with self._lock:
            return self.watchdog.readings()

    def check(self, now: float) -> None:
        """Judge held limits and overdue types (the session's timer calls it)."""
        with self._lock:
            self.watchdog.check(now)
            self.staleness.check(now)

    def on_event(self, event: Event) -> None:
        if type(event) is MessageReceived:
            parts = self._by_message.get(type(event.message))
            if parts is None:
                parts = self._message_parts(type(event.message))
            if not parts:
                return  # no part reads it, and a message is no arm nor READY to hold back
            with self._lock:
                for part in parts:
                    part.on_event(event)
            return
        if type(event) is LineIO and event.direction is _IN:
            return  # built for a recording; the reconciler has the session's count of them
        with self._lock:
            self._on_event(event)

    def _message_parts(self, kind: type) -> tuple[Listener, ...]:
        parts = tuple(p for p in self._parts if any(b in p.MESSAGES for b in kind.__mro__))
        self._by_message[kind] = parts
        return parts

    def _on_event(self, event: Event) -> None:
        for part in self._routes.get(type(event), ()):
            part.on_event(event)

    def arm_refusal(self) -> str | None:
        """Why arming must wait: the watchdog's latch, until `reset()`; None when it may."""
        tripped = self.tripped
        return None if tripped is None else f"watchdog tripped ({tripped}); re-arm first"


def install_safety(
    session: SafetySession,
    safety: Safety | None = None,
    clock: Callable[[], float] = time.monotonic,
    *,
    periods: Mapping[str, float] | None = None,
    check_period: float = CHECK_PERIOD,
) -> SafetyHandle:
    """Subscribe the safety listeners and their timer; call before `session.start()`.

    `safety` defaults to the session creature's limits (PROTOCOL.md's defaults without one);
    `periods` overrides the expected period of BSENSE, DSENSE and STATS.
    """
    if safety is None:
        safety = session.creature.safety if session.creature is not None else Safety()
    handle = SafetyHandle(session, safety, clock, periods)
    session.subscribe(handle)
    session.add_arm_guard(handle.arm_refusal)  # the latch's one keeper, whoever asks to arm
    # The session's timer passes its own now; we judge on our clock so that it is one clock.
    session.every(check_period, lambda _now: handle.check(clock()))
    return handle
