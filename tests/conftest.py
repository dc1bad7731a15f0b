"""Shared test fixtures: the leak check (threads, fds, child processes) on every test,
wait_until, the simulated board on a pty or TCP, and the scripted console."""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing import forkserver, resource_tracker
from pathlib import Path

import pytest
from hypothesis import settings

# A property test checks a property, not a speed: no deadline per example (on a busy host
# one round trip of pure Python took 356 ms, over hypothesis's 200 ms, and failed the run).
settings.register_profile("suite", deadline=None)
settings.load_profile("suite")


def pytest_collection_finish(session: pytest.Session) -> None:
    # The test process holds every module and app the suite made, so its full collections
    # are slow; collecting young objects less often makes them rarer. Only this process:
    # the engines, simulators and CLIs the tests start keep their own settings.
    gc.set_threshold(20_000, 10, 10)


LEAK_GRACE_S = 3.0  # threads and children get this long to finish after a test


def wait_until(
    condition: Callable[[], object], timeout: float = 15.0, interval: float = 0.005
) -> object:
    """Poll `condition` until it is truthy; returns its value or fails the test on timeout."""
    end = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= end:
            pytest.fail(f"condition not met within {timeout} s: {condition}")
        time.sleep(interval)


def _fds() -> dict[int, str]:
    out = {}
    for name in os.listdir("/proc/self/fd"):
        # the descriptor listdir itself used is already closed when we look
        with contextlib.suppress(OSError):
            out[int(name)] = os.readlink(f"/proc/self/fd/{name}")
    return out


def _leaks(threads: set[threading.Thread], fds: dict[int, str]) -> list[str]:
    problems = [
        f"thread {t.name!r} still running"
        for t in threading.enumerate()
        if t not in threads and t.is_alive()
    ]
    problems += [
        f"child process {p.name!r} (pid {p.pid})" for p in multiprocessing.active_children()
    ]
    now = _fds()
    # one resource tracker and one fork server per process, each with a pipe kept for good
    for kept in (
        getattr(resource_tracker._resource_tracker, "_fd", None),
        getattr(forkserver._forkserver, "_forkserver_alive_fd", None),
    ):
        now.pop(kept, None)  # type: ignore[arg-type]
    problems += [
        f"fd {fd} -> {target}" for fd, target in sorted(now.items()) if fds.get(fd) != target
    ]
    return problems


@pytest.fixture
def no_leaks() -> Iterator[None]:
    """Fail the test if it leaves a thread, an open descriptor or a child process behind."""
    threads = set(threading.enumerate())
    fds = _fds()
    yield
    end = time.monotonic() + LEAK_GRACE_S
    problems = _leaks(threads, fds)
    while problems and time.monotonic() < end:
        time.sleep(0.02)  # a joined thread may still be unwinding; give it a moment
        problems = _leaks(threads, fds)
    if problems:
        pytest.fail("test leaked: " + "; ".join(problems), pytrace=False)


@pytest.fixture(autouse=True)
def _leak_check(no_leaks: None) -> None:
    """Every test: a board, an engine, a console or a CLI run leaves nothing behind."""


@pytest.fixture
def scripted(tmp_path: Path) -> object:
    """The console on a session the test feeds by hand (test_ui_support.ScriptedConsole)."""
    from test_ui_support import ScriptedConsole

    return ScriptedConsole(tmp_path)


class BoardPeer:
    """A SimBoard served over a real pty (at a stable symlink) or a 127.0.0.1 TCP socket.

    Test-side stand-in for the board end of a cable: the host opens `url` with pyserial.
    `unplug()` tears the port down (pty master closed, TCP connection dropped) and
    `replug()` brings it back at the same `url`, as udev's by-id links do for a real board.
    """

    def __init__(self, kind: str, workdir: str, options: object | None = None) -> None:
        from creature_tui.sim import SimBoard, SimOptions

        assert kind in ("pty", "tcp")
        self.kind = kind
        # The firmware's first INIT comes a second after the open; tests that do not test
        # that rule ask for it sooner (SimOptions(init_delay=...) otherwise).
        if not isinstance(options, SimOptions):
            options = SimOptions(init_delay=0.05)
        self.board = SimBoard(options)
        self.arrivals: list[tuple[float, bytes]] = []  # (monotonic, complete host line)
        self.raw = bytearray()  # every byte the host sent, bells and partial lines included
        self._inject: list[bytes] = []
        self.stalled = False  # True: the board stops reading (its input backs up to the host)
        self._partial = b""
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._plugged = threading.Event()
        self._master: int | None = None
        self._listener: object = None
        self._conn: object = None
        self.link = os.path.join(workdir, f"board-{id(self):x}")
        self._tcp_port = 0
        self.url = self.link
        self.replug()
        self._thread = threading.Thread(target=self._serve, name="board-peer", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ control
    def replug(self) -> None:
        """Bring the port (back) at the same URL."""
        with self._lock:
            self.board.hung_up = False  # a new cable: the fault is over
            if self.kind == "tcp" and self._listener is None:
                self._listen()
            if self.kind == "pty" and self._master is None:
                import tty

                master, slave = os.openpty()
                tty.setraw(slave)
                path = os.ttyname(slave)
                os.close(slave)  # the master sees POLLHUP until the host opens the slave
                tmp = self.link + ".new"
                os.symlink(path, tmp)
                os.replace(tmp, self.link)
                os.set_blocking(master, False)  # see _send: a host that reads nothing
                self._master = master
            self._plugged.set()

    def _listen(self) -> None:
        import socket

        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(("127.0.0.1", self._tcp_port))  # the same port again after a replug
        srv.listen(1)
        srv.settimeout(0.01)
        self._tcp_port = srv.getsockname()[1]
        self.url = f"socket://127.0.0.1:{self._tcp_port}"
        self._listener = srv

    def unplug(self) -> None:
        """The board vanishes: the host's reads and writes fail."""
        with self._lock:
            self._plugged.clear()
            if self._master is not None:
                os.close(self._master)
                self._master = None
                os.unlink(self.link)
            self._drop_conn()
            if self._listener is not None:
                self._listener.close()  # type: ignore[attr-defined]
                self._listener = None
            self.board.close(time.monotonic())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.unplug()

    def send_raw(self, data: bytes) -> None:
        """Bytes the board side sends as they are (bad checksums, unknown types...)."""
        with self._lock:
            self._inject.append(data)

    def _board_output(self) -> bytes:
        out = self.board.poll(time.monotonic())
        with self._lock:
            out += b"".join(self._inject)
            self._inject.clear()
        return out

    def lines(self, prefix: bytes = b"") -> list[bytes]:
        """Complete host lines received so far that start with `prefix` (bell bytes kept)."""
        with self._lock:
            return [line for _, line in self.arrivals if line.lstrip(b"\x07").startswith(prefix)]

    def timed(self, prefix: bytes) -> list[float]:
        with self._lock:
            return [t for t, line in self.arrivals if line.lstrip(b"\x07").startswith(prefix)]

    # ------------------------------------------------------------------ serving
    def _drop_conn(self) -> None:
        if self._conn is not None:
            self._conn.close()  # type: ignore[attr-defined]
            self._conn = None

    def _record(self, data: bytes, now: float) -> None:
        lines = (self._partial + data).split(b"\n")
        self._partial = lines.pop()
        with self._lock:
            self.raw += data
            self.arrivals.extend((now, line) for line in lines)

    def _serve(self) -> None:
        while not self._stop.is_set():
            if not self._plugged.is_set():
                self._stop.wait(0.005)
                continue
            if self.kind == "pty":
                self._serve_pty()
            else:
                self._serve_tcp()

    def _timeout(self) -> float:
        due = self.board.next_due()
        if due is None:
            return 0.01
        return min(0.01, max(0.0, due - time.monotonic()))

    def _send(self, write: Callable[[memoryview], int], fd: int, out: bytes) -> None:
        """All of `out` as the host takes it, until the peer is closed. A blocking write to a
        host that reads nothing (it stopped, or closed the port) never returns, and close()
        cannot end it: the thread outlived its test (the leak check caught it)."""
        import select

        view = memoryview(out)
        while view and not self._stop.is_set():
            try:
                view = view[write(view) :]
            except BlockingIOError:
                select.select([], [fd], [], 0.01)

    def _serve_pty(self) -> None:
        import select

        with self._lock:
            fd = self._master
        if fd is None:
            return
        if self.stalled:
            self._stop.wait(0.005)
            return
        poller = select.poll()
        poller.register(fd, select.POLLIN)
        try:
            events = poller.poll(self._timeout() * 1000)
            now = time.monotonic()
            flags = events[0][1] if events else 0
            if flags & select.POLLHUP:
                self.board.close(now)  # nobody has the slave open
                self._stop.wait(0.003)
                return
            if self.board.hung_up:
                self.unplug()  # the port-closing fault
                return
            if self.board.state.value == "closed":
                # pyserial flushes its input right after opening: let it, then send INIT
                self._stop.wait(0.02)
                self.board.open(time.monotonic())
            if flags & select.POLLIN:
                data = os.read(fd, 65536)
                self._record(data, now)
                self.board.feed(data, now)
            out = self._board_output()
            if self.board.hung_up:
                self.unplug()
                return
            if out:
                self._send(lambda chunk: os.write(fd, chunk), fd, out)
        except OSError:
            return  # unplugged under our feet

    def _serve_tcp(self) -> None:
        import select
        import socket

        if self._conn is None:
            with self._lock:
                listener = self._listener
            if listener is None:
                self._stop.wait(0.005)
                return
            try:
                conn, _ = listener.accept()  # type: ignore[attr-defined]
            except (TimeoutError, OSError):
                return
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.setblocking(False)  # see _send: a host that reads nothing
            self._conn = conn
            self._partial = b""
            self._stop.wait(0.02)  # as on the pty: the host flushes its input after opening
            self.board.open(time.monotonic())
        conn = self._conn
        if self.stalled:
            self._stop.wait(0.005)
            return
        if self.board.hung_up:
            self.unplug()  # the port-closing fault: the server is gone until replug()
            return
        try:
            ready, _, _ = select.select([conn], [], [], self._timeout())
            now = time.monotonic()
            if ready:
                data = conn.recv(65536)  # type: ignore[attr-defined]
                if not data:
                    self.board.close(now)
                    self._drop_conn()
                    return
                self._record(data, now)
                self.board.feed(data, now)
            out = self._board_output()
            if self.board.hung_up:
                self.unplug()
                return
            if out:
                self._send(conn.send, conn.fileno(), out)  # type: ignore[attr-defined]
        except OSError:
            self._drop_conn()


@pytest.fixture
def board_factory(tmp_path: object) -> Iterator[Callable[..., BoardPeer]]:
    """Make BoardPeers (`kind`="pty" or "tcp", SimOptions); all closed after the test."""
    peers: list[BoardPeer] = []

    def make(kind: str = "pty", options: object | None = None) -> BoardPeer:
        peer = BoardPeer(kind, str(tmp_path), options)
        peers.append(peer)
        return peer

    yield make
    for peer in peers:
        peer.close()
