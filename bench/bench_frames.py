"""Figure 3, idle half: 50 Hz frame timing at the board, the session vs a plain sleep loop.

The session (engine in a thread, as headless runs it, and in a child process, as the console
runs it) and the baseline sender (a thread in the same process) each drive a simulator of
their own at the same time; every POS arrival is stamped by the simulator's timing log.
The console-under-flood half of figure 3 is in bench_console.py.
"""

from __future__ import annotations

import contextlib
import time
from typing import Any

from common import (
    demo_config,
    frame_figures,
    frame_intervals,
    median,
    percentile,
    realtime,
    row,
    spawn_sim,
)
from peers import SleepLoopSender, Watcher, demo_lines

FULL_S, QUICK_S = 60.0, 2.0
TARGET = "p99 <= 1 ms, max <= 3 ms, 0 missed"


def frames_met(f: dict[str, float]) -> bool:
    return f["p99_ms"] <= 1.0 and f["max_ms"] <= 3.0 and f["missed"] == 0 and f["frames"] > 10


def describe(f: dict[str, float]) -> str:
    return (
        f"p50 {f['p50_ms']:.3f} / p99 {f['p99_ms']:.3f} / max {f['max_ms']:.3f} ms, "
        f"{f['frames']:.0f} frames, {f['missed']:.0f} missed"
    )


def frame_row(
    label: str, ours: dict[str, float], base: dict[str, float], note: str
) -> dict[str, Any]:
    return row(
        f"3 frame interval error p99, {label}",
        ours["p99_ms"],
        "ms",
        TARGET,
        frames_met(ours),
        "plain time.sleep(0.02) sender thread in the same process",
        base["p99_ms"],
        f"session {describe(ours)}; sleep loop {describe(base)}" + (f"; {note}" if note else ""),
    )


class PosWrites(Watcher):
    """Also notes when the engine wrote each POS (its own clock): the host's half of the story."""

    def __init__(self, session: Any) -> None:
        super().__init__(session)
        self.writes: list[int] = []

    def on_event(self, event: Any) -> None:
        super().on_event(event)
        raw = getattr(event, "raw", None)
        if raw is not None and raw.startswith(b"POS") and event.direction.value == "out":
            self.writes.append(int(event.t * 1e9))


def measure(mode: str, seconds: float) -> tuple[dict[str, float], ...]:
    """Frame figures at the board of the session in `mode` and of the sleep loop, measured
    together, and of the session's own write times."""
    from creature_tui.config import load_creature
    from creature_tui.session import Session, SessionOptions

    config_line, pos_line = demo_lines()
    with spawn_sim() as ours_sim, spawn_sim() as base_sim:
        realtime(ours_sim.pid), realtime(base_sim.pid)  # the boards' clocks are timed
        session = Session(
            load_creature(demo_config()), {"A": ours_sim.pty}, SessionOptions(mode=mode)
        )
        watcher = PosWrites(session)
        session.subscribe(watcher)
        session.start()
        sender = SleepLoopSender(base_sim.pty, config_line, pos_line).start()
        try:
            watcher.ready.wait(5.0)
            time.sleep(0.5)  # armed and settled
            since = time.monotonic_ns()
            time.sleep(seconds)
            until = time.monotonic_ns()
        finally:
            sender.stop()
            with contextlib.suppress(Exception):
                session.stop()
    ours = frame_figures(_window(ours_sim.timing, since, until))
    base = frame_figures(_window(base_sim.timing, since, until))
    host = frame_figures(_window([(t, "POS") for t in watcher.writes], since, until))
    host["delivery"] = delivery_ms(watcher.writes, ours_sim.timing, since, until)
    return ours, base, host


def delivery_ms(writes: list[int], log: list[tuple[int, str]], since: int, until: int) -> str:
    """Write -> arrival at the board of each POS: what the pty and the simulator add."""
    arrivals = [ns for ns, kind in log if kind == "POS" and ns >= since]
    lat, i = [], 0
    for w in (w for w in writes if since <= w <= until):
        while i < len(arrivals) and arrivals[i] < w:
            i += 1
        if i == len(arrivals):
            break
        lat.append((arrivals[i] - w) / 1e6)
        i += 1
    if not lat:
        return "no POS delivered"
    return f"p50 {median(lat):.3f} / p99 {percentile(lat, 99):.3f} / max {max(lat):.3f} ms"


def _window(log: list[tuple[int, str]], since: int, until: int) -> list[int]:
    entries = [(ns, kind) for ns, kind in log if ns <= until]
    return frame_intervals(entries, since)


def run(quick: bool = False) -> list[dict[str, Any]]:
    seconds = QUICK_S if quick else FULL_S
    note = f"idle, {seconds:.0f} s" + ("; QUICK run, not 60 s" if quick else "")
    rows = []
    for mode, label in (
        ("thread", "idle, engine thread (headless)"),
        ("process", "idle, engine process (console)"),
    ):
        ours, base, host = measure(mode, seconds)
        written = (
            f"{note}; as written by the engine: {describe(host)}; "
            f"write -> board (pty + simulator) {host.pop('delivery')}"
        )
        rows.append(frame_row(label, ours, base, written))
    return rows


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
