"""Figure 2, headless half: ingest over a real pty from a flooding simulator, vs readline()."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import IO, Any

import serial
from common import demo_config, row, spawn_sim, tool
from peers import Ledger, stats_values

FLOOD = 20_200  # 1 % over the target, so that window jitter cannot hide a miss
TARGET = 20_000.0
MAX_LAG_S = 1.0  # a consumer further behind than this at the end is not keeping up
FULL_S, QUICK_S = 60.0, 3.0
BASELINE_FULL_S, BASELINE_QUICK_S = 20.0, 2.0


def count_headless_events(stream: IO[bytes], ledger: Ledger) -> None:
    """Count every line event in `creature-tui --headless` JSON output; STATS feed the ledger."""
    partial = b""
    while chunk := stream.read1(1 << 16):  # type: ignore[attr-defined]
        lines = (partial + chunk).split(b"\n")
        partial = lines.pop()
        for line in lines:
            if line.startswith(b'{"event":"message"'):
                if b'"type":"Stats"' in line:
                    doc = json.loads(line)
                    ledger.stats(doc["t"], doc["data"]["values"], time.monotonic())
                ledger.received += 1
            elif line.startswith(b'{"event":"bad_line"'):
                ledger.received += 1


def headless(seconds: float) -> tuple[Ledger, str]:
    """`creature-tui --headless` on the flooding simulator's pty for `seconds`."""
    ledger = Ledger()
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim, tempfile.TemporaryFile() as err:
        cmd = [tool("creature-tui"), "--headless", sim.pty, "--config", demo_config()]
        cmd += ["--duration", str(seconds)]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err)
        assert proc.stdout is not None
        count_headless_events(proc.stdout, ledger)
        proc.wait(10.0)
        err.seek(0)
        problem = err.read().decode(errors="replace")[-300:] if proc.returncode else ""
    return ledger, problem


def readline_reader(seconds: float) -> Ledger:
    """The baseline: the same pty read with pyserial's readline(), counting lines."""
    ledger = Ledger()
    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        port = serial.Serial(sim.pty, timeout=0.1)
        try:
            start = time.monotonic()
            end = start + seconds
            while time.monotonic() < end:
                line = port.readline()
                if not line:
                    continue
                if line.startswith(b"STATS"):
                    ledger.stats(time.monotonic(), stats_values(line.rstrip()))
                ledger.received += 1
            # What it never got to: STATS it has not read yet cannot show these, so count
            # the shortfall against the flood rate itself (queued or dropped by the board).
            behind = int(FLOOD * (time.monotonic() - start)) - ledger.received
            ledger.lost = max(ledger.lost, behind)
        finally:
            port.close()
    return ledger


def ingest_row(
    label: str, ours: Ledger, base: Ledger, seconds: float, extra: str
) -> dict[str, Any]:
    """One figure-2 line: our rate against the readline() reader's, with both losses.

    The rate is taken in the consumer's clock (when the listener or the reader of the JSON
    got each line), and the consumer must keep up: since the engine's events wait in a
    non-blocking buffer, a slow consumer no longer costs lines at once but falls behind.
    """
    rate = ours.seen_rate
    keeps_up = ours.lag_last <= MAX_LAG_S
    note = (
        f"{seconds:.0f} s; lost {ours.all_lost} of {ours.received + ours.all_lost}; "
        f"session read {ours.received_rate:,.0f} lines/s; consumer behind the session by "
        f"{ours.lag_last:.2f} s at the last STATS (max {ours.lag_max:.2f} s); "
        f"readline() lost or left behind {base.all_lost:,}; "
        f"board sent {ours.sent_rate:,.0f} lines/s{extra}"
    )
    return row(
        f"2 ingest, {label}, {FLOOD:,} lines/s flood over a pty",
        rate,
        "lines/s",
        f">= {TARGET:,.0f} lines/s, 0 lost, consumer <= {MAX_LAG_S:.0f} s behind",
        rate >= TARGET and ours.all_lost == 0 and ours.stats_seen > 1 and keeps_up,
        "same pty read with pyserial readline()",
        base.received_rate,
        note,
    )


def baseline(quick: bool) -> Ledger:
    """The readline() reader's ledger; left in BENCH_RUN_DIR for the console's figure 2."""
    ledger = readline_reader(BASELINE_QUICK_S if quick else BASELINE_FULL_S)
    shared = os.environ.get("BENCH_RUN_DIR")
    if shared:
        Path(shared, "readline.json").write_text(json.dumps(dataclasses.asdict(ledger)))
    return ledger


def run(quick: bool = False) -> list[dict[str, Any]]:
    seconds = QUICK_S if quick else FULL_S
    base = baseline(quick)  # first and alone: measured in this run, disturbing nothing
    ours, problem = headless(seconds)
    extra = f"; QUICK run ({seconds:.0f} s, not 60 s)" if quick else ""
    extra += f"; creature-tui failed: {problem}" if problem else ""
    return [ingest_row("headless (creature-tui --headless)", ours, base, seconds, extra)]


if __name__ == "__main__":
    for r in run(quick=True):
        print(r)
