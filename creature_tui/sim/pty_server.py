"""PtyBoardServer: a SimBoard on the master side of a pseudo-terminal, served by a thread."""

from __future__ import annotations

import errno
import math
import os
import select
import termios
import time
import tty
from typing import Self

from creature_tui.sim.options import SimOptions
from creature_tui.sim.pty_watch import OpenWatch
from creature_tui.sim.serving import MAX_WAIT_S, BoardServer

ABSENT_POLL_S = 0.005  # how often we look for a client while nobody has the slave open
OPEN_SETTLE_S = 0.02  # pyserial flushes its input right after opening: INIT must come after
LATE_INPUT_S = 0.03  # how long a closing client's last bytes may lag its close
_HUP = select.POLLHUP | select.POLLERR | select.POLLNVAL


class PtyBoardServer(BoardServer):
    """Serves one simulated board on a pty; clients open `path` like any serial port.

    We keep no slave fd of our own, so the master sees POLLHUP while no client has the
    slave open. Where inotify exists (Linux) it tells us of every open and close of the
    slave, even a close followed at once by an open, which POLLHUP would miss; elsewhere
    POLLHUP clearing is a client opening (board.open) and returning is it closing.
    """

    def __init__(self, options: SimOptions | None = None, *, use_inotify: bool = True) -> None:
        super().__init__(options)
        self.use_inotify = use_inotify  # False: POLLHUP only (what non-Linux systems get)
        self.path = ""
        self.connections = 0  # client opens seen so far
        self.client_connected = False
        self._master = -1
        self._watch: OpenWatch | None = None
        self._opens = 0  # clients holding the slave open, as inotify counts them
        self._open_at: float | None = None  # when to open the board for a new client

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> Self:
        """Create the pty and start serving. Raises OSError if no pty can be had."""
        master, slave = os.openpty()
        # Raw: no echo (our own output would come back to us as input), no \r\n mapping,
        # and 0x07 passes untouched. The setting stays with the pty while the master lives.
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        os.close(slave)
        os.set_blocking(master, False)
        self._watch = OpenWatch.create(self.path) if self.use_inotify else None
        self._master = master
        self._start_thread(f"sim-board {self.path}")
        return self

    def _close_transport(self) -> None:
        if self._master >= 0:
            os.close(self._master)
            self._master = -1
        if self._watch is not None:
            self._watch.close()
            self._watch = None

    # ------------------------------------------------------------------ the thread
    def _serve(self) -> bool:
        if self._master < 0:
            return False  # hung up
        if self._watch is not None:
            self._tick_watched()
        elif self.client_connected:
            self._tick_connected()
        else:
            self._look_for_client()
        return self._master >= 0

    def _finish(self) -> None:
        if self.client_connected and self._master >= 0:
            self._read_late_input()  # what the client sent just before we were stopped
        if self.client_connected:
            self.board.close(time.monotonic())

    def _poller(self) -> select.poll:
        poller = select.poll()
        poller.register(self._wake_r, select.POLLIN)
        if self.client_connected:
            out = select.POLLOUT if self._pending else 0
            poller.register(self._master, select.POLLIN | out)
        return poller

    def _tick_watched(self) -> None:
        """One round with inotify: exact opens and closes, even a close-and-reopen."""
        assert self._watch is not None
        poller = self._poller()
        poller.register(self._watch.fd, select.POLLIN)
        wait = self._wait_s() if self.client_connected else MAX_WAIT_S
        if self._open_at is not None:
            wait = min(wait, max(0.0, self._open_at - time.monotonic()))
        ready = dict(poller.poll(math.ceil(wait * 1000)))
        if self._master in ready:
            self._on_master(ready[self._master])  # first: the last words of a closing client
        for opened in self._watch.read():
            self._on_open_event(opened)
        if self._open_at is not None and time.monotonic() >= self._open_at:
            self._open_at = None
            self._client_arrived()
        if self.client_connected:
            self._pump_output()

    def _on_open_event(self, opened: bool) -> None:
        if opened:
            self._opens += 1
            if self._opens == 1:
                self._open_at = time.monotonic() + OPEN_SETTLE_S
            return
        self._opens = max(0, self._opens - 1)
        if self._opens == 0:
            self._open_at = None
            if self.client_connected:
                self._client_gone()

    def _tick_connected(self) -> None:
        """One round without inotify: POLLHUP on the master is the client closing."""
        ready = dict(self._poller().poll(math.ceil(self._wait_s() * 1000)))
        if self._master in ready:
            self._on_master(ready[self._master])
        if self.client_connected:
            self._pump_output()

    def _on_master(self, events: int) -> None:
        still_open = self._read_all() if events & select.POLLIN else True
        if not still_open or events & _HUP:
            self._client_gone()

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
        if not self._stop.is_set() and self._slave_open():
            self._client_arrived()

    def _client_arrived(self) -> None:
        self.connections += 1
        self.client_connected = True
        self.board.open(time.monotonic())
        self._pump_output()

    def _read_all(self) -> bool:
        """Read and feed everything waiting; False once the slave is closed and drained."""
        while True:
            try:
                data = os.read(self._master, 65536)
            except BlockingIOError:
                return True
            except OSError as err:
                if err.errno != errno.EIO:
                    raise
                return False
            if not data:
                return True
            self._feed(data)

    def _client_gone(self) -> None:
        self._read_late_input()
        self.board.close(time.monotonic())
        self.client_connected = False
        self._pending.clear()
        # Best effort: drop board output the last client left unread (pyserial flushes its
        # input on open anyway). Never TCIFLUSH: that would eat the client's last words.
        termios.tcflush(self._master, termios.TCOFLUSH)

    def _read_late_input(self) -> None:
        # The pty hands a client's bytes to our side through a kernel work queue, so its
        # last line (say an ESTOP just before close) can become readable after the close
        # is visible. Keep reading for a moment so the board and the timing log see it.
        end = time.monotonic() + LATE_INPUT_S
        while time.monotonic() < end:
            self._read_all()
            self._sleep(0.002)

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

    def _on_hang_up(self) -> None:
        # The board side hangs up: close the master, so the client's port reports an error.
        os.close(self._master)
        self._master = -1
        self.client_connected = False
