"""The recorder: a session listener that writes every line and event to JSON Lines off-thread."""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, TYPE_CHECKING

from creature_tui.errors import RecordingError
from creature_tui.record import format as fmt
from creature_tui.session.events import Event, LineIO

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

# The issue allows 100 ms between flushes; 40 ms leaves room for a drain slowed by a busy
# machine (bench_record measures the worst gap, wait and drain together).
FLUSH_INTERVAL = 0.04


class Recorder:
    """Writes a recording. `on_event` only appends to a queue; a writer thread does the rest.

    Every FLUSH_INTERVAL the writer turns queued events into rows, writes and flushes them,
    so a crash loses at most that much. The queue is unbounded: no line is ever dropped.
    If writing fails, the next `on_event` raises RecordingError once (the session turns it
    into a SessionError the user sees) and recording stops.
    """

    accepts: frozenset[type] = fmt.RECORDED  # lines both ways and the kept events

    def __init__(
        self,
        path: Path | str,
        *,
        creature_name: str | None = None,
        ports: Mapping[str, str] | None = None,
        clock: Callable[[], float] = time.monotonic,
        flush_interval: float = FLUSH_INTERVAL,
        creature: Creature | None = None,
    ) -> None:
        self.path = Path(path)
        self._clock = clock
        self.t0 = clock()
        self._interval = flush_interval
        try:
            self._file: IO[bytes] = self.path.open("wb")
            row = fmt.header(creature_name, ports or {}, self.t0, creature)
            head = fmt.dumps(row) + "\n"
            self._file.write(head.encode("utf-8"))
            self._file.flush()
        except OSError as err:
            where = self.path.absolute()  # a new file is named alone: say which folder refused it
            raise RecordingError(f"cannot record to {where}: {err.strerror or err}") from err
        self._queue: deque[Event] = deque()
        self._closing = threading.Event()
        self._closed = False
        self.error: RecordingError | None = None
        self._error_reported = False
        self.rows = 1  # the header
        self._last_t = self.t0  # the latest event time written, for the end row
        self.bytes_written = 0
        self.flushes = 0
        self.max_flush_gap = 0.0  # seconds between two flushes, worst seen
        self._thread = threading.Thread(target=self._write_loop, name="recorder", daemon=True)
        self._thread.start()

    @property
    def active(self) -> bool:
        return not self._closed and self.error is None

    def on_event(self, event: Event) -> None:
        """Queue a line or a kept event; never blocks. Raises RecordingError once on failure."""
        if self.error is not None:
            if not self._error_reported:
                self._error_reported = True
                raise self.error
            return
        if type(event) in fmt.RECORDED and not self._closed:  # a set: O(1) for every event
            self._queue.append(event)

    def close(self) -> None:
        """Write everything still queued, an end row, and close the file. Idempotent.

        Never raises: a failure is kept in `error` (and was raised once by `on_event`).
        """
        if self._closed:
            return
        self._closed = True
        self._closing.set()
        self._thread.join()
        if self.error is None:
            try:
                now = max(self._clock(), self._last_t)
                end = fmt.end_row(now, self.t0, self.rows + 1) + "\n"
                self._file.write(end.encode("utf-8"))
                self.rows += 1
                self._file.flush()
            except OSError as err:
                self._fail(err)
        try:
            self._file.close()
        except OSError as err:  # what could not be flushed is lost; `error` says so
            if self.error is None:
                self._fail(err)

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ writer thread
    def _write_loop(self) -> None:
        last = time.monotonic()
        try:
            # Absolute deadlines: the time a drain takes does not push the next flush later.
            while not self._closing.wait(max(0.0, last + self._interval - time.monotonic())):
                if not self._drain():
                    return
                now = time.monotonic()
                self.max_flush_gap = max(self.max_flush_gap, now - last)
                last = now
            self._drain()
        except Exception as err:  # a bug in a row encoder: reported, never swallowed
            self._fail(err)

    def _drain(self) -> bool:
        """Write and flush everything queued; False once writing has failed."""
        queue, t0 = self._queue, self.t0
        parts: list[str] = []
        try:
            while True:
                event = queue.popleft()
                if event.t > self._last_t:
                    self._last_t = event.t
                if isinstance(event, LineIO):
                    parts.append(fmt.line_row(event, t0))
                else:
                    parts.append(fmt.event_row(event, t0))
        except IndexError:
            pass  # the queue is empty (for now)
        if not parts:
            return True
        data = ("\n".join(parts) + "\n").encode("utf-8")
        try:
            self._file.write(data)
            self._file.flush()
        except OSError as err:
            self._fail(err)
            return False
        self.rows += len(parts)
        self.bytes_written += len(data)
        self.flushes += 1
        return True

    def _fail(self, err: Exception) -> None:
        text = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        self.error = RecordingError(f"recording to {self.path.absolute()} failed: {text}")
        self._queue.clear()


def open_recorder(
    path: Path | str,
    *,
    creature_name: str | None,
    ports: Mapping[str, str],
    creature: Creature | None = None,
) -> Recorder:
    """A Recorder writing to `path` (subscribe it, `close()` it after the session stops).

    Raises RecordingError when the file cannot be created.
    """
    return Recorder(path, creature_name=creature_name, ports=ports, creature=creature)
