"""The engine's scheduling priority: the policy's fallbacks, per-thread effect, and its notice."""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import wait_until

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.session import EngineOptions, Event, Level, Notice, Session, SessionOptions
from creature_tui.session.realtime import (
    BULK_SLICE_NS,
    FIFO_PRIORITY,
    NICE,
    REALTIME_KIND,
    Priority,
    SchedCalls,
    raise_priority,
    set_slice,
    slice_of,
    system_calls,
)
from creature_tui.sim import PtyBoardServer, SimOptions

BIN = Path(sys.executable).parent
ROOT = Path(__file__).parent.parent


class FakeOS:
    """The scheduling calls of a system we describe: what it allows, what it has been asked."""

    def __init__(
        self,
        fifo_up_to: int = 0,
        nice_down_to: int = 0,
        nice: int = 0,
        rtprio: float | None = 0.0,
        rttime: float | None = math.inf,
        nice_limit: float | None = 0.0,
    ) -> None:
        self.fifo_up_to, self.nice_down_to, self.nice = fifo_up_to, nice_down_to, nice
        self.rtprio, self.rttime, self.nice_lim = rtprio, rttime, nice_limit
        self.asked: list[tuple[str, int]] = []

    def set_fifo(self, priority: int) -> None:
        self.asked.append(("fifo", priority))
        if priority > self.fifo_up_to:
            raise PermissionError(1, "Operation not permitted")

    def set_nice(self, value: int) -> None:
        self.asked.append(("nice", value))
        if value < self.nice_down_to:
            raise PermissionError(13, "Permission denied")
        self.nice = value

    def calls(self, fifo: bool = True, nice: bool = True) -> SchedCalls:
        return SchedCalls(
            self.set_fifo if fifo else None,
            self.set_nice if nice else None,
            lambda: self.nice,
            lambda: self.rtprio,
            lambda: self.rttime,
            lambda: self.nice_lim,
        )


def test_fifo_at_our_priority_where_it_is_allowed() -> None:
    fake = FakeOS(fifo_up_to=99)
    got = raise_priority(True, True, fake.calls())
    assert got == Priority("fifo", FIFO_PRIORITY)
    assert fake.asked == [("fifo", FIFO_PRIORITY)]
    assert "SCHED_FIFO" in got.text and str(FIFO_PRIORITY) in got.text


def test_a_lower_rtprio_limit_is_what_we_ask_for_next() -> None:
    fake = FakeOS(fifo_up_to=5, rtprio=5)  # e.g. `@realtime - rtprio 5` in limits.conf
    assert raise_priority(True, True, fake.calls()) == Priority("fifo", 5)
    assert fake.asked == [("fifo", FIFO_PRIORITY), ("fifo", 5)]


def test_no_fifo_falls_back_to_a_negative_nice() -> None:
    fake = FakeOS(nice_down_to=-20)
    got = raise_priority(True, True, fake.calls())
    assert got == Priority("nice", NICE, "real-time scheduling not permitted")
    assert fake.asked == [("fifo", FIFO_PRIORITY), ("nice", NICE)]
    assert got.text == f"link engine: nice {NICE} (real-time scheduling not permitted)"


def test_an_rttime_cap_means_no_fifo_at_all() -> None:
    # SIGXCPU would end the engine if a flood kept it from blocking for that long.
    fake = FakeOS(fifo_up_to=99, nice_down_to=-20, rttime=200_000)
    got = raise_priority(True, True, fake.calls())
    assert got.policy == "nice" and "RLIMIT_RTTIME" in got.why
    assert fake.asked == [("nice", NICE)]


def test_rlimit_nice_allows_a_smaller_step() -> None:
    fake = FakeOS(nice_down_to=-2, nice_limit=22)  # RLIMIT_NICE 22: down to nice -2
    assert raise_priority(True, True, fake.calls()) == Priority(
        "nice", -2, "real-time scheduling not permitted"
    )
    assert fake.asked == [("fifo", FIFO_PRIORITY), ("nice", NICE), ("nice", -2)]


def test_nothing_permitted_is_normal_scheduling_and_says_so() -> None:
    fake = FakeOS()
    got = raise_priority(True, True, fake.calls())
    assert got.policy == "normal" and fake.nice == 0
    assert "not permitted" in got.text and "frames may be late" in got.text


def test_an_already_lower_nice_is_kept() -> None:
    fake = FakeOS(nice=-10)
    assert raise_priority(True, True, fake.calls()) == Priority(
        "nice", -10, "real-time scheduling not permitted"
    )
    assert ("nice", NICE) not in fake.asked  # never raised back up


def test_turned_off_asks_for_nothing() -> None:
    fake = FakeOS(fifo_up_to=99, nice_down_to=-20)
    got = raise_priority(False, True, fake.calls())
    assert got.policy == "normal" and "turned off" in got.text
    assert fake.asked == []


def test_a_system_without_the_calls_runs_as_it_is() -> None:
    fake = FakeOS(fifo_up_to=99, nice_down_to=-20)
    got = raise_priority(True, True, fake.calls(fifo=False, nice=False))
    assert got.policy == "normal" and fake.asked == []


def test_an_unexpected_failure_never_reaches_the_engine() -> None:
    def broken() -> float | None:
        raise RuntimeError("no /proc")

    calls = FakeOS().calls()
    calls = SchedCalls(calls.set_fifo, calls.set_nice, calls.get_nice, broken, broken, broken)
    got = raise_priority(True, True, calls)
    assert got.policy == "normal" and "no /proc" in got.text


# ---------------------------------------------------------------- the real calls
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread policy is Linux's")
def test_the_real_call_changes_the_calling_thread_only() -> None:
    """Whatever this machine allows, it lands on that thread, not on its process."""
    main_policy, main_nice = os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)
    seen: dict[str, Any] = {}

    def engine_thread() -> None:
        seen["got"] = raise_priority(True, True, system_calls(thread_only=True))
        seen["policy"] = os.sched_getscheduler(0) & ~getattr(os, "SCHED_RESET_ON_FORK", 0)
        seen["nice"] = os.getpriority(os.PRIO_PROCESS, 0)
        child = threading.Thread(target=lambda: seen.update(child=os.sched_getscheduler(0)))
        child.start()  # what the engine starts (port openers) is not real-time
        child.join()

    thread = threading.Thread(target=engine_thread)
    thread.start()
    thread.join(5.0)
    got: Priority = seen["got"]
    if got.policy == "fifo":
        assert seen["policy"] == os.SCHED_FIFO and seen["child"] == os.SCHED_OTHER
    elif got.policy == "nice":
        assert seen["nice"] == got.value
    assert (os.sched_getscheduler(0), os.getpriority(os.PRIO_PROCESS, 0)) == (
        main_policy,
        main_nice,
    )


# ---------------------------------------------------------------- the notice, end to end
class Notices:
    """Keeps the realtime notices a session emits."""

    def __init__(self) -> None:
        self.items: list[Notice] = []

    def on_event(self, event: Event) -> None:
        if isinstance(event, Notice) and event.kind == REALTIME_KIND:
            self.items.append(event)


@pytest.fixture
def board() -> Iterator[PtyBoardServer]:
    server = PtyBoardServer(SimOptions(init_period=0.2)).start()
    try:
        yield server
    finally:
        server.stop()


@pytest.mark.parametrize(("mode", "realtime"), [("thread", True), ("process", False)])
def test_the_session_says_once_what_the_engine_got(
    mode: str, realtime: bool, board: PtyBoardServer, no_leaks: None
) -> None:
    options = SessionOptions(engine=EngineOptions(realtime=realtime), mode=mode)  # type: ignore[arg-type]
    session = Session(load_creature(demo_creature_path()), {"A": board.path}, options)
    notices = Notices()
    session.subscribe(notices)
    session.start()
    try:
        wait_until(lambda: notices.items)
        wait_until(lambda: board.board.state.value == "ready")  # the engine runs on
    finally:
        session.stop()
    [notice] = notices.items
    assert notice.module is None and notice.level is Level.INFO
    assert notice.text.startswith("link engine: ")
    if not realtime:
        assert "turned off" in notice.text


def _headless(*flags: str) -> list[dict[str, Any]]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    args = [str(BIN / "creature-tui"), "--headless", "--demo", "--duration", "1", *flags]
    done = subprocess.run(args, capture_output=True, env=env, cwd=ROOT, timeout=30, check=False)
    assert (done.returncode, done.stderr) == (0, b"")
    return [json.loads(line) for line in done.stdout.splitlines() if line.strip()]


@pytest.mark.parametrize("flags", [(), ("--no-realtime",)])
def test_headless_prints_the_notice_and_obeys_no_realtime(flags: tuple[str, ...]) -> None:
    events = _headless(*flags)
    [notice] = [e for e in events if e["event"] == "notice" and e["kind"] == REALTIME_KIND]
    assert notice["module"] is None and notice["level"] == "INFO"
    off = "real-time scheduling turned off" in notice["text"]
    assert off == bool(flags)


# ---------------------------------------------------------------- EEVDF slices
SLICES = slice_of() is not None and set_slice(0)  # Linux 6.12+ reports and takes them
needs_slices = pytest.mark.skipif(not SLICES, reason="this kernel has no per-task slices")


def _slice_in_thread(before: Callable[[], object] = lambda: None) -> int | None:
    got: list[int | None] = []

    def body() -> None:
        before()
        got.append(slice_of())

    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    return got[0]


@needs_slices
def test_a_slice_is_per_thread_inherited_by_new_threads_and_0_puts_the_default_back() -> None:
    default = slice_of()
    other = threading.Thread(target=threading.Event().wait, args=(0.5,))
    other.start()
    try:
        assert set_slice(BULK_SLICE_NS)
        assert slice_of() == BULK_SLICE_NS
        assert slice_of(other.native_id or 0) == default  # another thread: untouched
        assert _slice_in_thread() == BULK_SLICE_NS  # a thread started now inherits it
        assert _slice_in_thread(lambda: set_slice(0)) == default
        assert slice_of() == BULK_SLICE_NS  # that thread's own change stayed its own
    finally:
        assert set_slice(0)
        other.join()
    assert slice_of() == default


@needs_slices
def test_a_slice_keeps_the_threads_nice() -> None:
    def niced() -> None:
        os.setpriority(os.PRIO_PROCESS, 0, 7)  # this thread only (Linux)
        set_slice(BULK_SLICE_NS)
        seen.extend([slice_of(), os.getpriority(os.PRIO_PROCESS, 0)])

    seen: list[int | None] = []
    thread = threading.Thread(target=niced)
    thread.start()
    thread.join()
    assert seen == [BULK_SLICE_NS, 7]


@needs_slices
def test_a_real_time_thread_is_left_alone() -> None:
    def fifo_then_slice() -> None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        except PermissionError:
            pytest.skip("real-time scheduling is not permitted here")
        result.append(set_slice(BULK_SLICE_NS))

    result: list[bool] = []
    thread = threading.Thread(target=fifo_then_slice)
    thread.start()
    thread.join()
    assert result == [False]


@needs_slices
@pytest.mark.parametrize("mode", ["thread", "process"])
def test_the_dispatch_thread_asks_for_a_long_slice_and_the_engine_for_the_default(
    mode: str, board: PtyBoardServer, no_leaks: None
) -> None:
    # Decoding is bulk work; the engine is latency work, and asks for the default back
    # whatever the thread that started it had (here: a long slice), with or without
    # SCHED_FIFO after it.
    default = slice_of()
    options = SessionOptions(engine=EngineOptions(realtime=False), mode=mode)  # type: ignore[arg-type]
    session = Session(load_creature(demo_creature_path()), {"A": board.path}, options)
    notices = Notices()
    session.subscribe(notices)
    assert set_slice(BULK_SLICE_NS)  # inherited by the threads and processes started now
    try:
        session.start()
        wait_until(lambda: notices.items)  # the engine has run _serve's first lines
        threads = {t.name: t.native_id for t in threading.enumerate()}
        assert slice_of(threads["creature-session"] or 0) == BULK_SLICE_NS
        if mode == "thread":
            assert slice_of(threads["creature-engine"] or 0) == default
        else:
            [engine] = [p for p in multiprocessing.active_children() if p.name == "creature-engine"]
            assert engine.pid is not None and _proc_slice(engine.pid) == default
    finally:
        session.stop()
        set_slice(0)
    assert slice_of() == default


def _proc_slice(pid: int) -> int | None:
    with open(f"/proc/{pid}/sched") as f:
        for line in f:
            if line.startswith("se.slice"):
                return int(line.split(":")[1])
    return None
