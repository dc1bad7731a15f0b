"""What the bench attaches to a session or a port: the line ledger, a listener, a plain sender."""

from __future__ import annotations

import contextlib
import math
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from common import demo_config


@dataclass
class Ledger:
    """Lines the host received against the board's own count, carried in-band by STATS.

    Every STATS line carries USB_SENT, the lines the board sent before it: a host that
    has received fewer lines than that when the STATS arrives has lost the difference.
    OUT_DROP counts what the board could not hand to a host that did not read. Constant
    size: it runs inside the console whose memory is measured.
    """

    stats_seen: int = 0
    lost: int = 0  # the largest shortfall at any STATS
    out_drop: int = 0
    lag_max: float = 0.0  # longest wait from the session's read to the counting consumer
    lag_last: float = 0.0
    # (host time of the read, USB_SENT, received before it): the first and the last STATS
    first: tuple[float, int, int] | None = None
    last: tuple[float, int, int] | None = None

    def stats(self, t: float, values: Any, received: int, seen: float) -> None:
        """A STATS line read at `t` and counted at `seen`, after `received` other lines."""
        sent = int(values.get("USB_SENT", 0))
        self.stats_seen += 1
        self.lost = max(self.lost, sent - received)
        self.out_drop = max(self.out_drop, int(values.get("OUT_DROP", 0)))
        self.lag_last = seen - t
        self.lag_max = max(self.lag_max, self.lag_last)
        self.first = self.first or (t, sent, received)
        self.last = (t, sent, received)

    def _rate(self, i: int) -> float:
        if self.first is None or self.last is None or self.last[0] <= self.first[0]:
            return math.nan
        return (self.last[i] - self.first[i]) / (self.last[0] - self.first[0])

    @property
    def sent_rate(self) -> float:
        return self._rate(1)

    @property
    def received_rate(self) -> float:
        return self._rate(2)

    @property
    def all_lost(self) -> int:
        return max(self.lost, self.out_drop)

    @property
    def span(self) -> float:
        return self.last[0] - self.first[0] if self.first and self.last else 0.0

    def describe(self) -> str:
        return (
            f"{self.all_lost:,} lost (OUT_DROP {self.out_drop:,}); board sent "
            f"{self.sent_rate:,.0f} lines/s, host received {self.received_rate:,.0f} lines/s "
            f"over {self.span:.0f} s ({self.stats_seen:,} STATS); consumer behind the read by "
            f"{self.lag_last:.2f} s at the end (max {self.lag_max:.2f} s)"
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, doc: dict[str, Any]) -> Ledger:
        """A ledger back from `to_dict()` JSON (whose tuples came back as lists)."""
        fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in doc.items()}
        return cls(**fields)


def stats_values(line: bytes) -> dict[str, float]:
    """The counters of a raw `STATS\\tNAME v\\t...` line."""
    out: dict[str, float] = {}
    for f in line.decode("latin-1").split("\t")[1:]:
        name, _, value = f.partition(" ")
        with contextlib.suppress(ValueError):
            out[name] = float(value)
    return out


class Watcher:
    """A session listener: arms on READY, keeps the ledger from STATS, notes ESTOPs.

    It runs on the dispatch thread for every message, like the listeners it shares that
    thread with, so it does as little as it can.
    """

    def __init__(self, session: Any, arm: bool = True, status: Path | None = None) -> None:
        from creature_tui.protocol import LinkState, Stats
        from creature_tui.session import EstopSent, LinkStateChanged, MessageReceived

        self._message, self._stats, self._link = MessageReceived, Stats, LinkStateChanged
        self._ready, self._estop = LinkState.READY, EstopSent
        self.accepts = frozenset({MessageReceived, LinkStateChanged, EstopSent})
        self.session, self.arm, self.status = session, arm, status
        self.ready = threading.Event()
        self.estopped = threading.Event()
        self.readies = 0
        self.ledger = Ledger()

    def received(self) -> int:
        return sum(self.session.line_counts(m).lines_in for m in self.session.modules)

    def on_event(self, event: Any) -> None:
        kind = type(event)
        if kind is self._message:
            if type(event.message) is self._stats:  # its own line is counted already
                values = event.message.values
                self.ledger.stats(event.t, values, self.received() - 1, time.monotonic())
        elif kind is self._link:
            if event.state is self._ready:
                if self.arm:
                    self.session.arm("bench: READY")
                self.readies += 1
                self.ready.set()
                if self.status is not None:  # for a bench outside this process
                    with self.status.open("a") as f:
                        f.write(f"ready {time.monotonic_ns()}\n")
            else:
                self.ready.clear()
        elif kind is self._estop:
            self.estopped.set()


def estop_round(session: Any, watcher: Watcher, sim: Any, pause: float) -> int | None:
    """One ESTOP round on an armed session: wait for READY, `pause`, `estop()`, then a power
    cycle for the next. The call's monotonic ns, or None when the board never came READY."""
    if not watcher.ready.wait(10.0):
        return None
    time.sleep(pause)
    watcher.estopped.clear()
    called = time.monotonic_ns()
    session.estop("bench")
    watcher.estopped.wait(2.0)
    time.sleep(0.1)
    if not sim.power_cycle():  # an older simulator: a reopened port clears it
        session.disconnect()
        time.sleep(0.3)
        session.connect()
    return called


class SleepLoopSender:
    """The frame baseline: a thread that writes CONFIG once, then POS and `sleep(0.02)`."""

    def __init__(self, pty: str) -> None:
        import serial

        self.port = serial.Serial(pty, timeout=0)
        self.config_line, self.pos_line = demo_lines()
        self.stop_flag = threading.Event()
        self.thread = threading.Thread(target=self._run, name="sleep-loop-sender", daemon=True)

    def start(self) -> SleepLoopSender:
        self.thread.start()
        return self

    def _run(self) -> None:
        self.port.write(b"\x07" + self.config_line)
        while not self.stop_flag.is_set():
            self.port.write(self.pos_line)
            self.port.reset_input_buffer()  # what the board says is dropped unread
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
