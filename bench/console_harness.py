"""The console under test, run by terminal.ConsoleRun in a real pty: notes what it handled.

    python bench/console_harness.py --port PTY [--baseline-port PTY] --duration S \
        --out REPORT.json --status STATUS

The real CreatureApp over a real Session with its engine in a child process, wired as the
`creature-tui` command wires it (safety handle, recording control), plus what the bench
needs: a priority F12 binding whose handler notes the time (key to handler), a wrapper
noting when the ESTOP action runs, a listener that arms on READY and keeps the line
ledger, and (with --baseline-port) the figure-3 baseline, a sleep-loop frame sender
thread in this same process. Times are CLOCK_MONOTONIC ns, comparable across processes.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import demo_config
from peers import SleepLoopSender, Watcher


def build_app(session: Any, creature: Any, record: dict[str, list[int]], home: Path) -> Any:
    """CreatureApp with the bench's probe binding and ESTOP timing."""
    from textual.binding import Binding

    from creature_tui.record import RecordingControl
    from creature_tui.safety.handle import install_safety
    from creature_tui.ui.app import CreatureApp

    class BenchApp(CreatureApp):
        BINDINGS = [*CreatureApp.BINDINGS, Binding("f12", "bench_probe", show=False, priority=True)]

        def action_bench_probe(self) -> None:
            record["probe"].append(time.monotonic_ns())

        def action_estop(self) -> None:
            record["estop_handler"].append(time.monotonic_ns())
            super().action_estop()

    safety = install_safety(session)
    recorder = RecordingControl(session, creature_name=creature.name, directory=home)
    # The flood's lines are DEBUG: shown, as with --log-level debug, so the console draws them.
    return BenchApp(session, creature=creature, theme=None, recorder=recorder,
                    watchdog=safety, settings_dir=home, log_level=1)  # fmt: skip


def note_engine_sends(session: Any, times: list[int]) -> None:
    """Note when the engine sent each POS (its own clock, in the batches it hands over): the
    frame figure is stamped by the simulated board, whose loop adds jitter of its own."""
    from creature_tui.session.commands import Sent

    handle = session._handle_batch  # bench instrumentation: the session's private seam

    def noting(batch: Any) -> None:
        batch = list(batch)
        times.extend(int(e.t * 1e9) for e in batch if type(e) is Sent and b"POS" in e.data[:4])
        handle(batch)

    session._handle_batch = noting


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--port", required=True)
    p.add_argument("--baseline-port")
    p.add_argument("--duration", type=float, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--status", required=True, help="a 'ready NS' line is appended per READY")
    args = p.parse_args()

    from creature_tui.config import load_creature
    from creature_tui.session import Session, SessionOptions
    from creature_tui.ui import tune_collector

    creature = load_creature(demo_config())
    session = Session(creature, {"A": args.port}, SessionOptions(mode="process"))
    watcher = Watcher(session, status=Path(args.status))
    session.subscribe(watcher)
    record: dict[str, list[int]] = {"probe": [], "estop_handler": [], "engine_pos": []}
    note_engine_sends(session, record["engine_pos"])
    home = tempfile.TemporaryDirectory(prefix="creature-console-home-")
    app = build_app(session, creature, record, Path(home.name))
    sender = SleepLoopSender(args.baseline_port).start() if args.baseline_port else None
    session.start()
    app.call_later(lambda: app.set_timer(args.duration, lambda: app.exit(0)))
    tune_collector()  # as run_console
    try:
        app.run()
    finally:
        session.stop()
        app.recorder.close()
        if sender is not None:
            sender.stop()
        home.cleanup()
    report = {"ledger": watcher.ledger.to_dict(), "readies": watcher.readies, **record}
    Path(args.out).write_text(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
