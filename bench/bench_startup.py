"""Figure 7: `creature-tui --demo` in a real pty, from the board's first INIT to READY on screen.

The board's first INIT is the first line the console's recording (`--record`) kept from
it: recording times are CLOCK_MONOTONIC, as the bench's, so the two can be set side by
side. The simulated board, like the firmware, sends its first INIT a while after the port
opens; what a user waits for after that is ours. Baseline, in the same run: a bare Textual
app showing the word READY, from spawn to screen (the floor Python and Textual set).
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
from pathlib import Path
from typing import Any

from common import median, row, standalone, tool
from terminal import READY_ON_SCREEN, Terminal

FULL_RUNS, QUICK_RUNS = 5, 1
TARGET_S = 0.5
BARE_APP = (
    "from textual.app import App\n"
    "from textual.widgets import Static\n"
    "class A(App):\n"
    "    def compose(self):\n"
    "        yield Static('READY')\n"
    "A().run()\n"
)


def first_line(recording: Path, prefix: str) -> float:
    """When (monotonic seconds) the first line from the board starting with `prefix` came."""
    rows = recording.read_text().splitlines()
    t0 = float(json.loads(rows[0])["t0"])
    for text in rows[1:]:
        r = json.loads(text)
        if r.get("d") == "in" and str(r.get("line", "")).startswith(prefix):
            return t0 + float(r["t"])
    raise RuntimeError(f"{recording}: no {prefix} line from the board")


def demo_once() -> dict[str, float]:
    """One `--demo` start: spawn, first INIT, the board's READY, READY on screen (seconds)."""
    with tempfile.TemporaryDirectory(prefix="creature-startup-") as tmp:
        recording = Path(tmp) / "start.jsonl"
        cmd = [tool("creature-tui"), "--demo", "--record", str(recording)]
        term = Terminal(cmd, cwd=tmp, watch=READY_ON_SCREEN)
        try:
            on_screen = term.wait_for()
        finally:
            term.close()
        init, ready = first_line(recording, "INIT"), first_line(recording, "READY")
    return {"spawn": term.started, "init": init, "ready": ready, "screen": on_screen}


def bare_once() -> float:
    term = Terminal([sys.executable, "-c", BARE_APP], watch=re.compile(rb"READY"))
    try:
        return term.wait_for() - term.started
    finally:
        term.close()


def run(quick: bool = False) -> list[dict[str, Any]]:
    runs = [(demo_once(), bare_once()) for _ in range(QUICK_RUNS if quick else FULL_RUNS)]
    after_init = [d["screen"] - d["init"] for d, _ in runs]
    value = median(after_init)
    spawn_init = median([d["init"] - d["spawn"] for d, _ in runs])
    handshake = median([(d["ready"] - d["init"]) * 1e3 for d, _ in runs])
    spawn_screen = median([d["screen"] - d["spawn"] for d, _ in runs])
    note = (
        f"{len(runs)} runs, max {max(after_init):.2f} s; from spawn: first INIT at "
        f"{spawn_init:.2f} s, READY on screen at {spawn_screen:.2f} s; INIT -> the board's "
        f"READY line {handshake:.0f} ms; started with --record to know the INIT's time"
        + ("; QUICK run" if quick else "")
    )
    return [
        row(
            "7 start-up: --demo, the board's first INIT -> READY on screen (median)",
            value,
            "s",
            f"<= {TARGET_S} s",
            value <= TARGET_S,
            "a bare Textual app, spawn -> its word on screen",
            median([b for _, b in runs]),
            note,
        )
    ]


if __name__ == "__main__":
    standalone(run)
