"""Figure 4, API half: `Session.estop()` to the ESTOP bytes at the board, under the flood.

The session runs in this process (engine in a thread, as headless; in a child process,
as the console); the flooding simulator stamps the ESTOP line's arrival. Each round:
READY and armed, a random pause, estop(), then rearm() for a fresh handshake.
The console's key-to-board half of figure 4 is in bench_console.py.
"""

from __future__ import annotations

import contextlib
import random
import time
from typing import Any

from bench_ingest import FLOOD
from common import FLOOD_PRIORITY, demo_config, percentile, realtime, row, spawn_sim
from peers import Watcher

FULL_ROUNDS, QUICK_ROUNDS = 30, 4
TARGET_MS = 5.0


def rounds(mode: str, count: int) -> tuple[list[float], int]:
    """ESTOP latencies in ms for `count` rounds, and how many rounds never re-armed."""
    from creature_tui.config import load_creature
    from creature_tui.session import Session, SessionOptions

    rnd = random.Random(4)
    calls: list[int] = []
    stuck = 0
    with spawn_sim("--flood", str(FLOOD)) as sim:
        realtime(sim.pid, FLOOD_PRIORITY)  # floods and stamps: just under the engine
        session = Session(load_creature(demo_config()), {"A": sim.pty}, SessionOptions(mode=mode))
        watcher = Watcher(session)
        session.subscribe(watcher)
        session.start()
        try:
            for _ in range(count):
                if not watcher.ready.wait(5.0):
                    stuck += 1
                    session.rearm()
                    continue
                time.sleep(rnd.uniform(0.1, 0.3))  # a random phase against the frame ticks
                calls.append(time.monotonic_ns())
                session.estop("bench")
                watcher.estopped.wait(2.0)
                watcher.estopped.clear()
                time.sleep(0.1)
                session.rearm()
        finally:
            with contextlib.suppress(Exception):
                session.stop()
    arrivals = [ns for ns, kind in sim.timing if kind == "ESTOP"]
    lat = []
    for t in calls:
        later = [a for a in arrivals if a >= t]
        lat.append((later[0] - t) / 1e6 if later else float("inf"))
    return lat, stuck


def run(quick: bool = False) -> list[dict[str, Any]]:
    count = QUICK_ROUNDS if quick else FULL_ROUNDS
    out = []
    for mode, label in (
        ("thread", "engine thread (headless)"),
        ("process", "engine process (console)"),
    ):
        lat, stuck = rounds(mode, count)
        p99 = percentile(lat, 99)
        note = (
            f"{len(lat)} calls; median {percentile(lat, 50):.2f}, max {max(lat, default=0):.2f} ms"
            + (f"; {stuck} rounds never came back READY" if stuck else "")
            + ("; QUICK run" if quick else "")
        )
        out.append(
            row(
                f"4 ESTOP latency p99, Session.estop() -> ESTOP at the board, {FLOOD:,} lines/s "
                f"flood, {label}",
                p99,
                "ms",
                f"p99 <= {TARGET_MS:.0f} ms",
                p99 <= TARGET_MS and not stuck and len(lat) == count,
                note=note,
            )
        )
    return out


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
