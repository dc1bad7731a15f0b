"""Figure 9: CPU at rest: the `--demo` console, disarmed, READY, for 60 s.

`creature-tui --demo` in a real pty (its engine child and the simulated board inside it
are its children), from a few seconds after READY is on screen. Baseline, in the same
window: a bare Textual app showing one word, idle, in a pty of its own.
"""

from __future__ import annotations

import math
import re
import sys
import time
from typing import Any

from bench_startup import BARE_APP
from common import children_of, cpu_seconds, row, standalone, tool
from terminal import READY_ON_SCREEN, Terminal

FULL_S, QUICK_S = 60.0, 5.0
SETTLE_S = 3.0
TARGET_PERCENT = 2.0


def tree_cpu(pid: int) -> tuple[float, float]:
    """CPU seconds so far of a process and of all its descendants."""
    kids = [cpu_seconds(c) for c in children_of(pid)]
    return cpu_seconds(pid), sum(k for k in kids if not math.isnan(k))  # nan: gone


def run(quick: bool = False) -> list[dict[str, Any]]:
    seconds = QUICK_S if quick else FULL_S
    console = Terminal([tool("creature-tui"), "--demo"], watch=READY_ON_SCREEN)
    bare = Terminal([sys.executable, "-c", BARE_APP], watch=re.compile(rb"READY"))
    try:
        console.wait_for()
        bare.wait_for()
        time.sleep(SETTLE_S)
        t0, (ours0, kids0), (bare0, _) = time.monotonic(), tree_cpu(console.pid), tree_cpu(bare.pid)
        time.sleep(seconds)
        elapsed = time.monotonic() - t0
        (ours1, kids1), (bare1, _) = tree_cpu(console.pid), tree_cpu(bare.pid)
        drawn = console.output_bytes
    finally:
        console.close()
        bare.close()
    ours, kids = (ours1 - ours0) / elapsed * 100, (kids1 - kids0) / elapsed * 100
    base = (bare1 - bare0) / elapsed * 100
    note = (
        f"{elapsed:.0f} s from {SETTLE_S:.0f} s after READY on screen; console process "
        f"{ours:.2f} %, its children (engine, simulated board) {kids:.2f} %, together "
        f"{ours + kids:.2f} % of a core; {drawn / 1024:.0f} KiB drawn in all"
        + ("; QUICK run" if quick else "")
    )
    return [
        row(
            "9 CPU at rest: --demo console, disarmed, READY",
            ours,
            "% of a core",
            f"console process <= {TARGET_PERCENT:g} %",
            ours <= TARGET_PERCENT,
            "a bare idle Textual app",
            base,
            note,
        )
    ]


if __name__ == "__main__":
    standalone(run)
