"""Quick look at frame timing: engine in a thread vs a child process, idle and with a busy GIL.

Not a test. Runs `creature-sim --timing-log FILE` as a subprocess (the board's side, in its
own process), connects a Session to its pty with the demo creature, arms, and after
`--seconds` reads back when each POS line arrived at the board. Prints, per case, the
p50/p99/max of |interval - 20 ms| between consecutive POS arrivals, the worst interval, and
frames received vs expected. `--burn` adds a pure-Python CPU-burning thread in the
session's process, holding the GIL as a busy UI would. The simulator is only a timing probe
here, so it gets SCHED_FIFO above the engine where permitted (common.PROBE_PRIORITY); the
engine asks for its own priority unless `--no-realtime`; the burner stays normal.

    .venv/bin/python bench/bench_frames_quick.py --seconds 10 [--no-realtime]
"""

from __future__ import annotations

import argparse
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from common import PROBE_PRIORITY, realtime

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.session import EngineOptions, Notice, Session, SessionOptions

PERIOD_NS = 20_000_000
BIN = Path(sys.executable).parent


def percentile(values: list[float], p: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    k = (len(ordered) - 1) * p / 100
    lo = int(k)
    hi = min(lo + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def start_sim(log: str) -> tuple[subprocess.Popen[bytes], str]:
    cmd = [str(BIN / "creature-sim"), "--timing-log", log, "--init-period", "0.2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE)
    assert proc.stdout is not None
    path = proc.stdout.readline().decode().strip()
    if not path.startswith("/dev/"):
        proc.kill()
        raise SystemExit(f"creature-sim printed {path!r}, not a pty path")
    realtime(proc.pid, PROBE_PRIORITY)  # the probe: never waits behind what it times
    return proc, path


def burn(stop: threading.Event) -> None:
    """A busy UI thread: pure Python, so it holds the GIL between switch intervals."""
    x = 0
    while not stop.is_set():
        for i in range(10_000):
            x += i * i % 7


class Scheduling:
    """Keeps the text of the engine's `realtime` notice."""

    text = "engine scheduling not reported"

    def on_event(self, event: object) -> None:
        if isinstance(event, Notice) and event.kind == "realtime":
            self.text = event.text


def run_case(mode: str, busy: bool, seconds: float, rt: bool = True) -> dict[str, float]:
    fd, log = tempfile.mkstemp(prefix="frames-", suffix=".log")
    os.close(fd)
    proc, path = start_sim(log)
    options = SessionOptions(engine=EngineOptions(realtime=rt), mode=mode)  # type: ignore[arg-type]
    session = Session(load_creature(demo_creature_path()), {"A": path}, options)
    scheduling = Scheduling()
    session.subscribe(scheduling)
    stop = threading.Event()
    burner = threading.Thread(target=burn, args=(stop,), daemon=True)
    try:
        session.start()
        end = time.monotonic() + 10
        while session.telemetry.snapshot("A").state != "READY":
            if time.monotonic() > end:
                raise SystemExit("no READY from the simulator within 10 s")
            time.sleep(0.01)
        session.arm("bench")
        if busy:
            burner.start()
        time.sleep(seconds)  # the measurement window: wall time is the point here
    finally:
        stop.set()
        if burner.is_alive():
            burner.join()
        session.stop()
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
    print(f"# {mode} {'busy' if busy else 'idle'}: {scheduling.text}", flush=True)
    return analyse(log, seconds)


def analyse(log: str, seconds: float) -> dict[str, float]:
    arrivals = []
    with open(log) as f:
        for line in f:
            ns, _, kind = line.rstrip("\n").partition("\t")
            if kind == "POS":
                arrivals.append(int(ns))
    os.unlink(log)
    intervals = [b - a for a, b in itertools.pairwise(arrivals)]
    errors_ms = [abs(i - PERIOD_NS) / 1e6 for i in intervals]
    return {
        "frames": len(arrivals),
        "expected": seconds * 1e9 / PERIOD_NS,
        "p50_err_ms": percentile(errors_ms, 50),
        "p99_err_ms": percentile(errors_ms, 99),
        "max_err_ms": max(errors_ms, default=float("nan")),
        "max_interval_ms": max(intervals, default=0) / 1e6,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--modes", default="thread,process")
    parser.add_argument("--no-burn", action="store_true", help="skip the busy-GIL cases")
    parser.add_argument("--no-realtime", action="store_true", help="the engine asks for none")
    args = parser.parse_args()
    cases = [(m, False) for m in args.modes.split(",")]
    if not args.no_burn:
        cases += [(m, True) for m in args.modes.split(",")]
    load = os.getloadavg()
    print(f"{os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    print(f"{'mode':8} {'load':5} {'frames':>12} {'p50 err':>8} {'p99 err':>8} "
          f"{'max err':>8} {'max gap':>8}  (ms)")  # fmt: skip
    for mode, busy in cases:
        r = run_case(mode, busy, args.seconds, not args.no_realtime)
        print(
            f"{mode:8} {'busy' if busy else 'idle':5} {r['frames']:>5}/{r['expected']:<6.0f} "
            f"{r['p50_err_ms']:8.3f} {r['p99_err_ms']:8.3f} {r['max_err_ms']:8.3f} "
            f"{r['max_interval_ms']:8.3f}",
            flush=True,
        )


if __name__ == "__main__":
    main()
