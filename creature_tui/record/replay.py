"""Replay: a recording played back as a source of the same session events, with pause and seek."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from creature_tui.record.commanded import Commanded
from creature_tui.record.format import EventRow, LineRow, Row
from creature_tui.record.reader import RowError, creature_of, duration, iter_rows, read_header
from creature_tui.record.timeline import Clock, Timeline
from creature_tui.session.dispatch import Dispatcher
from creature_tui.session.events import (
    ArmedChanged,
    Direction,
    Level,
    LineIO,
    Notice,
    SessionError,
)
from creature_tui.session.ingest import Ingest
from creature_tui.session.plan import ModulePlan
from creature_tui.session.telemetry import TelemetryStore

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

Numbered = tuple[int, Row | RowError]
_EARLY = 0.002  # rows due this close are played now: a cond wait per row would not keep up


class ReplayTelemetryStore(TelemetryStore):
    """A real TelemetryStore that a backward seek can empty in place (consumers keep it)."""

    def reset(self) -> None:
        # TelemetryStore has no public clear(); its lock and dict are the whole state.
        with self._lock:
            self._modules.clear()


class ReplaySession(Dispatcher):
    """Plays a recording to its listeners as the live Session did: a source of events (its
    rows read by `iter_rows`, timed apart by a Timeline), not a session. It has no intents
    (nothing to arm, no port, no motor) and never opens a port.

    `speed` 1.0 is real time, N is N times faster, 0 as fast as possible. Events carry
    the recorded times (the recording's t0 + row time), so plots match the live ones.
    Raises RecordingError when the file is not a readable recording.
    """

    def __init__(
        self,
        path: Path | str,
        speed: float = 1.0,
        *,
        creature: Creature | None = None,
        clock: Clock = time.monotonic,
        on_finished: Callable[[], None] | None = None,
    ) -> None:
        self.path = Path(path)
        self.header = read_header(self.path)
        # Without --config, the creature the recording's header describes (its motors).
        self.creature = creature if creature is not None else creature_of(self.header, self.path)
        self.creature_name = self.header.creature or (creature.name if creature else None)
        self.commanded = Commanded()  # what the host sent, as far as playback has reached
        self.ports = dict(self.header.ports)
        # Ports as they were live (what the console shows per module); no plan is ever opened.
        self.plans = [ModulePlan(m, port) for m, port in sorted(self.ports.items())]
        self.telemetry = ReplayTelemetryStore()
        Dispatcher.__init__(self, self.telemetry)  # the store hears every event first
        self.on_finished = on_finished
        self.armed = False
        self.running = False
        self.finished = False
        self._t0 = self.header.t0
        self._duration = duration(self.path, self._t0)
        self._timeline = Timeline(speed, clock)
        self._cond = threading.Condition()
        self._seek_to: float | None = None
        self._stopping = False
        self._thread: threading.Thread | None = None
        self._ingest: dict[str, Ingest] = {}
        self._played = 0.0
        self._next_due = float("inf")  # time of the row the replay thread waits to play

    # ------------------------------------------------------------------ what the UI reads
    @property
    def modules(self) -> list[str]:
        return sorted(set(self.ports) | set(self.telemetry.modules()))

    @property
    def duration(self) -> float:
        """Seconds from the start of the recording to its last row."""
        return max(self._duration, self._played)

    @property
    def position(self) -> float:
        """Seconds into the recording that playback has reached."""
        with self._cond:
            if self.finished:
                return self.duration
            # Never ahead of the row waiting to be played (a slow machine lags, it never skips).
            return min(max(self._timeline.position(), 0.0), self._next_due, self.duration)

    @property
    def speed(self) -> float:
        return self._timeline.speed

    @property
    def paused(self) -> bool:
        return self._timeline.paused

    @property
    def t0(self) -> float:
        """The recorded monotonic clock when the recording started (event times count from it)."""
        return self._t0

    def now(self) -> float:
        """The recorded clock at the current position (compare event times with this)."""
        return self._t0 + self.position

    def target(self, module: str, wire_pin: str) -> int:
        """The position the recording last commanded this pin, as far as playback has reached
        (a slider shows it); before its first POS, the motor's default, else 0."""
        value = self.commanded.get(module, wire_pin)
        if value is not None:
            return value
        motors = self.creature.motors if self.creature is not None else ()
        return next((m.default_value for m in motors if m.key == (module, wire_pin)), 0)

    # ------------------------------------------------------------------ control
    def start(self, wait_open: bool = True) -> None:
        """Start playing on a thread of its own (from where a seek left it, else the start).

        `wait_open` is Session's; a replay has no port to wait for.
        """
        if self._thread is not None:
            return
        with self._cond:
            self._stopping = False
            self._timeline.jump(self._seek_to if self._seek_to is not None else 0.0)
        self.running = True
        self._thread = threading.Thread(target=self._run, name="creature-replay", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop playing and join the thread. Idempotent."""
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None
        self.running = False

    def __enter__(self) -> ReplaySession:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def pause(self) -> None:
        with self._cond:
            self._timeline.pause()
            self._cond.notify_all()

    def resume(self) -> None:
        with self._cond:
            self._timeline.resume()
            self._cond.notify_all()

    def toggle_pause(self) -> None:
        (self.resume if self.paused else self.pause)()

    def set_speed(self, speed: float) -> None:
        """0 = as fast as possible. Raises ValueError for a negative speed."""
        with self._cond:
            self._timeline.set_speed(speed)
            self._cond.notify_all()

    def seek(self, position: float) -> None:
        """Jump to `position` seconds: back means replaying from the start, fast, up to it."""
        with self._cond:
            self._seek_to = min(max(position, 0.0), self.duration)
            self._cond.notify_all()

    def play_all(self) -> None:
        """Play the whole recording on this thread, ignoring timing (export, tests)."""
        for _number, row in iter_rows(self.path, self._t0):
            self._play(row)
        self._finish()

    # ------------------------------------------------------------------ events
    def _play(self, row: Row | RowError) -> None:
        if isinstance(row, RowError):
            kind = "replay-truncated" if row.truncated else "replay-bad-row"
            self.emit(Notice(None, self._t0 + self._played, Level.WARNING, row.text, kind))
            return
        if isinstance(row, LineRow):
            t = round(self._t0 + row.t, 6)  # the recorded microseconds, not float noise
            if row.direction is Direction.IN:
                ingest = self._ingest.get(row.module)
                if ingest is None:
                    ingest = self._ingest[row.module] = Ingest(row.module)
                for event in ingest.received(t, row.raw + b"\n"):
                    self.emit(event)
            else:
                self.commanded.sent(row.module, row.raw)
                # Ingest.sent() would only re-split the line it once split; this is that event.
                self.emit(LineIO(row.module, t, Direction.OUT, row.raw))
        elif isinstance(row, EventRow):
            if isinstance(row.event, ArmedChanged):
                self.armed = row.event.armed
            self.emit(row.event)
        # Only this thread writes these; readers see whole floats (no lock per row: 20k/s).
        if row.t > self._played:
            self._played = row.t
            self._timeline.played(row.t)

    def _finish(self) -> None:
        if self.finished:
            return
        with self._cond:
            self.finished = True
        text = f"replay finished: end of {self.path.name}"
        self.emit(Notice(None, self._t0 + self.duration, Level.INFO, text, "replay-finished"))
        if self.on_finished is not None:
            self.on_finished()

    # ------------------------------------------------------------------ the replay thread
    def _run(self) -> None:
        try:
            rows = iter_rows(self.path, self._t0)
            pending: Numbered | None = None
            while True:
                if pending is None:
                    pending = next(rows, None)
                    if pending is None:
                        self._finish()
                action = self._wait(pending)
                if action == "stop":
                    return
                if action == "seek":
                    rows, pending = self._seek(rows, pending)
                elif pending is not None:
                    self._play(pending[1])
                    pending = None
        except Exception as err:  # reported, never swallowed
            self.emit(SessionError(None, time.monotonic(), f"replay failed: {err}", repr(err)))
        finally:
            self.running = False

    def _wait(self, pending: Numbered | None) -> Literal["play", "seek", "stop"]:
        """Block until `pending` is due, or a seek or stop arrives."""
        with self._cond:
            while True:
                if self._stopping:
                    return "stop"
                if self._seek_to is not None:
                    return "seek"
                if pending is None:  # at the end: the console may still seek back
                    self._cond.wait()
                    continue
                row = pending[1]
                due = self._played if isinstance(row, RowError) else row.t
                self._next_due = due
                delay = self._timeline.delay_until(due)
                if delay is not None and delay <= _EARLY:
                    return "play"
                self._cond.wait(0.1 if delay is None else min(delay, 0.1))

    def _seek(
        self, rows: Iterator[Numbered], pending: Numbered | None
    ) -> tuple[Iterator[Numbered], Numbered | None]:
        with self._cond:
            target, self._seek_to = self._seek_to or 0.0, None
            # At the target from now on for every reader, while the rows up to it play.
            self._timeline.jump(target)
            self._next_due = float("inf")
        if target < self._played:
            rows, pending = self._rewind(rows), None
        while True:
            if pending is None:
                pending = next(rows, None)
                if pending is None:
                    break
            row = pending[1]
            if not isinstance(row, RowError) and row.t > target:
                break
            self._play(row)
            pending = None
        with self._cond:
            self._timeline.jump(target)  # again: playing up to it took clock time
            if pending is not None:
                self.finished = False
        return rows, pending

    def _rewind(self, rows: Iterator[Numbered]) -> Iterator[Numbered]:
        close = getattr(rows, "close", None)
        if close is not None:
            close()
        self.telemetry.reset()
        self.commanded.clear()
        self._ingest.clear()
        self.armed = False
        with self._cond:
            self._played = 0.0
            self.finished = False
        text = f"replay: back to the start of {self.path.name}, then on to the position"
        self.emit(Notice(None, self._t0, Level.INFO, text, "replay-seek"))
        return iter_rows(self.path, self._t0)


if TYPE_CHECKING:
    from creature_tui.session.api import ReplayControls

    def _conforms(replay: ReplaySession) -> ReplayControls:
        return replay  # mypy checks a replay is what the console and headless read
