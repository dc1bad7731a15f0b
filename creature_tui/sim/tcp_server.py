"""TcpBoardServer: a SimBoard behind a TCP port, for `socket://host:port` clients.

The same board as on a pty, reached another way: from another machine (the simulator on
one laptop, the console on another), from a container, or where the pty's own kernel
worker must be out of the path (a tty's bytes cross only once a kernel worker has run;
a TCP connection to localhost hands them over inside the writer's own system call).

One client at a time, as one USB port has one owner: a client connecting is the port
being opened (the board boots and sends INIT), its connection closing is the port being
closed. A second client while one is connected is told why and closed.
"""

from __future__ import annotations

import contextlib
import errno
import os
import select
import socket
import time
from typing import Self

from creature_tui.sim.options import SimOptions
from creature_tui.sim.serving import MAX_WAIT_S, BoardServer

BUSY_MESSAGE = b"creature-sim: the board already has a client\n"


def parse_listen(text: str) -> tuple[str, int]:
    """`PORT`, `HOST:PORT` or `[V6HOST]:PORT` as (host, port); the host defaults to 127.0.0.1."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "", text
    host = host.strip("[]") or "127.0.0.1"
    try:
        number = int(port)
    except ValueError:
        raise ValueError(f"--listen wants [HOST:]PORT, not {text!r}") from None
    if not 0 <= number <= 65535:
        raise ValueError(f"--listen: port {number} is not 0-65535")
    return host, number


class TcpBoardServer(BoardServer):
    """Serves one simulated board on a listening TCP socket; `url` is what clients open."""

    def __init__(self, options: SimOptions | None = None, host: str = "127.0.0.1",
                 port: int = 0) -> None:  # fmt: skip
        super().__init__(options)
        self.host, self.port = host, port
        self.connections = 0  # clients accepted so far
        self.refused = 0  # clients turned away while another was connected
        self._listener: socket.socket | None = None
        self._client: socket.socket | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"socket://{host}:{self.port}"

    @property
    def client_connected(self) -> bool:
        return self._client is not None

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> Self:
        """Listen and start serving. Raises OSError if the address cannot be had."""
        family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
        listener = socket.socket(family, socket.SOCK_STREAM)
        try:
            listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            listener.bind((self.host, self.port))
            listener.listen(1)
        except OSError:
            listener.close()
            raise
        listener.setblocking(False)
        self.port = listener.getsockname()[1]
        self._listener = listener
        self._start_thread(f"sim-board {self.url}")
        return self

    def _close_transport(self) -> None:
        self._drop_client()
        if self._listener is not None:
            self._listener.close()
            self._listener = None

    # ------------------------------------------------------------------ the thread
    def _finish(self) -> None:
        if self._client is not None:
            self.board.close(time.monotonic())

    def _serve(self) -> bool:
        assert self._listener is not None
        readers: list[int] = [self._wake_r, self._listener.fileno()]
        writers: list[int] = []
        if self._client is not None:
            readers.append(self._client.fileno())
            if self._pending:
                writers.append(self._client.fileno())
        readable, _, _ = select.select(readers, writers, [], self._wait_s())
        if self._wake_r in readable:
            os.read(self._wake_r, 64)
        if self._listener.fileno() in readable:
            self._accept()
        if self._client is not None and self._client.fileno() in readable:
            self._read_all()
        if self._client is not None:
            self._pump_output()
        return True

    def _wait_s(self) -> float:
        return super()._wait_s() if self._client is not None else MAX_WAIT_S

    def _accept(self) -> None:
        assert self._listener is not None
        try:
            client, _ = self._listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        if self._client is not None:
            self.refused += 1
            with contextlib.suppress(OSError):
                client.send(BUSY_MESSAGE)
            client.close()
            return
        client.setblocking(False)
        client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # a frame goes at once
        self._client = client
        self.connections += 1
        self.board.open(time.monotonic())
        self._pump_output()

    def _read_all(self) -> None:
        """Read and feed everything waiting; a closed connection is the port closed."""
        assert self._client is not None
        while True:
            try:
                data = self._client.recv(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as err:
                if err.errno not in (errno.ECONNRESET, errno.EPIPE, errno.ETIMEDOUT):
                    raise
                data = b""
            if not data:
                self._client_gone()
                return
            self._feed(data)

    def _client_gone(self) -> None:
        self.board.close(time.monotonic())
        self._drop_client()

    def _drop_client(self) -> None:
        self._pending.clear()
        if self._client is not None:
            self._client.close()
            self._client = None

    def _on_hang_up(self) -> None:
        self._client_gone()  # the client's port sees the connection close

    def _write_pending(self) -> None:
        while self._pending and self._client is not None:
            try:
                n = self._client.send(self._pending)
            except (BlockingIOError, InterruptedError):
                return
            except OSError as err:
                if err.errno not in (errno.ECONNRESET, errno.EPIPE):
                    raise
                self._client_gone()
                return
            del self._pending[:n]
