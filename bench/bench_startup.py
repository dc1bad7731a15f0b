"""Figure 7: `creature-tui --demo` in a real pty, from spawn to the word READY on the screen.

The baseline is a bare Textual app that shows the word READY at once: the floor that
Python, Textual and this terminal set before any of our code runs.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from typing import Any

from common import median, row, tool

FULL_RUNS, QUICK_RUNS = 7, 1
TARGET_S = 1.5
_ESCAPES = re.compile(
    rb"\x1b\[[0-9;?<>=]*[ -/]*[@-~]|\x1b\][^\x07\x1b]*(\x07|\x1b\\)|\x1b[()=>][0-9A-Za-z]?"
)
BARE_APP = (
    "from textual.app import App\n"
    "from textual.widgets import Static\n"
    "class A(App):\n"
    "    def compose(self):\n"
    "        yield Static('READY')\n"
    "A().run()\n"
)


def time_to_word(
    cmd: list[str], word: bytes = b"READY", timeout: float = 20.0
) -> tuple[float, float]:
    """Seconds from spawn to the first output, and to `word` on screen (inf if never)."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 45, 140, 0, 0))
    env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "TEXTUAL_THEME")}
    env["TERM"] = "xterm-256color"
    t0 = time.monotonic()
    proc = subprocess.Popen(
        cmd, stdin=slave, stdout=slave, stderr=slave, env=env, start_new_session=True
    )
    os.close(slave)
    first, found, buf = float("inf"), float("inf"), b""
    try:
        while time.monotonic() - t0 < timeout:
            ready, _, _ = select.select([master], [], [], 0.05)
            if not ready:
                if proc.poll() is not None:
                    break
                continue
            try:
                data = os.read(master, 1 << 16)
            except OSError:
                break
            first = min(first, time.monotonic() - t0)
            buf += data
            if word in _ESCAPES.sub(b"", buf):
                found = time.monotonic() - t0
                break
    finally:
        _quit(proc, master)
    if found == float("inf"):
        tail = _ESCAPES.sub(b" ", buf).decode(errors="replace").split()
        raise RuntimeError(
            f"{' '.join(cmd[-2:])}: no READY on screen; it showed: " + " ".join(tail[-40:])
        )
    return first, found


def _quit(proc: subprocess.Popen[bytes], master: int) -> None:
    # What we time is over: end its process group (the console and its engine child) now.
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(3.0)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        os.close(master)


def run(quick: bool = False) -> list[dict[str, Any]]:
    runs = QUICK_RUNS if quick else FULL_RUNS
    ours, firsts, bare = [], [], []
    for _ in range(runs):
        bare.append(time_to_word([sys.executable, "-c", BARE_APP])[1])
        first, ready = time_to_word([tool("creature-tui"), "--demo"])
        ours.append(ready)
        firsts.append(first)
    value = median(ours)
    return [
        row(
            "7 start-up, creature-tui --demo to READY on screen (median)",
            value,
            "s",
            f"<= {TARGET_S} s",
            value <= TARGET_S,
            "a bare Textual app showing READY",
            median(bare),
            f"{runs} runs; max {max(ours):.2f} s; first output at {median(firsts):.2f} s"
            + ("; QUICK run" if quick else ""),
        )
    ]


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
