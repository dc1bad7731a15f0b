"""What the benchmarks attach to a session or a port: the line ledger, listeners, senders."""

from __future__ import annotations

import contextlib
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from common import demo_config


# ---------------------------------------------------------------------- counting lines
@dataclass
class Ledger:
    """Lines the host received against the simulator's own STATS counters, in-band.

    Each STATS line carries USB_SENT, the lines the board sent before it; a host that has
    received fewer lines than that by the time the STATS arrives has lost the difference.
    """

    received: int = 0
    stats_seen: int = 0
    lost: int = 0  # the largest shortfall seen at any STATS line
    out_drop: int = 0  # the board's own count of lines it could not deliver
    # (host receive time, USB_SENT, received, lag): the first and the last STATS seen
    first: tuple[float, int, int, float] | None = None
    last: tuple[float, int, int, float] | None = None
    points: list[tuple[float, int, int, float]] = field(default_factory=list)  # every 0.1 s

    def stats(self, t: float, values: dict[str, Any], seen: float | None = None) -> None:
        """Call with a STATS line's counters *before* counting that line as received.

        `t` is when the session read the line; `seen`, when the consumer counting it got
        it. The difference (the lag) is what the engine's non-blocking event buffer holds:
        a consumer that cannot keep up shows it growing, not as lines lost.
        """
        sent = int(values.get("USB_SENT", 0))
        self.stats_seen += 1
        self.lost = max(self.lost, sent - self.received)
        self.out_drop = max(self.out_drop, int(values.get("OUT_DROP", 0)))
        lag = 0.0 if seen is None else seen - t
        self.first = self.first or (t, sent, self.received, lag)
        self.last = (t, sent, self.received, lag)
        if not self.points or t - self.points[-1][0] >= 0.1:
            self.points.append(self.last)

    def window(self, t0: float, t1: float) -> Ledger:
        """The same ledger over host times [t0, t1] only: lines lost there, rates there."""
        inside = [p for p in self.points if t0 <= p[0] <= t1]
        if len(inside) < 2:
            return Ledger()
        (_, s0, r0, _), (_, s1, r1, _) = inside[0], inside[-1]
        lost = max(0, (s1 - r1) - (s0 - r0))
        return Ledger(r1 - r0, len(inside), lost, 0, inside[0], inside[-1], inside)

    @property
    def lag_max(self) -> float:
        """The longest a STATS line waited between the session's read and the consumer."""
        return max((p[3] for p in self.points), default=0.0)

    @property
    def lag_last(self) -> float:
        return self.last[3] if self.last else 0.0

    def rate(self, which: int) -> float:
        if self.first is None or self.last is None or self.last[0] <= self.first[0]:
            return math.nan
        return (self.last[which] - self.first[which]) / (self.last[0] - self.first[0])

    @property
    def sent_rate(self) -> float:
        """Lines per second the board sent between the first and the last STATS seen."""
        return self.rate(1)

    @property
    def received_rate(self) -> float:
        """Lines per second the host received over the same span, in the session's clock."""
        return self.rate(2)

    @property
    def seen_rate(self) -> float:
        """The same lines per second in the consumer's clock (what reached the listener)."""
        if self.first is None or self.last is None:
            return math.nan
        span = (self.last[0] + self.last[3]) - (self.first[0] + self.first[3])
        return (self.last[2] - self.first[2]) / span if span > 0 else math.nan

    @property
    def all_lost(self) -> int:
        return max(self.lost, self.out_drop)


def stats_values(line: bytes) -> dict[str, Any]:
    """The counters of a raw `STATS\\tNAME v\\t...` line."""
    out: dict[str, Any] = {}
    for f in line.decode("latin-1").split("\t")[1:]:
        name, _, value = f.partition(" ")
        with contextlib.suppress(ValueError):
            out[name] = float(value)
    return out


# ---------------------------------------------------------------------- senders and listeners
class SleepLoopSender:
    """The frame baseline: a thread that writes CONFIG once, then POS and `sleep(0.02)`."""

    def __init__(self, pty: str, config_line: bytes, pos_line: bytes) -> None:
        import serial

        self.port = serial.Serial(pty, timeout=0)
        self.config_line, self.pos_line = config_line, pos_line
        self.stop_flag = threading.Event()
        self.thread = threading.Thread(target=self._run, name="sleep-loop-sender", daemon=True)

    def start(self) -> SleepLoopSender:
        self.thread.start()
        return self

    def _run(self) -> None:
        self.port.write(b"\x07" + self.config_line)
        time.sleep(0.1)  # the board answers READY; we never read it (nor the rest)
        while not self.stop_flag.is_set():
            self.port.write(self.pos_line)
            self.port.reset_input_buffer()  # drop what the board sends, as a reader would
            time.sleep(0.02)

    def stop(self) -> None:
        self.stop_flag.set()
        self.thread.join(2.0)
        self.port.close()


def demo_lines() -> tuple[bytes, bytes]:
    """The demo creature's CONFIG line for module A and a POS of its default positions."""
    from creature_tui.config import load_creature
    from creature_tui.protocol import Pos, encode
    from creature_tui.session import build_plans

    plan = build_plans(load_creature(demo_config()), {"A": "unused"}, (3, 4))[0]
    pos = encode(Pos(tuple((m.wire_pin, m.default) for m in plan.motors)))
    return plan.config_line, pos


class Watcher:
    """A session listener for benchmarks: arms on READY, counts lines, notes ESTOPs.

    It runs on the session's thread for every event, like the listeners it measures, so it
    does as little as it can: one type test for the two events a line makes.
    """

    def __init__(self, session: Any, arm: bool = True) -> None:
        from creature_tui.protocol import LinkState, Stats
        from creature_tui.session import (
            Direction,
            EstopSent,
            LineIO,
            LinkStateChanged,
            MessageReceived,
        )

        self._line, self._in, self._link = LineIO, Direction.IN, LinkStateChanged
        self._estop, self._ready_state = EstopSent, LinkState.READY
        self._message, self._stats = MessageReceived, Stats
        # A session that counts received lines (Session.line_counts) need not build a LineIO
        # for each of them for us: we then take only the sent ones, and STATS as messages.
        self._counts = getattr(session, "line_counts", None)
        self.received_lines = self._counts is None
        self.accepts = frozenset({LineIO, LinkStateChanged, EstopSent}) | (
            frozenset() if self._counts is None else {MessageReceived}
        )
        self.session = session
        self.arm = arm
        self.ready = threading.Event()
        self.estops: list[float] = []
        self.estopped = threading.Event()
        self.ledger = Ledger()
        self.pos_writes: list[int] = []  # when the engine wrote each POS (ns, its own clock)

    @property
    def lines_in(self) -> int:
        if self._counts is not None:
            self.ledger.received = self._received()
        return self.ledger.received

    def _received(self) -> int:
        assert self._counts is not None
        return sum(self._counts(m).lines_in for m in self.session.modules)

    def on_event(self, event: Any) -> None:
        kind = type(event)
        if kind is self._message:  # only with line counts; STATS the only one we read
            if type(event.message) is self._stats:
                self.ledger.received = self._received() - 1  # the STATS line not yet
                self.ledger.stats(event.t, event.message.values, time.monotonic())
                self.ledger.received += 1
        elif kind is self._line:
            if event.direction is self._in:
                if event.raw[:5] == b"STATS":
                    self.ledger.stats(event.t, stats_values(event.raw), time.monotonic())
                self.ledger.received += 1
            elif event.raw[:3] == b"POS":  # outgoing lines only: 50 a second, not 20,000
                self.pos_writes.append(int(event.t * 1e9))
        elif kind is self._link:
            if event.state is self._ready_state:
                if self.arm:
                    self.session.arm("bench: READY")
                self.ready.set()
                self.on_ready()
            else:
                self.ready.clear()
        elif kind is self._estop:
            self.estops.append(event.t)
            self.estopped.set()

    def on_ready(self) -> None:
        """Called on the session's thread each time a module becomes READY."""
