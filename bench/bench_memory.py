"""Figure 6: the console's resident size under the flood, at 1 minute against 10 minutes.

RSS is the console process and its engine child together (from /proc), sampled every
half second; `--quick` compares 3 s with 12 s instead and says so.
"""

from __future__ import annotations

import time
from typing import Any

from bench_ingest import FLOOD
from common import FLOOD_PRIORITY, median, realtime, row, spawn_sim, tree_rss_kib
from console_run import ConsoleRun

FULL = (60.0, 600.0)
QUICK = (2.0, 6.0)
TARGET_MB = 20.0


def sample(console: ConsoleRun, late: float) -> dict[float, int]:
    """Tree RSS in KiB by seconds since READY, up to `late`."""
    if not console.wait_ready(1):
        raise RuntimeError("the console never reached READY")
    t0 = time.monotonic()
    out: dict[float, int] = {}
    while (now := time.monotonic() - t0) <= late:
        out[now] = tree_rss_kib(console.pid)
        time.sleep(0.5)
    return out


def near(samples: dict[float, int], at: float, span: float = 2.0) -> float:
    """The median RSS (MB) of the samples within `span` seconds before `at`."""
    picked = [kib for t, kib in samples.items() if at - span <= t <= at] or [
        samples[min(samples, key=lambda t: abs(t - at))]
    ]
    return median(picked) / 1024


def run(quick: bool = False) -> list[dict[str, Any]]:
    early, late = QUICK if quick else FULL
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        realtime(sim.pid, FLOOD_PRIORITY)  # as in bench_console
        console = ConsoleRun(sim.pty, late + 60)
        try:
            samples = sample(console, late)
        finally:
            report = console.finish()
    first, last = near(samples, early), near(samples, late)
    marks = [early + (late - early) * k / 4 for k in range(5)]
    trend = " -> ".join(f"{near(samples, m):.1f}" for m in marks)
    peak = max(samples.values()) / 1024
    growth = last - first
    scale = f"QUICK run: {early:.0f} s vs {late:.0f} s, not 1 vs 10 minutes; " if quick else ""
    return [
        row(
            f"6 console RSS growth under the flood, {early:.0f} s -> {late:.0f} s",
            growth,
            "MB",
            f"<= {TARGET_MB:.0f} MB",
            growth <= TARGET_MB,
            note=f"{scale}{first:.1f} MB -> {last:.1f} MB (peak {peak:.1f}; at quarters: {trend}); "
            "console + engine "
            f"processes; {report['lines_in']:,} lines received, {report['lost']:,} lost",
        )
    ]


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
