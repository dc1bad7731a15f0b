"""PtyBoardServer: a SimBoard on the master side of a pseudo-terminal, served by a thread."""

from __future__ import annotations

import errno
import math
import os
import select
import termios
import threading
import time
import tty
from types import TracebackType
from typing import IO

from creature_tui.sim.board import SimBoard
from creature_tui.sim.options import SimOptions

ABSENT_POLL_S = 0.005  # how often we look for a client while nobody has the slave open
OPEN_SETTLE_S = 0.02  # pyserial flushes its input right after opening: INIT must come after
MAX_WAIT_S = 0.05
OUT_LIMIT_BYTES = 256 * 1024  # past this the host is not draining: drop, count OUT_DROP
_HUP = select.POLLHUP | select.POLLERR | select.POLLNVAL


class PtyBoardServer:
    """Serves one simulated board on a pty; clients open `path` like any serial port.

    On Linux the master sees POLLHUP while no one has the slave open, so we keep no slave
    fd of our own: POLLHUP clearing is a client opening the port (board.open), POLLHUP
    returning is it closing (board.close).
    """

    def __init__(self, options: SimOptions | None = None) -> None:
        self.options = options or SimOptions()
        self.board = SimBoard(self.options)
        self.path = ""
        self.connections = 0  # client opens seen so far
        self.client_connected = False
        self.error: BaseException | None = None  # what ended the thread, if not stop()
        self._master = -1
        self._wake_r, self._wake_w = -1, -1
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._pending = bytearray()
        self._timing: IO[str] | None = None
        self._read_ns = 0

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> PtyBoardServer:
        """Create the pty and start serving. Raises OSError if no pty can be had."""
        master, slave = os.openpty()
        # Raw: no echo (our own output would come back to us as input), no \r\n mapping,
        # and 0x07 passes untouched. The setting stays with the pty while the master lives.
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)
        self._master = master
        self._wake_r, self._wake_w = os.pipe()
        if self.options.timing_log:
            self._timing = open(self.options.timing_log, "a", buffering=1 << 20)  # noqa: SIM115
            self.board.on_host_line = self._log_timing
        self._thread = threading.Thread(target=self._run, name=f"sim-board {self.path}")
        self._thread.daemon = True
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving, join the thread, close the pty and flush the timing log."""
        self._stop.set()
        if self._wake_w >= 0:
            os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None
        for fd in (self._master, self._wake_r, self._wake_w):
            if fd >= 0:
                os.close(fd)
        self._master, self._wake_r, self._wake_w = -1, -1, -1
        if self._timing is not None:
            self._timing.close()
            self._timing = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def __enter__(self) -> PtyBoardServer:
        return self.start() if self._thread is None else self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()

    # ------------------------------------------------------------------ the thread
    def _run(self) -> None:
        try:
            while not self._stop.is_set() and self._master >= 0:
                if self.client_connected:
                    self._serve_once()
                else:
                    self._look_for_client()
        except BaseException as err:  # kept for tests and the CLI: a dead board must be seen
            self.error = err
            raise
        finally:
            if self.client_connected:
                self.board.close(time.monotonic())

    def _sleep(self, seconds: float) -> None:
        select.select([self._wake_r], [], [], seconds)

    def _slave_open(self) -> bool:
        poller = select.poll()
        poller.register(self._master, 0)  # POLLHUP is reported whatever we ask for
        return not any(ev & select.POLLHUP for _, ev in poller.poll(0))

    def _look_for_client(self) -> None:
        if not self._slave_open():
            self._sleep(ABSENT_POLL_S)
            return
        self._sleep(OPEN_SETTLE_S)
        if self._stop.is_set() or not self._slave_open():
            return
        self.connections += 1
        self.client_connected = True
        self.board.open(time.monotonic())
        self._pump_output()

    def _serve_once(self) -> None:
        poller = select.poll()
        poller.register(self._master, select.POLLIN | (select.POLLOUT if self._pending else 0))
        poller.register(self._wake_r, select.POLLIN)
        for fd, ev in poller.poll(math.ceil(self._wait_s() * 1000)):
            if fd != self._master:
                continue
            if ev & select.POLLIN and not self._read_all():
                return
            if ev & _HUP and not ev & select.POLLIN:
                self._client_gone()
                return
        self._pump_output()

    def _wait_s(self) -> float:
        if self.options.flood:
            return 0.001  # spread the flood evenly: a burst every millisecond
        due = self.board.next_due()
        if due is None:
            return MAX_WAIT_S
        return max(0.0, min(MAX_WAIT_S, due - time.monotonic()))

    def _read_all(self) -> bool:
        """Read and feed everything waiting; False if the client has gone."""
        while True:
            try:
                data = os.read(self._master, 65536)
            except BlockingIOError:
                return True
            except OSError as err:
                if err.errno != errno.EIO:
                    raise
                self._client_gone()
                return False
            self._read_ns = time.monotonic_ns()  # one arrival time per read, as promised
            if not data:
                return True
            self.board.feed(data, self._read_ns / 1e9)

    def _client_gone(self) -> None:
        self.board.close(time.monotonic())
        self.client_connected = False
        self._pending.clear()
        # Drop what the last client left unread, so the next one starts clean.
        termios.tcflush(self._master, termios.TCIOFLUSH)

    def _pump_output(self) -> None:
        out = self.board.poll(time.monotonic())
        if out:
            if len(self._pending) + len(out) > OUT_LIMIT_BYTES:
                self.board.note_out_drop(out.count(b"\n"))
            else:
                self._pending += out
        self._write_pending()
        if self.board.hung_up:
            self._hang_up()

    def _write_pending(self) -> None:
        while self._pending:
            try:
                n = os.write(self._master, self._pending)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as err:
                if err.errno != errno.EIO:
                    raise
                return  # the client went; POLLHUP tells us on the next round
            del self._pending[:n]

    def _hang_up(self) -> None:
        # The board side hangs up: close the master, so the client's port reports an error.
        os.close(self._master)
        self._master = -1
        self.client_connected = False

    def _log_timing(self, kind: str) -> None:
        if self._timing is not None:
            self._timing.write(f"{self._read_ns}\t{kind}\n")
