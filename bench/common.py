"""Shared bench helpers: statistics, result rows, the simulator as a process, /proc readings."""

from __future__ import annotations

import contextlib
import functools
import itertools
import math
import os
import platform
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
VENV_BIN = Path(sys.executable).parent
FRAME_PERIOD_NS = 20_000_000
# A simulator that stamps arrivals is the board's stand-in, not product: where the system
# allows it, it runs SCHED_FIFO above the engine's own request (10), so that a stamp never
# waits behind the host it times. A real board has a CPU of its own.
PROBE_PRIORITY = 20


# ---------------------------------------------------------------------- statistics
def percentile(values: Sequence[float], p: float) -> float:
    """The p-th percentile (0-100) with linear interpolation; nan for no values."""
    if not values:
        return math.nan
    ordered = sorted(values)
    k = (len(ordered) - 1) * p / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (k - lo)


def median(values: Sequence[float]) -> float:
    return percentile(values, 50.0)


def spread(values: Sequence[float], unit: str = "ms") -> str:
    """`p50 a / p99 b / max c ms (n)`: how a latency figure is described in notes."""
    if not values:
        return "no samples"
    top = max(values)
    return (
        f"p50 {median(values):.2f} / p99 {percentile(values, 99):.2f} / max {top:.2f} {unit} "
        f"({len(values)})"
    )


def row(
    figure: str,
    value: float,
    unit: str,
    target: str,
    met: bool,
    baseline: str = "",
    baseline_value: float | None = None,
    note: str = "",
    ratio: bool = True,
) -> dict[str, Any]:
    """One result in the shape every bench module returns; `ratio` is value / baseline."""
    out: dict[str, Any] = {
        "figure": figure,
        "value": float(value),
        "unit": unit,
        "target": target,
        "met": bool(met),
        "baseline": baseline,
        "baseline_value": None if baseline_value is None else float(baseline_value),
        "ratio": None,
        "note": note,
    }
    if ratio and baseline_value and math.isfinite(value) and math.isfinite(baseline_value):
        out["ratio"] = value / baseline_value
    return out


def standalone(run: Callable[..., list[dict[str, Any]]]) -> None:
    """`python bench/bench_X.py [--quick]`: run one module and print its rows."""
    for r in run(quick="--quick" in sys.argv):
        print(f"{r['figure']}: {r['value']:.4g} {r['unit']} (target {r['target']}; "
              f"{'met' if r['met'] else 'MISSED'})")  # fmt: skip
        if r["baseline"]:
            ratio = "-" if r["ratio"] is None else f"{r['ratio']:.2f}x"
            print(f"    baseline {r['baseline']}: {r['baseline_value']}, ratio {ratio}")
        print(f"    {r['note']}")


# ---------------------------------------------------------------------- the simulator
@dataclass
class Sim:
    """A running `creature-sim`: its pty path and, once stopped, its timing log."""

    proc: subprocess.Popen[bytes]
    pty: str
    timing_log: Path | None
    timing: list[tuple[int, str]] = field(default_factory=list)  # filled by stop()
    stderr: str = ""

    @property
    def pid(self) -> int:
        return self.proc.pid

    def stop(self) -> None:
        """SIGINT, then read its timing log (it is flushed only when the sim stops)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            _, err = self.proc.communicate(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
        self.stderr += err.decode(errors="replace")
        self.timing = read_timing_log(self.timing_log)

    def power_cycle(self) -> bool:
        """Power-cycle the board behind an open port (SIGUSR1), as after an ESTOP; False
        when this simulator cannot, and the caller must reopen the port instead."""
        if not sim_power_cycles():
            return False
        os.kill(self.pid, signal.SIGUSR1)
        return True


def sim_command() -> list[str]:
    exe = VENV_BIN / "creature-sim"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "creature_tui.sim.cli"]


@functools.cache
def sim_power_cycles() -> bool:
    """Whether `creature-sim` power-cycles its board on SIGUSR1 (newer simulators do; older
    ones clear an ESTOP when the port is reopened)."""
    out = subprocess.run([*sim_command(), "--help"], capture_output=True, text=True, timeout=30)
    return "SIGUSR1" in out.stdout


@contextlib.contextmanager
def spawn_sim(*args: str, timing: bool = True, probe: bool = False) -> Iterator[Sim]:
    """Run `creature-sim ARGS`; yield once it printed its pty path. With `timing`, it stamps
    every host line it receives; with `probe`, it runs at PROBE_PRIORITY where permitted.

    Raises RuntimeError when the simulator does not start.
    """
    with tempfile.TemporaryDirectory(prefix="creature-bench-") as tmp:
        log = Path(tmp) / "timing.log" if timing else None
        cmd = [*sim_command(), *args, *(["--timing-log", str(log)] if log else [])]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        first = _first_line(proc, 15.0)
        if not first.startswith("/dev/"):
            proc.kill()
            err = proc.communicate()[1].decode(errors="replace")
            raise RuntimeError(f"creature-sim printed {first!r}, not a pty path: {err[-500:]}")
        if probe:
            realtime(proc.pid, PROBE_PRIORITY)
        sim = Sim(proc, first, log)
        try:
            yield sim
        finally:
            sim.stop()


def _first_line(proc: subprocess.Popen[bytes], timeout: float) -> str:
    assert proc.stdout is not None
    fd, data = proc.stdout.fileno(), b""
    end = time.monotonic() + timeout
    while b"\n" not in data and time.monotonic() < end:
        if select.select([fd], [], [], 0.1)[0]:
            chunk = os.read(fd, 1)  # byte by byte: nothing past the line is taken
            if not chunk:
                break
            data += chunk
    return data.decode(errors="replace").strip()


def realtime(pid: int, priority: int) -> bool:
    """SCHED_FIFO for every thread of `pid`; False where the system refuses it."""
    ok = True
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            os.sched_setscheduler(int(task.name), os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, ValueError):
            ok = False
    return ok


def read_timing_log(path: Path | None) -> list[tuple[int, str]]:
    """(monotonic_ns, message type) per host line the simulator received, in order."""
    if path is None or not path.exists():
        return []
    out = []
    for text in path.read_text(errors="replace").splitlines():
        ns, _, kind = text.partition("\t")
        if ns.isdigit():
            out.append((int(ns), kind.strip()))
    return out


def frame_figures(log: list[tuple[int, str]], since: int, until: int) -> dict[str, float]:
    """POS arrivals in [since, until] ns: interval error p50/p99/max (ms), frames, missed
    (an interval of 1.5 periods or more hides round(interval / period) - 1 frames)."""
    times = [ns for ns, kind in log if kind == "POS" and since <= ns <= until]
    intervals = [b - a for a, b in itertools.pairwise(times)]
    errors = [abs(i - FRAME_PERIOD_NS) / 1e6 for i in intervals]
    missed = sum(round(i / FRAME_PERIOD_NS) - 1 for i in intervals if i >= 1.5 * FRAME_PERIOD_NS)
    return {
        "frames": float(len(times)),
        "expected": (until - since) / FRAME_PERIOD_NS,  # periods: N of them hold N + 1 frames
        "p50_ms": median(errors),
        "p99_ms": percentile(errors, 99),
        "max_ms": max(errors, default=math.nan),
        "missed": float(missed),
    }


def describe_frames(f: dict[str, float]) -> str:
    return (
        f"p50 {f['p50_ms']:.3f} / p99 {f['p99_ms']:.3f} / max {f['max_ms']:.3f} ms, "
        f"{f['frames']:.0f} frames over {f['expected']:.0f} periods, {f['missed']:.0f} missed"
    )


def arrival_ms(presses: Sequence[int], log: list[tuple[int, str]], kind: str) -> list[float]:
    """For each press (ns), ms until the first `kind` line the board got after it (inf: none)."""
    arrivals = sorted(ns for ns, k in log if k == kind)
    out = []
    for t in presses:
        later = next((a for a in arrivals if a >= t), None)
        out.append(math.inf if later is None else (later - t) / 1e6)
    return out


# ---------------------------------------------------------------------- processes
def _stat_fields(pid: int) -> list[str]:
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def rss_kib(pid: int) -> int:
    """Resident set size of one process in KiB, 0 if it is gone."""
    try:
        for text in Path(f"/proc/{pid}/status").read_text().splitlines():
            if text.startswith("VmRSS:"):
                return int(text.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def children_of(pid: int) -> list[int]:
    """Every descendant of `pid`."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with contextlib.suppress(OSError, IndexError):
                parents.setdefault(int(_stat_fields(int(entry.name))[1]), []).append(
                    int(entry.name)
                )
    out, todo = [], [pid]
    while todo:
        kids = parents.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def cpu_seconds(pid: int) -> float:
    """User + system CPU time a process has used so far; nan if it is gone."""
    try:
        fields = _stat_fields(pid)
    except OSError:
        return math.nan
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def tool(name: str) -> str:
    """A console script of this venv (creature-tui, creature-sim)."""
    exe = VENV_BIN / name
    return str(exe) if exe.exists() else name


def demo_config() -> str:
    from creature_tui.config import demo_creature_path

    return str(demo_creature_path())


def machine() -> dict[str, str]:
    """What the figures were measured on."""
    model = "unknown"
    with contextlib.suppress(OSError):
        for text in Path("/proc/cpuinfo").read_text().splitlines():
            if text.startswith("model name"):
                model = text.split(":", 1)[1].strip()
                break
    return {
        "nproc": str(os.cpu_count()),
        "cpu": model,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "load": " ".join(f"{x:.2f}" for x in os.getloadavg()),
    }


def cpu_pressure_total() -> float:
    """Seconds, since boot, that some runnable task waited for a CPU (Linux PSI)."""
    try:
        text = Path("/proc/pressure/cpu").read_text().split()
        return int(next(f for f in text if f.startswith("total=")).split("=")[1]) / 1e6
    except (OSError, StopIteration, ValueError):
        return math.nan
