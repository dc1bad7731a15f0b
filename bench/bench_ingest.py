"""Figure 2: ingest over a pty at 20,000 lines/s, headless and with the console: 0 lines lost.

A flooding `creature-sim` on a real pty; lines lost are counted against the board's own
STATS counters (peers.Ledger). Baseline, in the same run: the same pty read by a plain
pyserial `readline()` loop.
"""

from __future__ import annotations

import json
import subprocess
import tempfile
import time
from typing import IO, Any

from common import demo_config, row, spawn_sim, standalone, tool
from peers import Ledger, stats_values
from terminal import ConsoleRun

FLOOD = 20_000
MAX_LAG_S = 1.0  # a consumer further behind the session's reads than this is not keeping up
FULL = {"seconds": 60.0, "baseline": 10.0}
QUICK = {"seconds": 3.0, "baseline": 1.0}


def readline_reader(seconds: float) -> Ledger:
    """The baseline: pyserial's readline() on the flooding pty, counting lines. A reader
    this slow reads STATS long after the board wrote them, so what it has not read by the
    end (at the flood's rate) counts as lost too."""
    import serial

    ledger, received = Ledger(), 0
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        port = serial.Serial(sim.pty, timeout=0.1)
        try:
            start = time.monotonic()
            while (now := time.monotonic()) < start + seconds:
                line = port.readline()
                if line.startswith(b"STATS"):
                    ledger.stats(now, stats_values(line.rstrip()), received, now)
                received += bool(line)
            ledger.lost = max(ledger.lost, int(FLOOD * (now - start)) - received)
        finally:
            port.close()
    return ledger


def count_headless(stream: IO[bytes], ledger: Ledger) -> None:
    """Count the line events of `creature-tui --headless` output; STATS feed the ledger."""
    partial, received = b"", 0
    while chunk := stream.read1(1 << 16):  # type: ignore[attr-defined]
        lines = (partial + chunk).split(b"\n")
        partial = lines.pop()
        for line in lines:
            if b'"event":"message"' in line:
                if b'"Stats"' in line:
                    doc = json.loads(line)
                    data = doc["data"]
                    ledger.stats(doc["t"], data.get("values", data), received, time.monotonic())
                received += 1
            elif b'"event":"bad_line"' in line:
                received += 1


def headless(seconds: float) -> tuple[Ledger, str]:
    """`creature-tui --headless` on the flooding pty for `seconds`; its ledger and errors."""
    ledger = Ledger()
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim, tempfile.TemporaryFile() as err:
        cmd = [tool("creature-tui"), "--headless", sim.pty, "--config", demo_config()]
        proc = subprocess.Popen([*cmd, "--duration", str(seconds)], stdout=subprocess.PIPE,
                                stderr=err)  # fmt: skip
        assert proc.stdout is not None
        count_headless(proc.stdout, ledger)
        proc.wait(15.0)
        err.seek(0)
        problem = err.read().decode(errors="replace")[-300:] if proc.returncode else ""
    return ledger, problem


def console(seconds: float) -> Ledger:
    """The console (engine in its child process, drawing in a pty) on the flooding pty."""
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        run = ConsoleRun(sim.pty, seconds + 60)
        try:
            if not run.wait_ready(1):
                raise RuntimeError(f"the console never reached READY: {run.screen()}")
            time.sleep(seconds)
        finally:
            report = run.finish()
    return Ledger.from_dict(report["ledger"])


def ingest_row(
    label: str, ours: Ledger, base: Ledger, seconds: float, extra: str
) -> dict[str, Any]:
    keeps_up = ours.stats_seen > 1 and ours.lag_last <= MAX_LAG_S
    met = ours.all_lost == 0 and keeps_up and ours.span >= 0.8 * seconds
    note = f"ours: {ours.describe()}; readline(): {base.describe()}{extra}"
    return row(f"2 ingest, {label}, {FLOOD:,} lines/s over a pty", ours.all_lost, "lines lost",
               f"0 lost over {FULL['seconds']:.0f} s, consumer <= {MAX_LAG_S:.0f} s behind", met,
               "pyserial readline() on the same pty", base.all_lost, note,
               ratio=False)  # fmt: skip


def run(quick: bool = False) -> list[dict[str, Any]]:
    plan = QUICK if quick else FULL
    seconds = plan["seconds"]
    base = readline_reader(plan["baseline"])
    extra = f"; QUICK run: {seconds:.0f} s, not 60" if quick else ""
    ours, problem = headless(seconds)
    failed = f"; creature-tui failed: {problem}" if problem else ""
    rows = [ingest_row("headless (creature-tui --headless)", ours, base, seconds, extra + failed)]
    shown = console(seconds)
    rows.append(ingest_row("console (engine process, drawing)", shown, base, seconds, extra))
    return rows


if __name__ == "__main__":
    standalone(run)
