"""Stale data with chosen times: overdue by over three periods, once; fresh again on arrival."""

from __future__ import annotations

from creature_tui.protocol import (
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    LinkState,
    Pong,
    Stats,
)
from creature_tui.safety.stale import StaleTracker
from creature_tui.session import Event, LinkStateChanged, MessageReceived, ModuleLost, StaleChanged

BSENSE = BoardSensors(90.0, {"MP_IN": (7.0, 0.1, 0.7)})
DSENSE = DynamixelSensors({"D1": DynamixelReading(90.0, 10, 7400, 2048, True)})
STATS = Stats({"USB_MRECV": 1})


def rig(dynamixel: tuple[str, ...] = ()) -> tuple[StaleTracker, list[Event]]:
    events: list[Event] = []
    tracker = StaleTracker(events.append, dynamixel_modules=dynamixel)
    tracker.on_event(LinkStateChanged("A", 0.0, LinkState.READY, "READY"))
    return tracker, events


def stale_events(events: list[Event]) -> list[tuple[str, float, str, bool, float]]:
    return [
        (e.module, e.t, e.kind, e.stale, round(e.age, 6))
        for e in events
        if isinstance(e, StaleChanged)
    ]


def test_bsense_overdue_by_more_than_three_periods_is_stale_once() -> None:
    tracker, events = rig()
    tracker.on_event(MessageReceived("A", 1.0, BSENSE))
    tracker.check(4.0)  # exactly three periods: not yet
    assert stale_events(events) == []
    tracker.check(4.1)
    tracker.check(4.2)
    assert stale_events(events) == [("A", 4.1, "BSENSE", True, 3.1)]
    assert tracker.stale("A", 5.0) == {"BSENSE": 4.0}
    tracker.on_event(MessageReceived("A", 5.5, BSENSE))
    assert stale_events(events)[-1] == ("A", 5.5, "BSENSE", False, 4.5)
    assert tracker.stale("A", 5.6) == {}


def test_a_type_never_seen_ages_from_ready() -> None:
    tracker, events = rig()
    tracker.check(3.05)
    assert stale_events(events) == [("A", 3.05, "BSENSE", True, 3.05)]


def test_stats_is_stale_after_a_minute() -> None:
    tracker, events = rig()
    for t in range(1, 62):
        tracker.on_event(MessageReceived("A", float(t), BSENSE))
        tracker.check(float(t))
    tracker.on_event(MessageReceived("A", 61.0, BSENSE))
    assert stale_events(events) == [("A", 61.0, "STATS", True, 61.0)]
    tracker.on_event(MessageReceived("A", 62.0, STATS))
    assert stale_events(events)[-1] == ("A", 62.0, "STATS", False, 62.0)


def test_dsense_is_expected_only_with_dynamixels_or_once_seen() -> None:
    tracker, events = rig()
    tracker.on_event(MessageReceived("A", 0.5, BSENSE))
    tracker.check(0.7)
    assert "DSENSE" not in tracker.ages("A", 0.7)
    tracker.on_event(MessageReceived("A", 0.8, DSENSE))  # now it is expected
    tracker.check(1.4)
    assert stale_events(events) == []
    tracker.check(1.45)
    assert stale_events(events) == [("A", 1.45, "DSENSE", True, 0.65)]

    with_dxl, dxl_events = rig(dynamixel=("A",))
    with_dxl.check(0.61)
    assert stale_events(dxl_events) == [("A", 0.61, "DSENSE", True, 0.61)]


def test_pong_follows_the_links_lost_detection() -> None:
    tracker, events = rig()
    tracker.on_event(MessageReceived("A", 1.0, Pong(1000)))
    tracker.on_event(ModuleLost("A", 5.0, True, 3.0))
    tracker.on_event(ModuleLost("A", 5.1, True, 3.1))  # told twice: one event
    assert stale_events(events) == [("A", 5.0, "PONG", True, 3.0)]
    assert tracker.stale("A", 5.5) == {"PONG": 4.5}
    tracker.on_event(MessageReceived("A", 6.0, Pong(6000)))
    tracker.on_event(ModuleLost("A", 6.0, False))
    assert stale_events(events)[-1] == ("A", 6.0, "PONG", False, 0.0)


def test_leaving_ready_lowers_every_flag_and_stops_judging() -> None:
    tracker, events = rig()
    tracker.check(3.5)
    tracker.on_event(LinkStateChanged("A", 4.0, LinkState.DISCONNECTED, "port closed"))
    assert stale_events(events) == [
        ("A", 3.5, "BSENSE", True, 3.5),
        ("A", 4.0, "BSENSE", False, 4.0),
    ]
    tracker.check(100.0)
    assert len(stale_events(events)) == 2
    assert tracker.stale("A", 100.0) == {}
    tracker.on_event(LinkStateChanged("A", 101.0, LinkState.READY, "READY"))
    tracker.check(103.9)
    assert len(stale_events(events)) == 2  # ages count from the new READY
    tracker.check(104.1)
    assert stale_events(events)[-1][:4] == ("A", 104.1, "BSENSE", True)


def test_modules_are_judged_apart_and_periods_can_be_overridden() -> None:
    events: list[Event] = []
    tracker = StaleTracker(events.append, periods={"BSENSE": 0.1, "STATS": 1.0})
    for module in "AB":
        tracker.on_event(LinkStateChanged(module, 0.0, LinkState.READY, "READY"))
    for i in range(1, 5):
        tracker.on_event(MessageReceived("A", i * 0.1, BSENSE))
    tracker.check(0.45)
    assert stale_events(events) == [("B", 0.45, "BSENSE", True, 0.45)]
    assert tracker.ages("A", 0.45) == {"BSENSE": 0.45 - 0.4, "STATS": 0.45, "PONG": 0.45}
