"""The engine's wait for a frame's deadline: a selector's rounding never makes a frame late."""

from __future__ import annotations

import math
import multiprocessing
import queue
from typing import Any

import pytest

from creature_tui.session import EngineOptions
from creature_tui.session import engine as engine_module


def _epoll_wait(timeout: float) -> float:
    """How long a selector really waits for `timeout`, as CPython rounds it on Linux.

    `selectors.EpollSelector` rounds up to whole milliseconds and multiplies back by 1e-3;
    `epoll.poll` turns that float into nanoseconds and then milliseconds, rounding up both
    times, so 0.009 s becomes 10 ms.
    """
    if timeout <= 0:
        return 0.0
    seconds = math.ceil(timeout * 1e3) * 1e-3
    return math.ceil(math.ceil(seconds * 1e9) / 1e6) / 1e3


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0
        self.overshoot = 0.0

    def monotonic(self) -> float:
        return self.now

    def select(
        self, r: list[Any], w: list[Any], x: list[Any], timeout: float
    ) -> tuple[list[Any], ...]:
        """select() counts microseconds: the wait ends on its time (nothing to read)."""
        self.now += math.ceil(timeout * 1e6) / 1e6
        return [], [], []


class _Selector:
    """Nothing ever becomes readable: each select waits as long as epoll would."""

    def __init__(self, clock: _Clock, deadline: list[float]) -> None:
        self.clock, self.deadline = clock, deadline

    def select(self, timeout: float | None = None) -> list[Any]:
        assert timeout is not None
        self.clock.now += _epoll_wait(timeout)
        self.clock.overshoot = max(self.clock.overshoot, self.clock.now - self.deadline[0])
        return []


def test_the_model_rounds_as_cpython_does_for_the_awkward_milliseconds() -> None:
    # Measured on this machine: 5.3 ms waits 6 ms, but 8.3 waits 10 and 17.1 waits 19.
    assert _epoll_wait(0.0053) == pytest.approx(0.006)
    assert _epoll_wait(0.0083) == pytest.approx(0.010)  # 9 * 1e-3 is a hair above 0.009
    assert _epoll_wait(0.0171) == pytest.approx(0.019)


def test_no_wait_for_a_deadline_ends_after_it(monkeypatch: pytest.MonkeyPatch) -> None:
    clock = _Clock()
    monkeypatch.setattr(engine_module.time, "monotonic", clock.monotonic)
    monkeypatch.setattr(engine_module.select, "select", clock.select)
    commands, _ = multiprocessing.Pipe(duplex=False)
    estop, _ = multiprocessing.Pipe(duplex=False)
    engine = engine_module.Engine([], EngineOptions(), commands, estop, queue.SimpleQueue())
    deadline = [0.0]
    real_selector, engine.selector = engine.selector, _Selector(clock, deadline)  # type: ignore[assignment]
    try:
        for tenth in range(1, 250):  # every 0.1 ms from 0.1 to 24.9 ms ahead
            deadline[0] = clock.now + tenth * 1e-4
            engine._wait(deadline[0])
            assert clock.now == pytest.approx(deadline[0], abs=2e-6)
        assert clock.overshoot <= 1e-9
    finally:
        real_selector.close()
        engine.opener.close()


def test_an_estop_in_the_last_stretch_ends_the_wait_at_once(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    clock = _Clock()
    monkeypatch.setattr(engine_module.time, "monotonic", clock.monotonic)
    commands, _ = multiprocessing.Pipe(duplex=False)
    estop, estop_in = multiprocessing.Pipe(duplex=False)
    engine = engine_module.Engine([], EngineOptions(), commands, estop, queue.SimpleQueue())
    deadline = [clock.now + 0.0193]
    real_selector, engine.selector = engine.selector, _Selector(clock, deadline)  # type: ignore[assignment]
    try:
        estop_in.send("space")  # waiting, as if it came while the selector slept
        assert engine._wait(deadline[0]) == ["estop"]
        assert clock.now < deadline[0]  # not held until the frame
    finally:
        real_selector.close()
        engine.opener.close()
