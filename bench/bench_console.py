"""Figures 3, 4 (key), 5 and 6: the console in a real pty, idle and at 2,000 lines/s.

Two runs of the instrumented console (console_harness.py), each on two simulators: board A
is the console's (idle, then flooding 2,000 lines/s) and stamps every line it receives;
board B gets the figure-3 baseline, a plain sleep-loop sender thread inside the console's
process. In each run the bench presses F12 (a probe binding) every ~200 ms while frames
are timed, then ESTOP (space) a number of times, power-cycling the board after each.
The loaded run lasts 10 minutes and its resident size is sampled throughout (figure 6).
The idle run is the baseline of the keys' figures.
"""

from __future__ import annotations

import math
import random
import time
from typing import Any

from common import (
    arrival_ms,
    children_of,
    describe_frames,
    frame_figures,
    percentile,
    row,
    rss_kib,
    spawn_sim,
    spread,
    standalone,
)
from terminal import ConsoleRun

LOAD = 2_000  # lines/s: a chatty board, ten times what the firmware sends
FULL = {"frames": 60.0, "estops": 12, "memory": (60.0, 600.0)}
QUICK = {"frames": 3.0, "estops": 2, "memory": (2.0, 6.0)}


def estop_rounds(
    console: ConsoleRun, sim: Any, count: int, rnd: random.Random
) -> tuple[list[int], int]:
    """Press ESTOP `count` times, bringing the board back after each; the press times and
    how many rounds never came back READY."""
    presses, stuck = [], 0
    for _ in range(count):
        readies = console.readies()
        presses.append(console.press("estop"))
        time.sleep(0.3)
        if not sim.power_cycle():  # an older simulator: a reopened port clears its ESTOP
            console.press("disconnect")
            time.sleep(0.3)
            console.press("connect")
        console.press("rearm")
        if not console.wait_ready(readies + 1, timeout=10.0):
            stuck += 1
        time.sleep(rnd.uniform(0.2, 0.4))  # a random phase against the frame ticks
    return presses, stuck


def one_run(flood: float, plan: dict[str, Any], memory: bool) -> dict[str, Any]:
    """One console run: frames and probe keys, RSS (if `memory`), then ESTOPs."""
    early, late = plan["memory"] if memory else (0.0, 0.0)
    flood_args = ("--flood", str(flood)) if flood else ()
    with spawn_sim(*flood_args, probe=True) as board, spawn_sim(probe=True) as base:
        console = ConsoleRun(board.pty, late + plan["frames"] + plan["estops"] * 15 + 60, base.pty)
        try:
            if not console.wait_ready(1):
                raise RuntimeError(f"the console never reached READY: {console.screen()}")
            started, rnd = time.monotonic(), random.Random(17)
            time.sleep(1.0)
            pids = [console.pid, *children_of(console.pid)]  # the engine child stays
            rss: dict[float, int] = {}
            since = time.monotonic_ns()
            probes = []
            while time.monotonic_ns() - since < plan["frames"] * 1e9:
                probes.append(console.press("probe"))
                rss[time.monotonic() - started] = sum(map(rss_kib, pids))
                time.sleep(rnd.uniform(0.15, 0.25))
            until = time.monotonic_ns()
            while memory and (at := time.monotonic() - started) <= late:
                rss[at] = sum(map(rss_kib, pids))
                time.sleep(1.0)
            presses, stuck = estop_rounds(console, board, plan["estops"], rnd)
        finally:
            report = console.finish()
    return {
        "frames": frame_figures(board.timing, since, until),
        "baseline": frame_figures(base.timing, since, until),
        "engine": frame_figures([(ns, "POS") for ns in report["engine_pos"]], since, until),
        "keys": lags_ms(probes, report["probe"]),
        "estop": arrival_ms(presses, board.timing, "ESTOP"),
        "estop_handler": lags_ms(presses, report["estop_handler"]),
        "stuck": stuck,
        "rss": rss,
        "early_late": (early, late),
    }


def lags_ms(pressed: list[int], handled: list[int]) -> list[float]:
    """Press to handler run, in ms, pairing them in order (keys are handled first in, first
    out); a press that was never handled counts as infinitely late."""
    return [(handled[i] - p) / 1e6 if i < len(handled) else math.inf for i, p in enumerate(pressed)]


def rss_near(rss: dict[float, int], at: float, span: float = 3.0) -> float:
    """The median RSS (MB) of the samples in the `span` seconds up to `at`."""
    near = sorted(kib for t, kib in rss.items() if at - span <= t <= at)
    if not near:
        near = [rss[min(rss, key=lambda t: abs(t - at))]]
    return near[len(near) // 2] / 1024


def frame_row(label: str, run: dict[str, Any], p99: float, top: float | None,
              note: str) -> dict[str, Any]:  # fmt: skip
    ours, base, engine = run["frames"], run["baseline"], run["engine"]
    met = ours["p99_ms"] <= p99 and ours["missed"] == 0 and ours["frames"] > 10
    met = met and (top is None or ours["max_ms"] <= top)
    target = f"p99 <= {p99:g} ms" + (f", max <= {top:g} ms" if top else "") + ", 0 missed"
    return row(f"3 frame interval error at the board, 50 Hz, {label}", ours["p99_ms"], "ms p99",
               target, met, "a sleep(0.02) sender thread in the console's process",
               base["p99_ms"], f"ours {describe_frames(ours)}; baseline {describe_frames(base)}"
               f"; the engine's own send times {_jitter(engine)}" + note)  # fmt: skip


def _jitter(f: dict[str, float]) -> str:
    return f"p50 {f['p50_ms']:.3f} / p99 {f['p99_ms']:.3f} / max {f['max_ms']:.3f} ms"


def rows_for(idle: dict[str, Any], load: dict[str, Any], q: str) -> list[dict[str, Any]]:
    key_p99, idle_key_p99 = percentile(load["keys"], 99), percentile(idle["keys"], 99)
    est_p99, idle_est_p99 = percentile(load["estop"], 99), percentile(idle["estop"], 99)
    early, late = load["early_late"]
    first, last = rss_near(load["rss"], early), rss_near(load["rss"], late)
    stuck = sum(r["stuck"] for r in (idle, load))
    stuck_note = f"; {stuck} rounds never came back READY" if stuck else ""
    return [
        frame_row("idle console", idle, 1.0, None, q),
        frame_row(f"console, board at {LOAD:,} lines/s", load, 2.0, 5.0, q),
        row(f"4 ESTOP key (space) in the console -> board, board at {LOAD:,} lines/s", est_p99,
            "ms p99", "p99 <= 50 ms", est_p99 <= 50.0 and len(load["estop"]) > 0,
            "the idle console", idle_est_p99,
            f"ours {spread(load['estop'])}; idle {spread(idle['estop'])}; key to the ESTOP "
            f"action {spread(load['estop_handler'])}{stuck_note}{q}"),
        row(f"5 key -> handler in the console, board at {LOAD:,} lines/s", key_p99, "ms p99",
            "p99 <= 100 ms", key_p99 <= 100.0,
            "the idle console", idle_key_p99,
            f"a priority F12 binding; ours {spread(load['keys'])}; idle {spread(idle['keys'])}{q}"),
        row(f"6 console RSS growth after the first minute, board at {LOAD:,} lines/s",
            last - first, "MB", "<= +20 MB over 10 minutes", last - first <= 20.0,
            f"RSS at {early:.0f} s (console + engine processes)", first,
            f"{first:.1f} MB at {early:.0f} s -> {last:.1f} MB at {late:.0f} s, peak "
            f"{max(load['rss'].values()) / 1024:.1f} MB"
            + (f"; QUICK run: {early:.0f} s -> {late:.0f} s, not 1 -> 10 minutes" if q else ""),
            ratio=False),
    ]  # fmt: skip


def run(quick: bool = False) -> list[dict[str, Any]]:
    plan = QUICK if quick else FULL
    idle = one_run(0.0, plan, memory=False)
    load = one_run(LOAD, plan, memory=True)
    q = f"; QUICK run: {plan['frames']:.0f} s of frames, not 60" if quick else ""
    return rows_for(idle, load, q)


if __name__ == "__main__":
    standalone(run)
