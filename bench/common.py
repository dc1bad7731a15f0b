"""Shared benchmark helpers: statistics, the simulator as a subprocess, its timing log, RSS."""

from __future__ import annotations

import contextlib
import itertools
import math
import os
import platform
import re
import select
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
VENV_BIN = Path(sys.executable).parent
FRAME_PERIOD_NS = 20_000_000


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


def row(
    figure: str,
    value: float,
    unit: str,
    target: str,
    met: bool,
    baseline: str = "",
    baseline_value: float | None = None,
    note: str = "",
) -> dict[str, Any]:
    """One result line in the shape every bench module returns; the ratio is value/baseline."""
    ratio = None
    if baseline_value not in (None, 0) and not math.isnan(value):
        assert baseline_value is not None
        ratio = value / baseline_value
    out: dict[str, Any] = {
        "figure": figure,
        "value": float(value),
        "unit": unit,
        "baseline": baseline,
        "baseline_value": baseline_value,
        "ratio": ratio,
        "target": target,
        "met": bool(met),
    }
    if note:
        out["note"] = note
    return out


# ---------------------------------------------------------------------- the simulator
@dataclass
class Sim:
    """A running `creature-sim`: its pty path, its timing log, and what it printed."""

    proc: subprocess.Popen[bytes]
    pty: str
    timing_log: Path | None
    lines: list[str] = field(default_factory=list)  # stdout after the first line
    stderr: str = ""
    timing: list[tuple[int, str]] = field(default_factory=list)  # filled when it stopped

    @property
    def pid(self) -> int:
        return self.proc.pid

    def stop(self) -> None:
        """SIGINT, then collect what it printed and its timing log; kill after 5 s."""
        if self.proc.returncode is not None:
            return
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            out, err = self.proc.communicate(timeout=5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        self.lines += out.decode(errors="replace").splitlines()
        self.stderr += err.decode(errors="replace")
        self.timing = read_timing_log(self.timing_log)  # flushed only when the sim stops

    def summary_numbers(self) -> dict[str, float]:
        """`name=value` or `name: value` pairs from what the simulator printed after its pty."""
        found: dict[str, float] = {}
        for text in [*self.lines, *self.stderr.splitlines()]:
            for key, value in re.findall(r"([A-Za-z_][\w-]*)[=:]\s*(-?\d+(?:\.\d+)?)", text):
                found[key.lower().replace("-", "_")] = float(value)
        return found


def sim_command() -> list[str]:
    exe = VENV_BIN / "creature-sim"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "creature_tui.sim.cli"]


@contextlib.contextmanager
def spawn_sim(*args: str, timing: bool = True, start_timeout: float = 10.0) -> Iterator[Sim]:
    """Run `creature-sim ARGS` and yield once it printed its pty path (or, with `--listen`,
    its socket:// URL) on its first line.

    With `timing`, the simulator logs every host line it receives to a temporary file.
    Raises RuntimeError when the simulator does not start.
    """
    tmp = tempfile.TemporaryDirectory(prefix="creature-bench-")
    log = Path(tmp.name) / "timing.log" if timing else None
    cmd = [*sim_command(), *args]
    if log is not None:
        cmd += ["--timing-log", str(log)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    sim: Sim | None = None
    try:
        first = _first_line(proc, start_timeout)
        path = first.split()[-1] if first.split() else ""
        if not path.startswith(("/dev/", "socket://")):
            proc.kill()
            err = proc.communicate()[1].decode(errors="replace")
            raise RuntimeError(f"creature-sim did not print a pty path: {first!r} {err[-500:]}")
        sim = Sim(proc, path, log)
        yield sim
    finally:
        if sim is not None:
            sim.stop()
        elif proc.poll() is None:
            proc.kill()
            proc.communicate()
        tmp.cleanup()


def _first_line(proc: subprocess.Popen[bytes], timeout: float) -> str:
    assert proc.stdout is not None
    fd = proc.stdout.fileno()
    data = b""
    end = time.monotonic() + timeout
    while b"\n" not in data and time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            chunk = os.read(fd, 1)  # byte by byte: the rest stays in the pipe for stop()
            if not chunk:
                break
            data += chunk
    return data.decode(errors="replace").strip()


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


def frame_intervals(log: list[tuple[int, str]], since_ns: int = 0) -> list[int]:
    """Nanoseconds between consecutive POS lines received after `since_ns`."""
    times = [ns for ns, kind in log if kind == "POS" and ns >= since_ns]
    return [b - a for a, b in itertools.pairwise(times)]


def frame_figures(intervals: Sequence[int], period_ns: int = FRAME_PERIOD_NS) -> dict[str, float]:
    """Interval error p50/p99/max in ms, and frames missed (a gap of 1.5 periods or more)."""
    errors = [abs(i - period_ns) / 1e6 for i in intervals]
    missed = sum(round(i / period_ns) - 1 for i in intervals if i >= 1.5 * period_ns)
    return {
        "frames": float(len(intervals) + 1 if intervals else 0),
        "p50_ms": median(errors),
        "p99_ms": percentile(errors, 99),
        "max_ms": max(errors, default=math.nan),
        "missed": float(missed),
    }


# ---------------------------------------------------------------------- processes
def rss_kib(pid: int) -> int:
    """Resident set size of one process in KiB (VmRSS), 0 if it is gone."""
    try:
        for text in Path(f"/proc/{pid}/status").read_text().splitlines():
            if text.startswith("VmRSS:"):
                return int(text.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def children_of(pid: int) -> list[int]:
    """Every descendant of `pid` (from /proc/*/stat)."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        parents.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        kids = parents.get(todo.pop(), [])
        out += kids
        todo += kids
    return out


def tree_rss_kib(pid: int) -> int:
    """RSS of a process and all its descendants (the console and its engine child)."""
    return rss_kib(pid) + sum(rss_kib(c) for c in children_of(pid))


def cpu_seconds(pid: int) -> float:
    """User + system CPU time a process has used so far."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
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
        "cpu_pressure": _cpu_pressure(),
    }


def _cpu_pressure() -> str:
    """Linux PSI: the share of time runnable tasks waited for a CPU (the machine is shared)."""
    try:
        some = dict(f.split("=") for f in Path("/proc/pressure/cpu").read_text().split()[1:4])
    except (OSError, ValueError):
        return "unknown"
    return f"{float(some['avg10']):.0f} % (10 s), {float(some['avg60']):.0f} % (60 s)"


def cpu_pressure_total() -> float:
    """Seconds, since boot, that some runnable task waited for a CPU (PSI `some total`)."""
    try:
        text = Path("/proc/pressure/cpu").read_text().split()
        return int(next(f for f in text if f.startswith("total=")).split("=")[1]) / 1e6
    except (OSError, StopIteration, ValueError):
        return math.nan


def steal_seconds() -> float:
    """CPU time the hypervisor gave others while this VM wanted it (no policy here helps)."""
    try:
        return int(Path("/proc/stat").read_text().split(maxsplit=9)[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return math.nan


# Who gets which priority where frames are timed at the board: the engine (product) what it
# asks for itself (session/realtime.py); a simulator that only stamps arrivals (a probe,
# apparatus) PROBE_PRIORITY, above the engine, so it never stamps late behind what it
# times; the console, a flood, the sleep-loop baseline and the bench's threads stay normal.
PROBE_PRIORITY = 20
# A simulator that floods and stamps from one interpreter is load and probe at once: above
# the engine, or at its priority, its flood starves the engine now and then (bench_console
# tried both: 72 of 115 frames missed; 250-400 ms stalls in 1 quick run of 4), and at normal
# priority its stamps wait behind the host it times. Just under the engine it can never
# delay the engine, and the console and the session wait for it, not it for them.
FLOOD_PRIORITY = 5


def realtime(pid: int, priority: int = 10) -> bool:
    """SCHED_FIFO for every thread of `pid` (and its later threads); False if refused."""
    ok = True
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            os.sched_setscheduler(int(task.name), os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, ValueError):
            ok = False
    return ok
