"""Figure 10: the test suite: wall time, and its slowest test (setup + call + teardown).

Runs `python -m pytest -n 4 -q -p no:randomly --durations=0` from the repository root, as
the README's test command (four workers), and reads pytest's durations: a test's time is
taken with the other three running beside it. `--quick` runs only the creature-file
tests (a few seconds), to show the wiring works; the figure is the full run's.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from common import ROOT, row, standalone

WALL_S, SLOWEST_S = 90.0, 3.0
WORKERS = 4  # as the README's test command
QUICK_FILES = "tests/test_config_*.py"
_DURATION = re.compile(r"^\s*([\d.]+)s\s+(setup|call|teardown)\s+(\S+)")
_SUMMARY = re.compile(r"=+ (.* in [\d.]+s.*) =+$")
OUTPUT = Path(tempfile.gettempdir()) / "creature-tui-bench-suite.txt"


def run_suite(quick: bool) -> tuple[float, str, dict[str, float], int]:
    """Wall seconds, pytest's summary line (with the failed tests named), seconds per test
    id, and the exit status."""
    cmd = [sys.executable, "-m", "pytest", "-n", str(WORKERS), "-q", "-p", "no:randomly",
           "--durations=0", "--durations-min=0.05"]  # fmt: skip
    if quick:
        cmd += sorted(str(p.relative_to(ROOT)) for p in ROOT.glob(QUICK_FILES))
    start = time.monotonic()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    wall = time.monotonic() - start
    per_test: dict[str, float] = defaultdict(float)
    summary = ""
    failed = [t.split(" ")[1] for t in proc.stdout.splitlines() if t.startswith("FAILED ")]
    for text in proc.stdout.splitlines():
        if m := _DURATION.match(text):
            per_test[m.group(3)] += float(m.group(1))
        elif m := _SUMMARY.search(text):
            summary = m.group(1)
    summary = summary or proc.stdout.strip().splitlines()[-1:][0]
    if failed:  # pytest's own words on why, kept for whoever reads the row
        OUTPUT.write_text(proc.stdout + proc.stderr)
        summary += f"; failed: {', '.join(failed)}; pytest's output in {OUTPUT}"
    return wall, summary, per_test, proc.returncode


def run(quick: bool = False) -> list[dict[str, Any]]:
    wall, summary, per_test, status = run_suite(quick)
    slow = sorted(per_test.items(), key=lambda kv: -kv[1])
    slowest = slow[0][1] if slow else 0.0
    over = [f"{name} {s:.1f} s" for name, s in slow if s > SLOWEST_S]
    q = f"; QUICK run: only {QUICK_FILES}, not the suite" if quick else ""
    passed = status == 0
    return [
        row(f"10 test suite, wall time (pytest -n {WORKERS} -q -p no:randomly)", wall, "s",
            f"<= {WALL_S:.0f} s, every test passing", wall <= WALL_S and passed,
            note=f"pytest: {summary} (exit {status}){q}"),
        row("10 test suite, slowest test (setup + call + teardown)", slowest, "s",
            f"<= {SLOWEST_S:.0f} s", slowest <= SLOWEST_S,
            note=(f"over {SLOWEST_S:.0f} s: " + ", ".join(over) if over else
                  "top 3: " + ", ".join(f"{n} {s:.2f} s" for n, s in slow[:3])) + q),
    ]  # fmt: skip


if __name__ == "__main__":
    standalone(run)
