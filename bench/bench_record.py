"""Figure 8: recording a live session at 20,000 lines/s: 0 lines lost.

A real Session (engine in a thread, as headless runs it) on a flooding `creature-sim` pty,
with the product's RecordingControl writing every line. Lost is what the board sent that
the host never got (peers.Ledger, from the board's STATS) plus what the host got that is
not in the file. Baseline, in the same run: the same session with a naive recorder
instead (json.dumps, write and flush per line, on the dispatch thread).
"""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from pathlib import Path
from typing import IO, Any

from bench_ingest import FLOOD
from common import demo_config, row, spawn_sim, standalone
from peers import Ledger, Watcher

FULL_S, QUICK_S = 20.0, 3.0


class NaiveRecorder:
    """The baseline: one json.dumps, write and flush per line, on the caller's thread."""

    def __init__(self, path: Path) -> None:
        from creature_tui.session import LineIO

        self.accepts = frozenset({LineIO})
        self._file: IO[str] = path.open("w", encoding="utf-8")

    def on_event(self, event: Any) -> None:
        row = {"t": event.t, "m": event.module, "d": event.direction.value,
               "line": event.raw.decode("latin-1")}  # fmt: skip
        self._file.write(json.dumps(row) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def record(seconds: float, path: Path, naive: bool) -> tuple[Ledger, int, int]:
    """Record the flood for `seconds`: the ledger, lines the host got, line rows in the file."""
    from creature_tui.config import load_creature
    from creature_tui.record import RecordingControl
    from creature_tui.session import Session

    with spawn_sim("--flood", str(FLOOD), timing=False) as sim:
        session = Session(load_creature(demo_config()), {"A": sim.pty})
        watcher = Watcher(session)
        session.subscribe(watcher)
        recorder: Any = NaiveRecorder(path) if naive else RecordingControl(session, path=path)
        if naive:
            session.subscribe(recorder)
        try:
            session.start()
            time.sleep(seconds)
        finally:
            with contextlib.suppress(Exception):
                session.stop()
            recorder.close()
        received = watcher.received()
    with path.open("rb") as f:
        rows = sum(1 for line in f if b'"d":"in"' in line.replace(b": ", b":"))
    return watcher.ledger, received, rows


def run(quick: bool = False) -> list[dict[str, Any]]:
    seconds = QUICK_S if quick else FULL_S
    with tempfile.TemporaryDirectory(prefix="creature-record-") as tmp:
        ours, got, rows = record(seconds, Path(tmp, "ours.jsonl"), naive=False)
        size = Path(tmp, "ours.jsonl").stat().st_size
        base, base_got, base_rows = record(seconds, Path(tmp, "naive.jsonl"), naive=True)
    lost = ours.all_lost + max(0, got - rows)
    base_lost = base.all_lost + max(0, base_got - base_rows)
    note = (
        f"{seconds:.0f} s; ours: {got:,} lines received, {rows:,} in the file, "
        f"{size / seconds / 1e6:.1f} MB/s written; {ours.describe()}; naive: {base_got:,} "
        f"received, {base_rows:,} in the file; {base.describe()}" + ("; QUICK run" if quick else "")
    )
    met = lost == 0 and ours.stats_seen > 1 and ours.received_rate >= 0.99 * FLOOD
    return [
        row(
            f"8 recording a live session, board at {FLOOD:,} lines/s",
            lost,
            "lines lost",
            "0 lost",
            met,
            "a naive recorder: json.dumps, write, flush per line",
            base_lost,
            note,
            ratio=False,
        )
    ]


if __name__ == "__main__":
    standalone(run)
