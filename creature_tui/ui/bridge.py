"""The one listener between a session and the console: sorts events into bounded queues."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

from creature_tui.protocol import Log, LogLevel
from creature_tui.session.events import (
    ArmedChanged,
    BadLineReceived,
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    Notice,
    SafetyAlert,
    SessionError,
    StaleChanged,
    all_but,
)

LETTERS = "".join(level.letter for level in LogLevel)  # "VDIWEF", by level

LOG_BACKLOG = 20_000  # log lines held between two drains; a flood drops the oldest
_new = tuple.__new__


class LogLine(NamedTuple):
    """One line for the log pane: its level (V..F as 0..5), where it came from, its text.

    A named tuple, not a frozen dataclass: as immutable, and built in a fifth of the time
    (one per LOG line of a flood).
    """

    level: int
    source: str  # module letter, or "host" for the console's own events
    t: float
    text: str

    @property
    def letter(self) -> str:
        return LETTERS[self.level]

    def render(self) -> str:
        return render(self)


Row = tuple[int, str, float, str]  # a LogLine's fields as a plain tuple (the log pane keeps these)


def render(line: Row) -> str:
    """A LogLine, or its fields as a plain tuple, as the log pane shows it."""
    level, source, t, text = line
    return f"{t:.3f} {source:<4} [{LETTERS[level]}] {text}"  # no leading blanks: they waste room


def _relative(line: LogLine, t0: float) -> LogLine:
    return LogLine(line.level, line.source, line.t - t0, line.text)


@dataclass(slots=True)
class Drained:
    """What arrived since the last drain."""

    logs: list[LogLine] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    dropped: int = 0
    telemetry: bool = False  # some sensor or stats message arrived


class Bridge:
    """A session listener that only appends and returns (it runs on the dispatch thread).

    The console drains it on a timer, in batches; raw line events are not kept (the
    telemetry store counts them), logs go to a bounded queue, and the few control events
    (link state, ESTOP, arming, notices, alerts) to a queue of their own so that a log
    flood can never push them out.
    """

    accepts: frozenset[type] = all_but(LineIO)  # lines are counted by the telemetry store

    def __init__(self, backlog: int = LOG_BACKLOG, t0: float = 0.0) -> None:
        self.t0 = t0  # log times are shown in seconds since this (monotonic) moment
        self._lock = threading.Lock()
        self._logs: deque[LogLine] = deque(maxlen=backlog)
        self._events: deque[Event] = deque(maxlen=10_000)
        self._appended = 0
        self._telemetry = False
        # Called on the dispatch thread after a link state change is queued, so the
        # console can redraw the connection at once instead of on its next tick.
        self.on_link: Callable[[], None] | None = None

    def on_event(self, event: Event) -> None:
        if type(event) is MessageReceived:  # most of a flood: the short way
            msg = event.message
            if isinstance(msg, Log):
                # tuple.__new__: LogLine's own __new__ is a Python function, twice as slow
                log = _new(LogLine, (int(msg.level), event.module, event.t - self.t0, msg.message))
                with self._lock:
                    self._logs.append(log)
                    self._appended += 1
            else:
                with self._lock:
                    self._telemetry = True
            return
        if isinstance(event, LineIO):
            return
        line = _log_line(event)
        with self._lock:
            if isinstance(event, MessageReceived) and line is None:
                self._telemetry = True
                return
            if line is not None:
                self._logs.append(_relative(line, self.t0))
                self._appended += 1
            if not isinstance(event, MessageReceived | BadLineReceived):
                self._events.append(event)
        if isinstance(event, LinkStateChanged) and self.on_link is not None:
            self.on_link()

    def drain(self) -> Drained:
        """Everything queued since the last call; `dropped` counts log lines lost to a flood."""
        with self._lock:
            logs = list(self._logs)
            events = list(self._events)
            dropped = self._appended - len(logs)
            self._logs.clear()
            self._events.clear()
            self._appended = 0
            telemetry, self._telemetry = self._telemetry, False
        return Drained(logs, events, dropped, telemetry)


def _log_line(event: Event) -> LogLine | None:
    """The log-pane line an event shows as, if any."""
    if isinstance(event, MessageReceived):
        msg = event.message
        if isinstance(msg, Log):
            # Arrival time, not board time, so board and console lines share one clock.
            return LogLine(int(msg.level), event.module, event.t, msg.message)
        return None
    if isinstance(event, BadLineReceived):
        raw = event.bad.raw.decode("utf-8", "replace")
        text = f"bad line ({event.bad.reason.value}): {raw!r}"
        return LogLine(int(LogLevel.WARNING), event.module, event.t, text)
    if isinstance(event, Notice):
        return LogLine(int(event.level), "host", event.t, _prefixed(event.module, event.text))
    if isinstance(event, SessionError):
        return LogLine(int(LogLevel.ERROR), "host", event.t, _prefixed(event.module, event.text))
    return _host_line(event)


def _prefixed(module: str | None, text: str) -> str:
    return text if module is None or text.startswith("module") else f"{module}: {text}"


def _host_line(event: Event) -> LogLine | None:
    # The console's own record of what happened, so the log pane tells the whole story.
    info, warn = int(LogLevel.INFO), int(LogLevel.WARNING)
    if isinstance(event, LinkStateChanged):
        text = f"module {event.module}: {event.state.value}"
        return LogLine(info, "host", event.t, text + (f" ({event.detail})" if event.detail else ""))
    if isinstance(event, ArmedChanged):
        word = "ARMED" if event.armed else "disarmed"
        return LogLine(
            info, "host", event.t, f"{word}" + (f": {event.reason}" if event.reason else "")
        )
    if isinstance(event, EstopSent):
        where = ", ".join(event.modules) or "no open module"
        return LogLine(
            int(LogLevel.FATAL), "host", event.t, f"ESTOP sent to {where}: {event.reason}"
        )
    if isinstance(event, ModuleLost):
        text = f"module {event.module}: " + (
            f"lost (silent for {event.silent_for:.1f} s)" if event.lost else "answering again"
        )
        return LogLine(warn if event.lost else info, "host", event.t, text)
    if isinstance(event, SafetyAlert):
        level = {"warning": warn, "limit": int(LogLevel.ERROR)}.get(event.severity, info)
        return LogLine(level, "host", event.t, event.text)
    if isinstance(event, StaleChanged):
        word = f"stale ({event.age:.1f} s old)" if event.stale else "fresh again"
        return LogLine(
            warn if event.stale else info, "host", event.t, f"{event.module}: {event.kind} {word}"
        )
    return None
