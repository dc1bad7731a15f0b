"""Figure 4, API half: `Session.estop()` to the ESTOP line at the board, board at 2,000 lines/s.

The session runs in this process with its engine in a thread, as headless runs it; the
simulator stamps the ESTOP line's arrival. Each round: READY and armed, a random pause
(a random phase against the frame ticks), estop(), then a power cycle of the board for
the next round. Baseline, in the same run: a plain pyserial write of the same ESTOP line
to another simulator at the same load, from this process.
"""

from __future__ import annotations

import contextlib
import math
import random
import time
from typing import Any

from bench_console import LOAD
from common import arrival_ms, demo_config, percentile, row, spawn_sim, spread, standalone
from peers import Watcher, estop_round

FULL_ROUNDS, QUICK_ROUNDS = 20, 3
TARGET_MS = 5.0


def session_rounds(count: int) -> tuple[list[float], int]:
    """ESTOP latencies (ms) over `count` rounds, and how many rounds never came back READY."""
    from creature_tui.config import load_creature
    from creature_tui.session import Session, SessionOptions

    calls, stuck = [], 0
    with spawn_sim("--flood", str(LOAD), probe=True) as sim:
        session = Session(load_creature(demo_config()), {"A": sim.pty}, SessionOptions())
        watcher = Watcher(session)
        session.subscribe(watcher)
        session.start()
        try:
            for _ in range(count):
                called = estop_round(session, watcher, sim, random.uniform(0.2, 0.4))
                if called is None:
                    stuck += 1
                else:
                    calls.append(called)
        finally:
            with contextlib.suppress(Exception):
                session.stop()
    return arrival_ms(calls, sim.timing, "ESTOP"), stuck


def raw_writes(count: int) -> list[float]:
    """The baseline: the ESTOP line written with pyserial, straight to the port."""
    import serial

    from creature_tui.protocol import Estop, encode

    line, writes = encode(Estop()), []
    with spawn_sim("--flood", str(LOAD), probe=True) as sim:
        port = serial.Serial(sim.pty, timeout=0)
        try:
            for _ in range(count):
                time.sleep(random.uniform(0.05, 0.15))
                port.reset_input_buffer()  # what the board says is dropped unread
                writes.append(time.monotonic_ns())
                port.write(line)
        finally:
            port.close()
    return arrival_ms(writes, sim.timing, "ESTOP")


def run(quick: bool = False) -> list[dict[str, Any]]:
    count = QUICK_ROUNDS if quick else FULL_ROUNDS
    base = raw_writes(count)
    ours, stuck = session_rounds(count)
    p99, base_p99 = percentile(ours, 99), percentile(base, 99)
    met = p99 <= TARGET_MS and len(ours) == count and math.isfinite(p99)
    note = f"ours {spread(ours)}; plain write {spread(base)}"
    note += f"; {stuck} rounds never came back READY" if stuck else ""
    note += "; QUICK run" if quick else ""
    return [
        row(
            f"4 ESTOP API: Session.estop() -> board, engine thread, board at {LOAD:,} lines/s",
            p99,
            "ms p99",
            f"p99 <= {TARGET_MS:g} ms",
            met,
            "a plain pyserial write of the ESTOP line",
            base_p99,
            note,
        )
    ]


if __name__ == "__main__":
    standalone(run)
