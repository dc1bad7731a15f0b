"""Best-effort scheduling priority for the link engine: SCHED_FIFO, else a negative nice, else none.

The engine spends its life blocked in select() and wakes for a frame deadline or an input;
what makes a frame late on a busy machine is waiting for a CPU after waking. A real-time
policy removes that wait. We ask for it where the OS lets this user have it (root,
CAP_SYS_NICE, or an RLIMIT_RTPRIO such as an `audio` or `realtime` group grants), and
otherwise for a negative nice, and otherwise run as we are. Nothing here ever raises.

On Linux, sched_setscheduler(0, ...) and setpriority(PRIO_PROCESS, 0, ...) change the
calling thread only, so the engine's thread can have it inside a session process without
lifting the session's other threads. Elsewhere setpriority changes the whole process, so
a thread engine does not try it there.

Below, the other side of the same wait: long scheduler slices for bulk work (the session's
decoding, the console's rendering), so that what wakes beside it (the kernel's tty
workers) gets a CPU first.
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass

# Modest: above every normal task, below the kernel's own real-time threads (priority 50),
# audio servers (PipeWire 88, JACK 70+) and anything a user has tuned by hand.
FIFO_PRIORITY = 10
NICE = -5
REALTIME_KIND = "realtime"  # the kind of the Notice that says what the engine got
_PER_THREAD = sys.platform.startswith("linux")  # nice and policy are per thread there


@dataclass(frozen=True, slots=True)
class Priority:
    """What the engine's thread got: `policy` "fifo", "nice" or "normal", and why."""

    policy: str
    value: int = 0  # the FIFO priority, or the nice value
    why: str = ""  # for "nice" and "normal": what refused the better one

    @property
    def text(self) -> str:
        """One line for the user."""
        if self.policy == "fifo":
            return f"link engine: real-time scheduling (SCHED_FIFO, priority {self.value})"
        if self.policy == "nice":
            return f"link engine: nice {self.value} ({self.why})"
        return f"link engine: normal scheduling ({self.why}); frames may be late on a busy machine"


@dataclass(frozen=True, slots=True)
class SchedCalls:
    """The OS calls the policy needs; tests pass fakes where the real call cannot be steered.

    `set_fifo(priority)` and `set_nice(value)` raise OSError when refused; the limits are
    the soft RLIMIT_* values (math.inf for unlimited, None where unknown).
    """

    set_fifo: Callable[[int], None] | None
    set_nice: Callable[[int], None] | None
    get_nice: Callable[[], int]
    rtprio_limit: Callable[[], float | None]
    rttime_limit: Callable[[], float | None]
    nice_limit: Callable[[], float | None]


def _rlimit(name: str) -> Callable[[], float | None]:
    def soft() -> float | None:
        try:
            import resource

            value = resource.getrlimit(getattr(resource, name))[0]
            return math.inf if value == resource.RLIM_INFINITY else float(value)
        except (ImportError, AttributeError, OSError, ValueError):
            return None

    return soft


def system_calls(thread_only: bool) -> SchedCalls:
    """The real calls for the calling thread (`thread_only`: never renice a whole process)."""
    return SchedCalls(
        _set_fifo if hasattr(os, "sched_setscheduler") and hasattr(os, "SCHED_FIFO") else None,
        _set_nice if hasattr(os, "setpriority") and (_PER_THREAD or not thread_only) else None,
        _get_nice,
        _rlimit("RLIMIT_RTPRIO"),
        _rlimit("RLIMIT_RTTIME"),
        _rlimit("RLIMIT_NICE"),
    )


def _set_fifo(priority: int) -> None:
    # Reset on fork: threads and processes the engine starts (port openers) stay normal.
    policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
    os.sched_setscheduler(0, policy, os.sched_param(priority))


def _set_nice(value: int) -> None:
    os.setpriority(os.PRIO_PROCESS, 0, value)


def _get_nice() -> int:
    return os.getpriority(os.PRIO_PROCESS, 0) if hasattr(os, "getpriority") else 0


def raise_priority(enabled: bool, thread_only: bool, calls: SchedCalls | None = None) -> Priority:
    """For the calling thread: SCHED_FIFO at FIFO_PRIORITY (or the lower priority
    RLIMIT_RTPRIO allows), else nice NICE (or what RLIMIT_NICE allows), else nothing.

    `thread_only`: the engine is one thread of a bigger process (never renice all of it).
    `calls`: the OS calls, for tests; the system's by default. Never raises.
    """
    if not enabled:
        return Priority("normal", 0, "real-time scheduling turned off")
    try:
        calls = calls or system_calls(thread_only)
        got = _fifo(calls)
        return got if isinstance(got, Priority) else _nice(calls, got)
    except Exception as err:  # a policy helper must never stop the engine
        return Priority("normal", 0, f"could not change scheduling: {err}")


def _fifo(calls: SchedCalls) -> Priority | str:
    """SCHED_FIFO, or why not."""
    if calls.set_fifo is None:
        return "no real-time scheduling on this system"
    rttime = calls.rttime_limit()
    if rttime is not None and rttime != math.inf:
        # A CPU-time cap on real-time work ends the process with SIGXCPU when it is hit;
        # under a line flood the engine may not block for a while. Not worth the risk.
        return "real-time scheduling not used: RLIMIT_RTTIME is set"
    for priority in _fifo_candidates(calls.rtprio_limit()):
        try:
            calls.set_fifo(priority)
        except (OSError, ValueError):
            continue
        return Priority("fifo", priority)
    return "real-time scheduling not permitted"


def _fifo_candidates(limit: float | None) -> list[int]:
    """Our priority first (a privileged user's limit is moot), then the limit's if lower."""
    out = [FIFO_PRIORITY]
    if limit is not None and 1 <= limit < FIFO_PRIORITY:
        out.append(int(limit))
    return out


def _nice(calls: SchedCalls, why: str) -> Priority:
    """A negative nice, or nothing; `why` says what refused SCHED_FIFO."""
    if calls.set_nice is None:
        return Priority("normal", 0, f"{why}; no per-thread nice here")
    current = calls.get_nice()
    if current <= NICE:
        return Priority("nice", current, why)  # already as good as we would ask for
    limit = calls.nice_limit()
    # RLIMIT_NICE n lets an unprivileged user go down to nice 20 - n.
    floor = int(20 - limit) if limit is not None and limit != math.inf else NICE
    for value in dict.fromkeys((NICE, max(NICE, floor))):
        if value >= current:
            continue
        try:
            calls.set_nice(value)
        except (OSError, ValueError):
            continue
        return Priority("nice", value, why)
    return Priority("normal", 0, f"{why}, nor a lower nice")


# ---------------------------------------------------------------------- EEVDF slices
# Linux's fair scheduler (EEVDF, 6.6+) lets a running task keep its CPU against one that
# wakes until the running one has used its slice (RUN_TO_PARITY), and often notices only
# at the next tick (4 ms at HZ=250). Since 6.12 a task may ask for its own slice, and one
# that wakes with a shorter slice than the running task's takes the CPU at once
# (PREEMPT_SHORT). The kernel workers that move a tty's bytes keep the default slice; so
# while the session's dispatch thread (decoding a flood) and the console's UI loop
# (rendering it) ask for a long one, such a worker no longer waits behind them, and
# neither do the frames it carries to the board. The engine asks for the default back
# (runner._serve), and Textual's input thread (the space bar's ESTOP) keeps it: they are
# latency work. BENCHMARKS.md has the figures.
BULK_SLICE_NS = 10_000_000
_SCHED_OTHER = 0
# sched_getattr / sched_setattr by machine: Python's os module has neither.
_SYSCALLS = {"x86_64": (315, 314), "aarch64": (275, 274), "riscv64": (275, 274),
             "armv7l": (381, 380), "armv6l": (381, 380), "i686": (352, 351)}  # fmt: skip


def set_slice(ns: int, tid: int = 0) -> bool:
    """Ask for an EEVDF slice of `ns` for thread `tid` (0: the calling thread); 0 is the
    default slice again. Only a normal (SCHED_OTHER) thread is changed, its nice kept.
    True if the kernel took the call (before 6.12 it takes it and has no slice to change);
    False where there is no such call or the thread is not a normal one. Never raises."""
    calls = _SYSCALLS.get(os.uname().machine) if sys.platform.startswith("linux") else None
    if calls is None:
        return False
    try:
        import ctypes

        class Attr(ctypes.Structure):  # struct sched_attr, the size of its first version
            _fields_ = [("size", ctypes.c_uint32), ("policy", ctypes.c_uint32),
                        ("flags", ctypes.c_uint64), ("nice", ctypes.c_int32),
                        ("priority", ctypes.c_uint32), ("runtime", ctypes.c_uint64),
                        ("deadline", ctypes.c_uint64), ("period", ctypes.c_uint64)]  # fmt: skip

        libc = ctypes.CDLL(None, use_errno=True)
        attr = Attr()
        if libc.syscall(calls[0], tid, ctypes.byref(attr), ctypes.sizeof(attr), 0) != 0:
            return False
        if attr.policy != _SCHED_OTHER:
            return False  # a real-time thread has no slice to change
        # Only SCHED_FLAG_RESET_ON_FORK carries over: the others need fields we leave out.
        attr.size, attr.flags, attr.runtime = ctypes.sizeof(attr), attr.flags & 1, ns
        return bool(libc.syscall(calls[1], tid, ctypes.byref(attr), 0) == 0)
    except Exception:  # a scheduling hint must never stop the console
        return False


def slice_of(tid: int = 0) -> int | None:
    """Thread `tid`'s slice in ns as the kernel reports it, or None where it does not."""
    path = f"/proc/self/task/{tid or threading.get_native_id()}/sched"
    try:
        with open(path) as f:
            for line in f:
                if line.startswith("se.slice"):
                    return int(line.split(":")[1])
    except (OSError, ValueError):
        return None
    return None
