"""Issue 16 items 1 and 6 over a real pty: one bad field of a sensor or STATS line hides nothing."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from conftest import BoardPeer, wait_until

from creature_tui.config import Creature, parse_creature
from creature_tui.protocol import LinkState
from creature_tui.safety.handle import install_safety
from creature_tui.session import (
    EngineOptions,
    EstopSent,
    Event,
    LinkStateChanged,
    SafetyAlert,
    Session,
    SessionError,
    SessionOptions,
)
from creature_tui.sim import SimOptions

HOLD_S = 0.5
QUIET = SimOptions(seed=1, init_period=0.2, bsense_period=3600.0, dsense_period=3600.0,
                   msense_period=3600.0, stats_period=3600.0)  # fmt: skip
"""A board whose own sensor lines never come: the test's script sends them."""
DSENSE = b"DSENSE\tD1 86.0 nan 7400 2048 1\tD2 160.0 20 7400 2048 1\n"
BSENSE = b"BSENSE\tTEMP 205.0\tVBUS 5.0 x 1.0\tMP_IN 7.400 0.200 1.480\t3V3 3.301 0.050 0.165\n"


def creature() -> Creature:
    return parse_creature(
        {
            "name": "bad field test",
            "board_version": {"A": 4},
            "motors": [{"id": "jaw", "pin": 0, "min": 1000, "max": 2000}],
            "safety": {
                "board_temp_f": {"warning": 180, "limit": 200, "hold_s": HOLD_S},
                "dynamixel_temp_f": {"warning": 140, "limit": 150, "hold_s": HOLD_S},
            },
        },
        "bad-field-test.yaml",
    )


class Rig:
    """A session with its safety listeners on a scripted board, every event kept."""

    def __init__(self, peer: BoardPeer) -> None:
        self.peer = peer
        self.events: list[Event] = []
        self.lock = threading.Lock()
        options = SessionOptions(engine=EngineOptions(), mode="thread")
        self.session = Session(creature(), {"A": peer.url}, options)
        self.session.subscribe(self)
        self.safety = install_safety(self.session, periods={"BSENSE": 60.0, "STATS": 60.0})
        self._stop = threading.Event()
        self._script: threading.Thread | None = None

    def on_event(self, event: Event) -> None:
        with self.lock:
            self.events.append(event)

    def of(self, kind: type) -> list[Any]:
        with self.lock:
            return [e for e in self.events if isinstance(e, kind)]

    def start(self) -> None:
        self.session.start()
        ready = LinkState.READY
        wait_until(lambda: any(e.state is ready for e in self.of(LinkStateChanged)), 10.0)

    def every(self, period: float, line: bytes) -> None:
        """Send `line` from the board every `period` seconds, as its sensor task would."""

        def run() -> None:
            while not self._stop.is_set():
                self.peer.send_raw(line)
                self._stop.wait(period)

        self._script = threading.Thread(target=run, name="board-script", daemon=True)
        self._script.start()

    def close(self) -> None:
        self._stop.set()
        if self._script is not None:
            self._script.join(2.0)
        self.session.stop()


@pytest.fixture
def rig(no_leaks: None, board_factory: Callable[..., BoardPeer]) -> Iterator[Rig]:
    r = Rig(board_factory("pty", QUIET))
    yield r
    r.close()


def _estopped(rig: Rig, reading: str, words: str) -> None:
    wait_until(lambda: rig.of(EstopSent), 5.0)
    alerts = [(a.reading, a.severity) for a in rig.of(SafetyAlert)]
    assert alerts[:2] == [(reading, "warning"), (reading, "limit")]
    [estop] = rig.of(EstopSent)
    assert estop.reason.startswith(f"watchdog: module A {words}"), estop.reason
    wait_until(lambda: rig.peer.lines(b"ESTOP"))  # it reached the board


def test_a_bad_servo_field_does_not_hide_the_hot_one(rig: Rig) -> None:
    rig.start()
    rig.every(0.2, DSENSE)
    _estopped(rig, "dynamixel_temp_f", "Dynamixel D2 temperature 160.0 °F over its 150 °F")
    snap = rig.session.telemetry.snapshot("A")
    assert snap.bad_fields >= 1 and snap.last_bad_field is not None
    assert snap.last_bad_field.startswith("DSENSE D1: load 'nan'")
    assert snap.dynamixels is not None and "D2" in snap.dynamixels.servos


def test_a_bad_rail_field_does_not_hide_the_board_temperature(rig: Rig) -> None:
    rig.start()
    rig.every(0.2, BSENSE)
    _estopped(rig, "board_temp_f", "board temperature 205.0 °F over its 200 °F")
    snap = rig.session.telemetry.snapshot("A")
    assert snap.last_bad_field == "BSENSE VBUS: amps 'x' is not a number"


def test_a_stats_with_a_nan_counter_raises_nothing_and_counts_a_bad_field(rig: Rig) -> None:
    rig.start()
    counters = "HEAP_FREE 9000\tUSB_MRECV {n}\tUSB_SENT 40\tS_PARSE {n}\tF_PARSE 0\tIN_DROP 0"
    clean = f"STATS\t{counters}\tCHKFAIL 0\tOUT_DROP 0\tPOS_PROC 0\tTEMP 84.25\n"
    rig.peer.send_raw(clean.format(n=10).encode())
    wait_until(lambda: rig.session.telemetry.snapshot("A").stats.get("S_PARSE") == 10)
    nan = clean.replace("CHKFAIL 0", "CHKFAIL nan").replace("OUT_DROP 0", "OUT_DROP inf")
    for n in (20, 30):  # two of them: one against the clean base, one against its own
        rig.peer.send_raw(nan.format(n=n).encode())
        wait_until(lambda n=n: rig.session.telemetry.snapshot("A").stats.get("S_PARSE") == n)
    assert rig.of(SessionError) == []  # was: "listener failed: cannot convert float NaN..."
    snap = rig.session.telemetry.snapshot("A")
    assert snap.bad_fields == 4
    assert snap.last_bad_field == "STATS OUT_DROP: value 'inf' is not a whole number"
    assert snap.stats["CHKFAIL"] == 0 and snap.stats_delta["S_PARSE"] == 10
