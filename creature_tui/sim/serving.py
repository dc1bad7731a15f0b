"""What every way of serving a SimBoard shares: its thread, wake-up pipe, output queue and
timing log. The subclasses (a pty, a TCP port) say how bytes come and go."""

from __future__ import annotations

import os
import threading
import time
from types import TracebackType
from typing import IO, Self

from creature_tui.sim.board import SimBoard
from creature_tui.sim.options import SimOptions

OUT_LIMIT_BYTES = 256 * 1024  # past this the host is not draining: drop, count OUT_DROP
MAX_WAIT_S = 0.05


class BoardServer:
    """A SimBoard driven by a thread of its own, until `stop()`."""

    def __init__(self, options: SimOptions | None = None) -> None:
        self.options = options or SimOptions()
        self.board = SimBoard(self.options)
        self.error: BaseException | None = None  # what ended the thread, if not stop()
        self._wake_r, self._wake_w = -1, -1
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._pending = bytearray()  # board output not written yet
        self._timing: IO[str] | None = None
        self._read_ns = 0  # when the bytes being fed were read

    # ------------------------------------------------------------------ for subclasses
    def _serve(self) -> bool:
        """One round of the thread's loop (wait, read, write); False ends the thread."""
        raise NotImplementedError

    def _finish(self) -> None:
        """The thread's last words (the board closed, late input read)."""

    def _write_pending(self) -> None:
        """Write as much of `_pending` as the other end takes now."""
        raise NotImplementedError

    def _on_hang_up(self) -> None:
        """The board hung up (a fault): make the client see its port go."""
        raise NotImplementedError

    def _close_transport(self) -> None:
        """After the thread has ended: close what the subclass opened."""

    # ------------------------------------------------------------------ lifecycle
    def _start_thread(self, name: str) -> None:
        self.board.power_on(time.monotonic())  # board time counts from here, not from an open
        self._wake_r, self._wake_w = os.pipe()
        if self.options.timing_log:
            self._timing = open(self.options.timing_log, "a", buffering=1 << 20)  # noqa: SIM115
            self.board.on_host_line = self._log_timing
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop serving, join the thread, close everything and flush the timing log."""
        self._stop.set()
        if self._wake_w >= 0:
            os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None
        self._close_transport()
        for fd in (self._wake_r, self._wake_w):
            if fd >= 0:
                os.close(fd)
        self._wake_r, self._wake_w = -1, -1
        if self._timing is not None:
            self._timing.close()
            self._timing = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> Self:
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self.start() if self._thread is None else self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                if not self._serve():
                    break
        except BaseException as err:  # kept for tests and the CLI: a dead board must be seen
            self.error = err
            raise
        finally:
            self._finish()

    def _wait_s(self) -> float:
        """How long the thread may wait for input before the board has something to send."""
        if self.options.flood:
            return 0.001  # spread the flood evenly: a burst every millisecond
        due = self.board.next_due()
        if due is None:
            return MAX_WAIT_S
        return max(0.0, min(MAX_WAIT_S, due - time.monotonic()))

    def _feed(self, data: bytes) -> None:
        self._read_ns = time.monotonic_ns()  # one arrival time per read, as promised
        self.board.feed(data, self._read_ns / 1e9)

    def _pump_output(self) -> None:
        """Queue what the board has to send now (dropped, and counted, past the limit)."""
        out = self.board.poll(time.monotonic())
        if out:
            if len(self._pending) + len(out) > OUT_LIMIT_BYTES:
                self.board.note_out_drop(out.count(b"\n"))
            else:
                self._pending += out
        self._write_pending()
        if self.board.hung_up:
            self._on_hang_up()

    def _log_timing(self, kind: str) -> None:
        if self._timing is not None:
            self._timing.write(f"{self._read_ns}\t{kind}\n")
