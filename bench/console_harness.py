"""The console under test, run by bench_console.py inside a real pty: records what it handled.

    python bench/console_harness.py --port PTY --baseline-port PTY --duration S --out FILE

It runs the real CreatureApp over a real Session (engine in a child process, as
`creature-tui` runs the console), rendering to its terminal, plus two things for the bench:
a priority F12 binding whose handler notes the time (key-to-handler), and wrappers that
note when the ESTOP action and the log drain run. A sleep-loop frame sender thread (the
figure-3 baseline) drives a second simulator from this same process. On exit it writes
a JSON report to --out. Times are CLOCK_MONOTONIC nanoseconds, comparable across processes.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import demo_config
from peers import SleepLoopSender, Watcher, demo_lines


def _gc_log() -> None:
    """With BENCH_GC_LOG set, every garbage collection of 1 ms or more is appended to that
    file: pid, generation, start (monotonic ns), milliseconds. This module is also the
    engine child's __mp_main__ (multiprocessing spawns it), so the engine's are there too."""
    import gc
    import os

    path = os.environ.get("BENCH_GC_LOG")
    if not path:
        return
    out = open(path, "a", buffering=1)  # noqa: SIM115 (open for the process's life)
    started = [0, 0]
    import threading

    def note(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            started[:] = time.monotonic_ns(), time.thread_time_ns()
            return
        ms = (time.monotonic_ns() - started[0]) / 1e6
        if ms >= 1.0:
            cpu = (time.thread_time_ns() - started[1]) / 1e6
            who = threading.current_thread().name
            line = f"{os.getpid()} {info['generation']} {started[0]} {ms:.2f} cpu {cpu:.2f}"
            out.write(f"{line} collected {info['collected']} {who}\n")

    gc.callbacks.append(note)
    if os.environ.get("BENCH_GC_TYPES"):  # a diagnostic run: what the full collections walk
        import collections

        def census() -> None:
            while True:
                time.sleep(20.0)
                objs = gc.get_objects(generation=2)
                kinds = collections.Counter(type(o).__qualname__ for o in objs)
                top = ", ".join(f"{k} {n}" for k, n in kinds.most_common(12))
                frozen = gc.get_freeze_count()
                out.write(f"{os.getpid()} census {len(objs)} frozen {frozen}: {top}\n")
                del objs

        threading.Thread(target=census, name="bench-gc-census", daemon=True).start()
    if os.environ.get("BENCH_GC_GARBAGE"):  # a diagnostic run: what the collections free
        import collections

        gc.set_debug(gc.DEBUG_SAVEALL)

        def garbage() -> None:
            while True:
                time.sleep(15.0)
                kinds = collections.Counter(
                    f"{type(o).__module__}.{type(o).__qualname__}" for o in gc.garbage
                )
                n = len(gc.garbage)
                gc.garbage.clear()
                top = ", ".join(f"{k} {c}" for k, c in kinds.most_common(25))
                out.write(f"{os.getpid()} garbage {n}: {top}\n")

        threading.Thread(target=garbage, name="bench-gc-garbage", daemon=True).start()


_gc_log()


def build_app(session: Any, creature: Any, record: dict[str, list[int]]) -> Any:
    """CreatureApp with the bench's probe binding and timing wrappers.

    The space bar's ESTOP already leaves from Textual's input thread in the product
    (creature_tui/ui/estop_driver.py), so the app's own driver is used as it is.
    """
    from textual.binding import Binding

    from creature_tui.ui.app import CreatureApp

    class BenchApp(CreatureApp):
        BINDINGS = [*CreatureApp.BINDINGS, Binding("f12", "bench_probe", show=False, priority=True)]

        def action_bench_probe(self) -> None:
            record["probe"].append(time.monotonic_ns())

        def action_estop(self) -> None:
            record["estop_handler"].append(time.monotonic_ns())
            super().action_estop()

        def drain(self) -> None:
            record["drain"].append(time.monotonic_ns())
            super().drain()

    # what the creature-tui command gives the console: the safety handle and the recording
    # control (not recording) as its listeners; main() runs it in run_console's
    # console_process() (frozen heap, GIL switch interval)
    from creature_tui.record import RecordingControl
    from creature_tui.session.safety import install_safety

    safety = install_safety(session)
    recorder = RecordingControl(session, creature_name=creature.name)
    return BenchApp(session, creature=creature, theme=None, recorder=recorder, watchdog=safety)


def _args() -> argparse.Namespace:
    p = argparse.ArgumentParser()
    p.add_argument("--port", required=True)
    p.add_argument("--baseline-port")
    p.add_argument("--duration", type=float, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--status", required=True, help="file to append 'ready' lines to")
    p.add_argument("--experiment", action="append", default=[], choices=sorted(EXPERIMENTS))
    return p.parse_args()


def main() -> int:
    args = _args()
    for name in args.experiment:
        EXPERIMENTS[name]()

    from creature_tui.config import load_creature
    from creature_tui.session import Session, SessionOptions

    creature = load_creature(demo_config())
    session = Session(creature, {"A": args.port}, SessionOptions(mode="process"))
    status = Path(args.status)
    watcher = ReadyNotes(session, status)
    session.subscribe(watcher)
    record: dict[str, list[int]] = {"probe": [], "estop_handler": [], "drain": []}
    note_input_thread_estop(record)
    app = build_app(session, creature, record)
    sender = None
    if args.baseline_port:
        config_line, pos_line = demo_lines()
        sender = SleepLoopSender(args.baseline_port, config_line, pos_line).start()
    started = time.monotonic_ns()
    session.start()
    app.call_later(lambda: app.set_timer(args.duration, lambda: app.exit(0)))
    from creature_tui.ui.app import console_process

    try:
        with console_process(app):
            app.run()
    finally:
        session.stop()
        app.recorder.close()
        if sender is not None:
            sender.stop()
    Path(args.out).write_text(json.dumps(_report(watcher, started, record)))
    return 0


def note_input_thread_estop(record: dict[str, list[int]]) -> None:
    """Note when the driver's input-thread ESTOP runs and when session.estop() returns."""
    from creature_tui.ui.estop_driver import EstopSender

    send = EstopSender.from_input_thread
    record["estop_input"], record["estop_input_done"] = [], []

    def timed(self: Any) -> None:
        record["estop_input"].append(time.monotonic_ns())
        send(self)
        record["estop_input_done"].append(time.monotonic_ns())

    EstopSender.from_input_thread = timed  # type: ignore[method-assign]

    # And when the input thread's read returned the space: what lies before is the key's
    # way through the terminal's pty, what lies after is Python (the GIL, Textual's parser).
    import os
    import threading

    read = os.read
    record["space_read"] = []

    def stamped(fd: int, n: int) -> bytes:
        data = read(fd, n)
        if b" " in data and threading.current_thread().name == "textual-input":
            record["space_read"].append(time.monotonic_ns())
        return data

    os.read = stamped


def _report(watcher: Watcher, started: int, record: dict[str, list[int]]) -> dict[str, Any]:
    led = watcher.ledger
    return {
        "started_ns": started,
        "lines_in": watcher.lines_in,
        "lost": led.all_lost,
        "out_drop": led.out_drop,
        "stats_seen": led.stats_seen,
        "received_rate": led.received_rate,
        "points": led.points,
        "sent_rate": led.sent_rate,
        "pos_writes": watcher.pos_writes,
        **record,
    }


def _switch(seconds: float) -> Callable[[], None]:
    # Another GIL switch interval than console_process()'s 2 ms (5 ms is CPython's default,
    # as the console had it before): for a before/after. console_process() puts it back.
    def experiment() -> None:
        from creature_tui.ui import app

        app.SWITCH_INTERVAL_S = seconds

    return experiment


def _log_tail() -> None:
    # Only the lines the log pane can keep are written to it; the rest are only counted.
    from creature_tui.ui.logpane import LogPane

    add = LogPane.add

    def add_tail(self: Any, batch: Any, dropped: int = 0) -> None:
        batch = list(batch)
        keep = 200
        add(self, batch[-keep:], dropped + max(0, len(batch) - keep))

    LogPane.add = add_tail  # type: ignore[method-assign]


def _session_nice(value: int) -> Callable[[], None]:
    # The session thread (it decodes the flood) at a higher nice: Textual's loop and the
    # pty's kernel worker win the CPU from it sooner. (Linux: setpriority is per thread.)
    def experiment() -> None:
        import os

        from creature_tui.session.core import Session

        dispatch = Session._dispatch

        def niced(self: Any) -> None:
            os.setpriority(os.PRIO_PROCESS, 0, value)
            dispatch(self)

        Session._dispatch = niced  # type: ignore[method-assign]

    return experiment


def _memory_samples() -> None:
    # Every 5 s, to the file BENCH_MEMORY_SAMPLES names: seconds, the process's RSS (KiB)
    # and Python's allocated blocks. Blocks flat while RSS grows is the allocator's arenas
    # (fragmentation), not objects kept.
    import os
    import threading

    out = open(os.environ["BENCH_MEMORY_SAMPLES"], "w")  # noqa: SIM115 (the thread's own)
    page_kib = os.sysconf("SC_PAGE_SIZE") // 1024
    start = time.monotonic()

    def sample() -> None:
        while True:
            with open("/proc/self/statm") as statm:
                rss = int(statm.read().split()[1]) * page_kib
            out.write(f"{time.monotonic() - start:.1f} {rss} {sys.getallocatedblocks()}\n")
            out.flush()
            time.sleep(5.0)

    threading.Thread(target=sample, name="bench-memory", daemon=True).start()


def _gc_threshold(*thresholds: int) -> Callable[[], None]:
    # The console process's collector thresholds (CPython's are 700, 10, 10).
    def experiment() -> None:
        import gc

        gc.set_threshold(*thresholds)

    return experiment


def _no_slices() -> None:
    # The session's dispatch thread and the UI loop keep the kernel's default slice (they
    # ask for realtime.BULK_SLICE_NS): the way back, to measure what the long slices do.
    import creature_tui.session.core as core
    import creature_tui.ui.app as app

    core.set_slice = app.set_slice = lambda ns, tid=0: False


# Proposed changes tried from the bench without touching the console's code.
EXPERIMENTS = {
    "no-slices": _no_slices,
    "switch-1ms": _switch(0.001),
    "switch-2ms": _switch(0.002),
    "switch-3ms": _switch(0.003),
    "switch-5ms": _switch(0.005),
    "log-tail": _log_tail,
    "gc-10k": _gc_threshold(10_000, 10, 10),
    "gc-50k": _gc_threshold(50_000, 10, 10),
    "gc-t2-100": _gc_threshold(700, 10, 100),
    "memory-samples": _memory_samples,
    "session-nice5": _session_nice(5),
    "session-nice10": _session_nice(10),
}


class ReadyNotes(Watcher):
    """Arms on READY (as an operator pressing `a` would) and tells the bench when it did."""

    def __init__(self, session: Any, status: Path) -> None:
        super().__init__(session)
        self.status = status

    def on_ready(self) -> None:
        with self.status.open("a") as f:
            f.write(f"ready {time.monotonic_ns()}\n")


if __name__ == "__main__":
    sys.exit(main())
