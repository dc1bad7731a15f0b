"""install_safety and SafetyHandle: wiring, the latch's arm guard, the queries."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from creature_tui.config import Safety, Threshold, parse_creature
from creature_tui.protocol import BoardSensors, LinkState
from creature_tui.safety.handle import CHECK_PERIOD, install_safety
from creature_tui.session import (
    ArmedChanged,
    Event,
    LinkStateChanged,
    Listener,
    MessageReceived,
    ModuleLost,
    ModulePlan,
    Notice,
    SafetyAlert,
    StaleChanged,
    build_plans,
)
from creature_tui.session.ingest import LineCounts


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class Recorder:
    """The session seam install_safety needs, recording what the handle asks of it."""

    def __init__(self, plans: list[ModulePlan], creature: Any = None) -> None:
        self.plans = plans
        self.creature = creature
        self.armed = False
        self.listeners: list[Listener] = []
        self.timers: list[tuple[float, Callable[[float], None]]] = []
        self.events: list[Event] = []
        self.calls: list[tuple[str, str]] = []
        self.guards: list[Callable[[], str | None]] = []

    def subscribe(self, listener: Listener) -> None:
        self.listeners.append(listener)

    def emit(self, event: Event) -> None:
        self.events.append(event)
        for listener in self.listeners:
            listener.on_event(event)

    def every(self, period: float, callback: Callable[[float], None]) -> None:
        self.timers.append((period, callback))

    def estop(self, reason: str = "operator") -> None:
        self.calls.append(("estop", reason))

    def add_arm_guard(self, guard: Callable[[], str | None]) -> None:
        self.guards.append(guard)

    def line_counts(self, module: str) -> LineCounts:
        return LineCounts()

    def tick(self) -> None:
        for _, callback in self.timers:
            callback(-1.0)  # the handle judges on its own clock, not on this


def rig(safety: Safety | None = None) -> tuple[Recorder, Any, Clock]:
    session = Recorder([ModulePlan("A", "sim://", needs_dynamixel=True)])
    clock = Clock()
    handle = install_safety(session, safety, clock)
    session.emit(LinkStateChanged("A", 0.0, LinkState.READY, "READY"))
    return session, handle, clock


def hot(session: Recorder, t: float, temp: float = 210.0) -> None:
    session.emit(MessageReceived("A", t, BoardSensors(temp, {"MP_IN": (7.0, 0.1, 0.7)})))


def test_install_subscribes_one_listener_and_one_timer() -> None:
    session, handle, _ = rig()
    assert session.listeners == [handle]
    assert [period for period, _ in session.timers] == [CHECK_PERIOD]


def test_the_timer_judges_on_the_injected_clock() -> None:
    session, handle, clock = rig(Safety(board_temp_f=Threshold(180, 200, 1.0)))
    hot(session, 0.0)
    clock.now = 0.99
    session.tick()
    assert session.calls == []
    clock.now = 1.0
    session.tick()
    reason = "watchdog: module A board temperature 210.0 °F over its 200 °F limit for 1 s"
    assert session.calls == [("estop", reason)]
    assert handle.tripped == reason
    assert [e.severity for e in session.events if isinstance(e, SafetyAlert)] == [
        "warning",
        "limit",
    ]


def test_safety_defaults_to_the_creatures_then_protocols() -> None:
    creature = parse_creature(
        {
            "name": "t",
            "motors": [{"id": "j", "pin": 0, "min": 1000, "max": 2000}],
            "safety": {"board_temp_f": {"limit": 190, "hold_s": 2}},
        },
        "t.yaml",
    )
    session = Recorder(build_plans(creature, {"A": "sim://"}, (3, 4)), creature)
    handle = install_safety(session)
    assert handle.watchdog.safety.board_temp_f == Threshold(180.0, 190.0, 2.0)
    bare = install_safety(Recorder([]))
    assert bare.watchdog.safety == Safety()


def test_a_lost_module_is_the_engines_to_disarm() -> None:
    session, _, _ = rig()
    session.armed = True
    session.emit(ModuleLost("A", 5.0, True, 3.2))
    assert session.calls == []  # the engine disarms a lost link itself (test_session_live)


def test_while_tripped_arming_is_refused_and_nothing_is_stopped_twice() -> None:
    session, handle, clock = rig(Safety(board_temp_f=Threshold(180, 200, 1.0)))
    [guard] = session.guards
    assert guard() is None
    hot(session, 0.0)
    hot(session, 1.0)
    assert [c[0] for c in session.calls] == ["estop"]
    assert guard() == f"watchdog tripped ({handle.tripped}); re-arm first"
    # The board comes back from its power cycle, READY and disarmed: it needs no second
    # ESTOP (another power cycle); the refusal to arm is what keeps it still.
    session.emit(LinkStateChanged("A", 3.0, LinkState.READY, "READY"))
    session.emit(ArmedChanged(3.5, True, "a stale arm"))
    assert [c[0] for c in session.calls] == ["estop"]
    assert not [n for n in session.events if isinstance(n, Notice)]
    clock.now = 4.0
    handle.reset()
    assert handle.tripped is None and guard() is None
    hot(session, 4.9)  # still hot: the hold counts from the reset
    assert len(session.calls) == 1
    hot(session, 5.0)
    assert [c[0] for c in session.calls] == ["estop", "estop"]


def test_stale_and_readings_queries_use_the_clock() -> None:
    session, handle, clock = rig()
    hot(session, 0.5, temp=90.0)
    clock.now = 3.4
    session.tick()
    assert handle.stale("A") == {"DSENSE": 3.4}  # needed for a Dynamixel; BSENSE is fresh
    assert [e.kind for e in session.events if isinstance(e, StaleChanged)] == ["DSENSE"]
    assert round(handle.ages("A")["BSENSE"], 9) == 2.9
    assert {r.name: r.value for r in handle.readings()}["board_temp_f"] == 90.0
    assert handle.reconciliation("A") is None
