"""The safety listeners end to end: a real session on a real pty against the simulated board."""

from __future__ import annotations

import dataclasses
import io
import json
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest
from conftest import wait_until

from creature_tui.config import Creature, parse_creature
from creature_tui.headless import run_headless
from creature_tui.protocol import BoardSensors, DynamixelSensors, LinkState
from creature_tui.safety.handle import SafetyHandle, install_safety
from creature_tui.session import (
    ArmedChanged,
    EngineOptions,
    EstopSent,
    Event,
    LinkStateChanged,
    MessageReceived,
    Notice,
    PingMeasured,
    SafetyAlert,
    Session,
    SessionOptions,
    StaleChanged,
)
from creature_tui.sim import BoardState, PtyBoardServer, SimOptions

HOLD_S = 0.5
LATE_S = 0.5  # "not much after": ESTOP within hold + this of the first reading over
WORDS = {
    "temp": ("board temperature", "°F"),
    "power": ("motor power in (MP_IN)", "W"),
}


def creature(**safety: dict[str, float]) -> Creature:
    return parse_creature(
        {
            "name": "safety test",
            "board_version": {"A": 4},
            "motors": [
                {"id": "jaw", "pin": 0, "min": 1000, "max": 2000},
                {"id": "neck", "dxl_id": 1, "min": 1000, "max": 3000},
                {"id": "tail", "dxl_id": 2, "min": 1000, "max": 3000},
            ],
            "safety": safety,
        },
        "safety-test.yaml",
    )


class Rig:
    """A started session on a PtyBoardServer, every event recorded, safety installed."""

    def __init__(self, sim: SimOptions, creature: Creature, engine: EngineOptions) -> None:
        if sim.init_delay is None:  # the firmware's second before the first INIT: not tested here
            sim = dataclasses.replace(sim, init_delay=0.05)
        self.server = PtyBoardServer(sim).start()
        self.events: list[Event] = []
        self.lock = threading.Lock()
        self.session = Session(
            creature, {"A": self.server.path}, SessionOptions(engine=engine, mode="thread")
        )
        self.session.subscribe(self)
        self.safety: SafetyHandle = install_safety(
            self.session, periods={"BSENSE": 0.1, "DSENSE": 0.2, "STATS": 20.0}
        )

    def on_event(self, event: Event) -> None:
        with self.lock:
            self.events.append(event)

    def of(self, kind: type) -> list[Any]:
        with self.lock:
            return [e for e in self.events if isinstance(e, kind)]

    def ready(self) -> None:
        wait_until(lambda: any(e.state is LinkState.READY for e in self.of(LinkStateChanged)), 10.0)

    def close(self) -> None:
        self.session.stop()
        self.server.stop()


@pytest.fixture
def make_rig(no_leaks: None) -> Iterator[Any]:
    rigs: list[Rig] = []

    def make(sim: SimOptions, c: Creature, engine: EngineOptions | None = None) -> Rig:
        rig = Rig(sim, c, engine or EngineOptions())
        rigs.append(rig)
        rig.session.start()
        return rig

    yield make
    for rig in rigs:
        rig.close()


def first_over(rig: Rig, limit: float, reading: str) -> float:
    """When the first reading over `limit` arrived."""
    for e in rig.of(MessageReceived):
        msg = e.message
        if reading == "temp" and isinstance(msg, BoardSensors) and msg.temperature > limit:
            return float(e.t)
        if reading == "power" and isinstance(msg, BoardSensors) and msg.rails["MP_IN"][2] > limit:
            return float(e.t)
    raise AssertionError(f"no reading over {limit}")


@pytest.mark.parametrize(
    ("fault", "threshold", "reading", "limit"),
    [
        ("overheat_after", "board_temp_f", "temp", 200.0),
        ("overpower_after", "motor_power_w", "power", 30.0),
    ],
)
def test_a_limit_held_for_its_time_estops_the_board(
    make_rig: Any, fault: str, threshold: str, reading: str, limit: float
) -> None:
    sim = SimOptions(seed=1, bsense_period=0.1, **{fault: 0.5})  # after READY and arming
    default = {"board_temp_f": (180.0, 200.0), "motor_power_w": (25.0, 30.0)}[threshold]
    c = creature(**{threshold: {"warning": default[0], "limit": limit, "hold_s": HOLD_S}})
    rig = make_rig(sim, c)
    rig.ready()
    rig.session.arm("test")
    wait_until(lambda: rig.session.armed)
    wait_until(lambda: rig.of(EstopSent), 10.0)
    [estop] = rig.of(EstopSent)
    held = estop.t - first_over(rig, limit, reading)
    assert HOLD_S <= held <= HOLD_S + LATE_S
    assert estop.modules == ("A",)
    words, unit = WORDS[reading]
    assert estop.reason.startswith(f"watchdog: module A {words} ")
    assert estop.reason.endswith(f" {unit} over its {limit:g} {unit} limit for 0.5 s")
    alerts = rig.of(SafetyAlert)
    assert [a.severity for a in alerts] == ["warning", "limit"]  # one warning per crossing
    assert all(a.reading == threshold for a in alerts)
    assert rig.safety.tripped == estop.reason
    wait_until(lambda: rig.server.board.state is BoardState.ESTOP)  # it reached the board
    wait_until(lambda: not rig.session.armed)
    assert rig.of(ArmedChanged)[-1].reason == "ESTOP"


def test_an_offline_dynamixel_reporting_zeros_does_not_hide_a_hot_one(make_rig: Any) -> None:
    # The simulated servos sit at ~86 °F: a limit of 85 °F makes the online one "hot".
    sim = SimOptions(seed=1, dxl_offline_after=0.0)
    c = creature(dynamixel_temp_f={"warning": 80, "limit": 85, "hold_s": HOLD_S})
    rig = make_rig(sim, c)
    rig.ready()
    wait_until(lambda: rig.of(EstopSent), 10.0)
    dsense = [e.message for e in rig.of(MessageReceived) if isinstance(e.message, DynamixelSensors)]
    assert dsense
    assert all(m.servos["D1"].online is False and m.servos["D1"].temperature_f == 0 for m in dsense)
    [estop] = rig.of(EstopSent)
    assert estop.reason.startswith("watchdog: module A Dynamixel D2 temperature 8")
    assert estop.reason.endswith("°F over its 85 °F limit for 0.5 s")
    wait_until(lambda: rig.server.board.state is BoardState.ESTOP)


def test_a_silent_board_disarms_and_its_data_goes_stale(make_rig: Any) -> None:
    engine = EngineOptions(ping_period=0.2, lost_after=0.6)
    rig = make_rig(SimOptions(seed=1, bsense_period=0.1, dsense_period=0.1), creature(), engine)
    rig.ready()
    rig.session.arm("test")
    wait_until(lambda: rig.session.armed)
    rig.server.board.inject("silent")
    wait_until(lambda: not rig.session.armed, 5.0)
    disarm = rig.of(ArmedChanged)[-1]
    assert disarm.armed is False
    assert disarm.reason.startswith("module A lost: no PONG for 0.")
    wait_until(lambda: {"BSENSE", "DSENSE", "PONG"} <= set(rig.safety.stale("A")))
    kinds = {e.kind for e in rig.of(StaleChanged) if e.stale}
    assert {"BSENSE", "DSENSE", "PONG"} <= kinds
    assert rig.of(EstopSent) == []


def test_a_hung_up_board_disarms(make_rig: Any) -> None:
    rig = make_rig(SimOptions(seed=1), creature())
    rig.ready()
    rig.session.arm("test")
    wait_until(lambda: rig.session.armed)
    rig.server.board.inject("hangup")
    wait_until(lambda: not rig.session.armed, 5.0)
    assert "link lost" in rig.of(ArmedChanged)[-1].reason


def test_a_clean_link_reconciles_and_garbled_lines_are_reported(make_rig: Any) -> None:
    rig = make_rig(SimOptions(seed=1, stats_period=0.5), creature())
    rig.ready()
    rig.session.arm("test")
    wait_until(lambda: rig.safety.reconciliation("A") is not None, 5.0)
    first = rig.safety.reconciliation("A")
    assert first is not None
    assert (first.lost_to_board, first.missing, first.out_dropped, first.bad_lines) == (0, 0, 0, 0)
    assert first.pos_sent > 0
    assert first.pos_applied >= first.pos_sent - first.in_flight
    assert not [n for n in rig.of(Notice) if n.kind == "reconcile"]
    rig.server.board.inject("garble")
    wait_until(lambda: [n for n in rig.of(Notice) if n.kind == "reconcile"], 5.0)
    [notice] = [n for n in rig.of(Notice) if n.kind == "reconcile"]
    assert notice.text.startswith("module A board->host over")
    assert "1 bad lines received" in notice.text


def readies(rig: Rig) -> int:
    return sum(e.state is LinkState.READY for e in rig.of(LinkStateChanged))


def tripped_and_power_cycled(rig: Rig) -> str:
    """Wait for the watchdog's ESTOP to halt the board, power-cycle it, wait for READY."""
    wait_until(lambda: rig.of(EstopSent), 10.0)
    tripped = rig.safety.tripped
    assert tripped is not None and rig.session.halted() == ["A"]
    # the ESTOP must have reached the board: a power cycle before it would meet it at boot
    wait_until(lambda: rig.server.board.state is BoardState.ESTOP)
    rig.server.board.power_cycle()
    wait_until(lambda: readies(rig) == 2, 10.0)
    return tripped


def test_one_estop_per_trip_and_the_latch_refuses_arming_until_reset(make_rig: Any) -> None:
    # The real firmware's case (fwlive.py, kill -USR2 then -USR1): over-power trips the
    # watchdog, the board halts, the operator power-cycles it and the reading is normal again.
    c = creature(motor_power_w={"warning": 25, "limit": 30, "hold_s": HOLD_S})
    rig = make_rig(SimOptions(seed=1, bsense_period=0.1), c, EngineOptions(ping_period=0.2))
    rig.ready()
    rig.session.arm("test")
    wait_until(lambda: rig.session.armed)
    rig.server.board.inject("overpower")
    wait_until(lambda: rig.of(EstopSent), 10.0)
    rig.server.board.clear_fault("overpower")
    tripped = tripped_and_power_cycled(rig)
    # Back and READY, disarmed: answering a PING shows the board was not halted again (a
    # second ESTOP would have cost another power cycle).
    back = rig.of(LinkStateChanged)[-1].t
    wait_until(lambda: [p for p in rig.of(PingMeasured) if p.t > back], 10.0)
    assert rig.server.board.state is BoardState.READY
    assert len(rig.of(EstopSent)) == 1 and not rig.session.armed
    refusal = f"watchdog tripped ({tripped}); re-arm first"
    assert rig.session.arm("test") == refusal
    wait_until(lambda: [n for n in rig.of(Notice) if n.text == f"cannot arm: {refusal}"])
    assert not rig.session.armed
    rig.safety.reset()  # the console's re-arm (r)
    assert rig.session.arm("test") is None
    wait_until(lambda: rig.session.armed)
    frames = rig.server.board.counters["POS_PROC"]
    wait_until(lambda: rig.server.board.counters["POS_PROC"] > frames)  # it moves again
    assert len(rig.of(EstopSent)) == 1


def test_a_limit_still_over_after_the_reset_holds_afresh(make_rig: Any) -> None:
    sim = SimOptions(seed=1, bsense_period=0.1, overheat_after=0.0)  # hot for good
    c = creature(board_temp_f={"warning": 100, "limit": 110, "hold_s": HOLD_S})
    rig = make_rig(sim, c)
    rig.ready()
    tripped_and_power_cycled(rig)
    reset_at = time.monotonic()
    rig.safety.reset()
    wait_until(lambda: len(rig.of(EstopSent)) == 2, 10.0)  # still hot: it trips again
    second = rig.of(EstopSent)[1]
    assert second.reason.startswith("watchdog: module A board temperature")
    assert second.t - reset_at >= HOLD_S  # the hold ran again, from the reset


class _EndAfterTheDisarm:
    """Ends a headless run (as Ctrl+C would) once the session has sent its ESTOP and
    disarmed: the last two events the test looks for."""

    accepts = frozenset({EstopSent, ArmedChanged})

    def __init__(self) -> None:
        self.stop = threading.Event()
        self._seen: set[type] = set()

    def on_event(self, event: object) -> None:
        if isinstance(event, EstopSent) or (isinstance(event, ArmedChanged) and not event.armed):
            self._seen.add(type(event))
        if len(self._seen) == 2:
            self.stop.set()  # the printer, subscribed after us, still prints this event


def test_headless_arms_on_ready_and_prints_the_watchdogs_events(no_leaks: None) -> None:
    sim = SimOptions(seed=1, init_delay=0.05, bsense_period=0.1, overpower_after=0.5)
    server = PtyBoardServer(sim).start()
    try:
        c = creature(motor_power_w={"warning": 25, "limit": 30, "hold_s": HOLD_S})
        session = Session(c, {"A": server.path}, SessionOptions(mode="thread"))
        install_safety(session)
        ending = _EndAfterTheDisarm()
        session.subscribe(ending)
        out = io.StringIO()
        run_headless(session, duration=10.0, out=out, stop=ending.stop)
    finally:
        server.stop()
    rows = [json.loads(line) for line in out.getvalue().splitlines()]
    kinds = [(r["event"], r.get("armed", r.get("severity"))) for r in rows]
    wanted = [("armed", True), ("safety", "warning"), ("safety", "limit"), ("armed", False)]
    assert [k for k in kinds if k in wanted] == wanted
    estop = next(r for r in rows if r["event"] == "estop")
    assert estop["reason"].startswith("watchdog: module A motor power in (MP_IN) ")
    assert estop["modules"] == ["A"]
