"""Figures 2, 3, 4 and 5 with the console running in a real pty under the 20,000 lines/s flood.

One run: simulator A floods the console's session; simulator B receives the figure-3
baseline (a sleep-loop sender thread inside the console's process). Phase 1 presses a
probe key every ~200 ms (key to handler) while frames are timed; phase 2 presses ESTOP
(space), then re-arm (r), several times (key to ESTOP bytes at the board).
"""

from __future__ import annotations

import itertools
import json
import math
import os
import random
import threading
import time
from pathlib import Path
from typing import Any

from bench_frames import delivery_ms, describe, frame_row
from bench_ingest import FLOOD, baseline, ingest_row
from common import (
    FLOOD_PRIORITY,
    FRAME_PERIOD_NS,
    PROBE_PRIORITY,
    frame_figures,
    frame_intervals,
    percentile,
    realtime,
    row,
    spawn_sim,
    steal_seconds,
)
from console_run import ConsoleRun
from peers import Ledger

FULL = {"phase1": 60.0, "estops": 20}
QUICK = {"phase1": 3.0, "estops": 2}


def readline_baseline(quick: bool) -> Ledger:
    """The readline() figure of this run (bench_ingest leaves it in BENCH_RUN_DIR), else anew."""
    cached = Path(os.environ.get("BENCH_RUN_DIR", "/nonexistent")) / "readline.json"
    if cached.exists():
        return Ledger(**json.loads(cached.read_text()))
    return baseline(quick)


class StealSampler:
    """The hypervisor's steal every 5 ms of phase 1 (/proc/stat: 10 ms ticks), so that the
    worst frame can be set beside what the VM lost around it."""

    def __init__(self) -> None:
        self.samples: list[tuple[int, float]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bench-steal", daemon=True)

    def __enter__(self) -> StealSampler:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(1.0)

    def _run(self) -> None:
        while not self._stop.wait(0.005):
            self.samples.append((time.monotonic_ns(), steal_seconds()))

    def around(self, t_ns: int, half_ns: int = 30_000_000) -> float:
        """Seconds of steal in [t - half, t + half], as well as 10 ms ticks tell it."""
        inside = [v for t, v in self.samples if t_ns - half_ns <= t <= t_ns + half_ns]
        return inside[-1] - inside[0] if len(inside) >= 2 else math.nan

    @property
    def total(self) -> float:
        return self.samples[-1][1] - self.samples[0][1] if len(self.samples) >= 2 else math.nan


def worst_frame(log: list[tuple[int, str]], since: int, until: int) -> tuple[int, float]:
    """When the worst frame interval of [since, until] ended, and its error in ms."""
    times = [ns for ns, kind in log if kind == "POS" and since <= ns <= until]
    pairs = [(abs((b - a) - FRAME_PERIOD_NS) / 1e6, b) for a, b in itertools.pairwise(times)]
    error, at = max(pairs, default=(math.nan, 0))
    return at, error


def drive(console: ConsoleRun, phase1: float, estops: int) -> dict[str, Any]:
    """Press the keys; returns the press times and the phase-1 window."""
    if not console.wait_ready(1):
        raise RuntimeError(
            "the console never reached READY: " + console.tail.decode(errors="replace")[-800:]
        )
    time.sleep(1.0)
    rnd = random.Random(8)
    probes: list[int] = []
    with StealSampler() as steal:
        since = time.monotonic_ns()
        while time.monotonic_ns() - since < phase1 * 1e9:
            probes.append(console.press("probe"))
            time.sleep(rnd.uniform(0.15, 0.25))
        until = time.monotonic_ns()
    presses: list[int] = []
    for i in range(estops):
        presses.append(console.press("estop"))
        time.sleep(0.3)
        console.press("rearm")
        console.wait_ready(2 + i, timeout=10.0)
        time.sleep(rnd.uniform(0.2, 0.4))
    return {"probes": probes, "since": since, "until": until, "estops": presses, "steal": steal}


def lags_ms(pressed: list[int], handled: list[int]) -> list[float]:
    """Key-to-handler times, pairing presses and handler runs in order (keys are FIFO)."""
    return [(h - p) / 1e6 for p, h in zip(pressed, handled, strict=False)]


def estop_ms(presses: list[int], log: list[tuple[int, str]]) -> list[float]:
    """Each ESTOP press to the first ESTOP line the board received after it."""
    arrivals = [ns for ns, kind in log if kind == "ESTOP"]
    out = []
    for t in presses:
        later = [a for a in arrivals if a >= t]
        out.append((later[0] - t) / 1e6 if later else float("inf"))
    return out


def run(quick: bool = False) -> list[dict[str, Any]]:
    plan = QUICK if quick else FULL
    base_ingest = readline_baseline(quick)
    listen = ("--listen", "0") if os.environ.get("BENCH_CONSOLE_BOARD") == "tcp" else ()
    with spawn_sim("--flood", str(FLOOD), *listen) as sim_a, spawn_sim() as sim_b:
        # Board B only stamps: a probe, above the engine, as in bench_frames. Board A floods
        # and stamps from one interpreter: just under the engine (common.FLOOD_PRIORITY).
        realtime(sim_a.pid, FLOOD_PRIORITY), realtime(sim_b.pid, PROBE_PRIORITY)
        console = ConsoleRun(sim_a.pty, plan["phase1"] + plan["estops"] * 12 + 60, sim_b.pty)
        try:
            keys = drive(console, plan["phase1"], plan["estops"])
        finally:
            report = console.finish()
            output_bytes = console.output_bytes
    return rows_for(report, keys, sim_a.timing, sim_b.timing, base_ingest, quick, output_bytes)


def rows_for(
    report: dict[str, Any],
    keys: dict[str, Any],
    log_a: list[tuple[int, str]],
    log_b: list[tuple[int, str]],
    base_ingest: Ledger,
    quick: bool,
    output_bytes: int,
) -> list[dict[str, Any]]:
    """The figure rows of one console run, from its report, the key times and both logs."""
    q = "; QUICK run" if quick else ""
    since, until = keys["since"], keys["until"]
    seconds = (until - since) / 1e9
    # Only phase 1: each ESTOP's reconnect throws away what the board had queued (by design).
    full = Ledger(points=[(p[0], p[1], p[2], p[3]) for p in report["points"]])
    ours = full.window(since / 1e9, until / 1e9)
    ingest = ingest_row("console running (engine process)", ours, base_ingest, seconds, q)
    window = [(ns, k) for ns, k in log_a if ns <= until]
    frames = frame_figures(frame_intervals(window, since))
    base_frames = frame_figures(frame_intervals([(ns, k) for ns, k in log_b if ns <= until], since))
    note = engine_half(report, keys, log_a, q)
    steal = keys.get("steal")
    if steal is not None:
        at, error = worst_frame(log_a, since, until)
        note += (
            f"; hypervisor steal in the window {steal.total * 1e3:.0f} ms, within 30 ms of the"
            f" worst frame ({error:.2f} ms) {steal.around(at) * 1e3:.0f} ms (10 ms ticks)"
        )
    frame = frame_row("flood + console, engine process", frames, base_frames, note)
    return [
        ingest,
        frame,
        estop_row(report, keys, log_a, q),
        *ui_rows(report, keys, q, output_bytes),
    ]


def engine_half(
    report: dict[str, Any], keys: dict[str, Any], log_a: list[tuple[int, str]], q: str
) -> str:
    """The frame note: the window, and the engine's own POS write times beside the board's."""
    since, until = keys["since"], keys["until"]
    note = f"{(until - since) / 1e9:.0f} s{q}"
    writes = report.get("pos_writes", [])
    if not writes:
        return note
    window = [(t, "POS") for t in writes if t <= until]
    host = frame_figures(frame_intervals(window, since))
    delivery = delivery_ms(writes, log_a, since, until)
    return f"{note}; as written by the engine: {describe(host)}; write -> board {delivery}"


def estop_row(
    report: dict[str, Any], keys: dict[str, Any], log_a: list[tuple[int, str]], q: str
) -> dict[str, Any]:
    est = estop_ms(keys["estops"], log_a)
    est_handler = lags_ms(keys["estops"], report["estop_handler"])
    return row(
        "4 ESTOP latency p99, space key in the console under flood -> ESTOP at the board",
        percentile(est, 99),
        "ms",
        "p99 <= 50 ms",
        percentile(est, 99) <= 50.0,
        note=f"{len(est)} presses; median {percentile(est, 50):.1f}, max {max(est):.1f} ms; "
        f"key to action_estop p99 {percentile(est_handler, 99):.1f} ms; "
        + input_thread_note(report, keys)
        + q,
    )


def input_thread_note(report: dict[str, Any], keys: dict[str, Any]) -> str:
    """Key -> the driver's input-thread ESTOP, and how long session.estop() took there."""
    seen, done = report.get("estop_input", []), report.get("estop_input_done", [])
    if not seen:
        return "the input thread's ESTOP never ran"
    key = lags_ms(keys["estops"], seen)
    call = [(b - a) / 1e6 for a, b in zip(seen, done, strict=False)]
    note = (
        f"key to the input thread's ESTOP p99 {percentile(key, 99):.1f} / max {max(key):.1f} ms, "
        f"session.estop() there p99 {percentile(call, 99):.1f} ms"
    )
    reads = report.get("space_read", [])
    if reads:
        to_read = lags_ms(keys["estops"], reads)
        note += (
            f"; key to the input thread's read p99 {percentile(to_read, 99):.1f} / "
            f"max {max(to_read):.1f} ms (the terminal's pty), "
            f"read to its ESTOP p99 {percentile(lags_ms(reads, seen), 99):.1f} ms (Python)"
        )
    return note


def ui_rows(
    report: dict[str, Any], keys: dict[str, Any], q: str, output_bytes: int
) -> list[dict[str, Any]]:
    """Figure 5: key to handler, and the log drain timer's achieved rate."""
    from creature_tui.ui.app import LOG_HZ

    since, until = keys["since"], keys["until"]
    seconds = (until - since) / 1e9
    key = lags_ms(keys["probes"], report["probe"])
    drains = [t for t in report["drain"] if since <= t <= until]
    rate = (len(drains) - 1) / ((drains[-1] - drains[0]) / 1e9) if len(drains) > 1 else 0.0
    gaps = [(b - a) / 1e6 for a, b in itertools.pairwise(drains)]
    return [
        row(
            "5 console key -> handler p99 under flood (priority F12 binding)",
            percentile(key, 99),
            "ms",
            "p99 <= 100 ms",
            percentile(key, 99) <= 100.0 and len(key) == len(keys["probes"]),
            note=f"{len(key)} of {len(keys['probes'])} presses handled; median "
            f"{percentile(key, 50):.1f}, max {max(key, default=float('nan')):.1f} ms{q}",
        ),
        row(
            f"5 console refresh (log drain timer, nominal {LOG_HZ} Hz) under flood",
            rate,
            "Hz",
            f">= {0.9 * LOG_HZ:.1f} Hz (90 % of nominal)",
            rate >= 0.9 * LOG_HZ,
            note=f"drain gap p99 {percentile(gaps, 99):.0f} ms, max {max(gaps, default=0):.0f} ms; "
            f"terminal output {output_bytes / max(seconds, 1e-9) / 1024:.0f} KiB/s{q}",
        ),
    ]


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
