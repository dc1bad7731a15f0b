"""Figure 3, idle half: 50 Hz frame timing at the board, the session vs a plain sleep loop.

The session (engine in a thread, as headless runs it, and in a child process, as the console
runs it) and the baseline sender (a thread in the same process) each drive a simulator of
their own at the same time; every POS arrival is stamped by the simulator's timing log.
The console-under-flood half of figure 3 is in bench_console.py.

Priorities (common.PROBE_PRIORITY): the engine gets what the product asks for by itself
(SCHED_FIFO 10 where permitted; the note says what it got); both simulators only stamp
arrivals here, so they are probes and get SCHED_FIFO 20, above the engine; the sleep-loop
baseline and the rest of the bench process stay normal, so the baseline is what a plain
loop gets on this machine at this moment. `python bench/bench_frames.py --no-realtime`
runs the same figure with the engine's own request turned off, for a before/after.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import time
from typing import Any

from common import (
    PROBE_PRIORITY,
    demo_config,
    frame_figures,
    frame_intervals,
    median,
    percentile,
    realtime,
    row,
    spawn_sim,
    steal_seconds,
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
    """Also notes when the engine wrote each POS (its own clock): the host's half of the story,
    and the scheduling the engine says it got."""

    def __init__(self, session: Any) -> None:
        from creature_tui.session import Notice

        super().__init__(session)
        self.accepts = self.accepts | {Notice}  # the engine's `realtime` notice
        self.writes: list[int] = []
        self.scheduling = "engine scheduling not reported"

    def on_event(self, event: Any) -> None:
        super().on_event(event)
        raw = getattr(event, "raw", None)
        if raw is not None and raw.startswith(b"POS") and event.direction.value == "out":
            self.writes.append(int(event.t * 1e9))
        elif getattr(event, "kind", None) == "realtime":
            self.scheduling = event.text


def measure(mode: str, seconds: float, engine_rt: bool = True) -> tuple[dict[str, Any], ...]:
    """Frame figures at the board of the session in `mode` and of the sleep loop, measured
    together, and of the session's own write times (with its delivery and scheduling)."""
    from creature_tui.config import load_creature
    from creature_tui.session import EngineOptions, Session, SessionOptions

    config_line, pos_line = demo_lines()
    with spawn_sim() as ours_sim, spawn_sim() as base_sim:
        # The probes: above the engine, so they never stamp late behind what they time.
        probes = realtime(ours_sim.pid, PROBE_PRIORITY) & realtime(base_sim.pid, PROBE_PRIORITY)
        options = SessionOptions(engine=EngineOptions(realtime=engine_rt), mode=mode)  # type: ignore[arg-type]
        session = Session(load_creature(demo_config()), {"A": ours_sim.pty}, options)
        watcher = PosWrites(session)
        session.subscribe(watcher)
        session.start()
        sender = SleepLoopSender(base_sim.pty, config_line, pos_line).start()
        try:
            watcher.ready.wait(5.0)
            time.sleep(0.5)  # armed and settled
            since, steal = time.monotonic_ns(), steal_seconds()
            time.sleep(seconds)
            until, steal = time.monotonic_ns(), steal_seconds() - steal
        finally:
            sender.stop()
            with contextlib.suppress(Exception):
                session.stop()
    ours = frame_figures(_window(ours_sim.timing, since, until))
    base = frame_figures(_window(base_sim.timing, since, until))
    host: dict[str, Any] = dict(
        frame_figures(_window([(t, "POS") for t in watcher.writes], since, until))
    )
    host["delivery"] = delivery_ms(watcher.writes, ours_sim.timing, since, until)
    probe = f"probes SCHED_FIFO {PROBE_PRIORITY}" if probes else "probes at normal priority"
    host["scheduling"] = f"{watcher.scheduling}; {probe}; sleep loop normal"
    host["stall"] = (
        f"{shared_stall(ours_sim.timing, base_sim.timing, since, until)}; "
        f"hypervisor steal in the window {steal * 1e3:.0f} ms"
    )
    return ours, base, host


def shared_stall(
    ours: list[tuple[int, str]], base: list[tuple[int, str]], since: int, until: int
) -> str:
    """The session's longest gap at the board and the sleep loop's longest gap overlapping it:
    a gap both show at once is the machine stalling, not the engine."""
    ours_t = [ns for ns, kind in ours if kind == "POS" and since <= ns <= until]
    base_t = [ns for ns, kind in base if kind == "POS" and since <= ns <= until]
    if len(ours_t) < 2:
        return "no session gaps"
    a, b = max(itertools.pairwise(ours_t), key=lambda ab: ab[1] - ab[0])
    overlapping = [d - c for c, d in itertools.pairwise(base_t) if c < b and d > a]
    also = max(overlapping, default=0) / 1e6
    gap = (b - a) / 1e6
    return f"longest session gap {gap:.1f} ms, sleep loop's longest overlapping it {also:.1f} ms"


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


def run(quick: bool = False, seconds: float = 0.0, engine_rt: bool = True) -> list[dict[str, Any]]:
    seconds = seconds or (QUICK_S if quick else FULL_S)
    note = f"idle, {seconds:.0f} s" + ("; QUICK run, not 60 s" if seconds < FULL_S else "")
    rows = []
    for mode, label in (
        ("thread", "idle, engine thread (headless)"),
        ("process", "idle, engine process (console)"),
    ):
        ours, base, host = measure(mode, seconds, engine_rt)
        written = (
            f"{note}; {host.pop('scheduling')}; as written by the engine: {describe(host)}; "
            f"write -> board (pty + simulator) {host.pop('delivery')}; {host.pop('stall')}"
        )
        rows.append(frame_row(label, ours, base, written))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=QUICK_S, help="per engine mode")
    parser.add_argument("--no-realtime", action="store_true", help="the engine asks for none")
    args = parser.parse_args()
    for r in run(seconds=args.seconds, engine_rt=not args.no_realtime):
        met = "met" if r["met"] else "MISSED"
        print(f"{r['figure']}: {r['value']:.3f} ms, sleep loop {r['baseline_value']:.3f} ms,")
        print(f"  ratio {r['ratio']:.2f}, {met}; {r['note']}")
