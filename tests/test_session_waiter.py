"""The engine's wait: ports edge-triggered under epoll, or not polled at all and woken by
SIGIO (never a tty poll that waits for the kernel's receive worker), everything else
level-triggered, and nothing a burst leaves behind.

Real pseudo-terminals and pipes throughout; the select() fallback is run on the same cases.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any, Literal

import pytest
from conftest import wait_until
from test_session_link import make_link

from creature_tui.errors import LinkLostError
from creature_tui.session import EngineOptions, ModulePlan
from creature_tui.session.modport import READ_MAX, ModulePort
from creature_tui.session.runner import EngineHandle
from creature_tui.session.waiter import (
    _HAS_SIGIO,
    EDGE,
    HUP,
    READ,
    WAIT_ENV,
    WRITE,
    PortWaiter,
    SignalWaiter,
    Waiter,
    make_waiter,
)

EPOLL = Waiter().edge_triggered
needs_epoll = pytest.mark.skipif(not EPOLL, reason="edge-triggered waits need Linux epoll")
needs_sigio = pytest.mark.skipif(not _HAS_SIGIO, reason="the SIGIO wait is for Linux")
KINDS = (["signal"] if _HAS_SIGIO else []) + (["epoll"] if EPOLL else []) + ["select"]


@pytest.fixture(params=KINDS)
def waiter(request: pytest.FixtureRequest) -> Iterator[PortWaiter]:
    w: PortWaiter = (
        SignalWaiter() if request.param == "signal" else Waiter(request.param == "epoll")
    )
    yield w
    w.close()


@pytest.fixture
def signal_waiter() -> Iterator[SignalWaiter]:
    w = SignalWaiter()
    yield w
    w.close()


@pytest.fixture
def pty() -> Iterator[tuple[int, int]]:
    """(board side, host side) of a raw pseudo-terminal, the host side non-blocking."""
    import tty

    board, host = os.openpty()
    tty.setraw(host)
    os.set_blocking(host, False)
    yield board, host
    for fd in (board, host):
        with contextlib.suppress(OSError):
            os.close(fd)


@pytest.fixture
def edge_waiter() -> Iterator[Waiter]:
    """The epoll waiter, where ports are edge-triggered."""
    w = Waiter()
    yield w
    w.close()


def port_on(fd: int) -> ModulePort:
    m = ModulePort(make_link())
    m.fd = fd
    return m


def test_a_pipe_is_level_triggered(waiter: PortWaiter) -> None:
    r, w = os.pipe()
    try:
        assert waiter.wait({r: READ}, 0.0) == {}
        os.write(w, b"x")
        assert waiter.wait({r: READ}, 1.0) == {r: READ}
        assert waiter.wait({r: READ}, 0.0) == {r: READ}, "still unread: still ready"
        assert waiter.wait({r: READ, w: WRITE}, 0.0) == {r: READ, w: WRITE}
    finally:
        os.close(r)
        os.close(w)


@needs_epoll
def test_a_port_is_edge_triggered_and_reads_what_is_buffered(
    edge_waiter: Waiter, pty: tuple[int, int]
) -> None:
    board, host = pty
    m = port_on(host)
    os.write(board, b"INIT\t4\n")
    assert edge_waiter.wait({host: READ | EDGE}, 1.0) == {host: READ}
    assert edge_waiter.wait({host: READ | EDGE}, 0.05) == {}, "one edge per arrival"
    assert m.read_buffered() == b"INIT\t4\n"
    assert not m.pending
    assert m.read_buffered() == b"", "nothing buffered: no read, so no wait in the kernel"
    os.write(board, b"READY\t1\n")
    assert edge_waiter.wait({host: READ | EDGE}, 1.0) == {host: READ}
    assert m.read_buffered() == b"READY\t1\n"


def test_a_burst_larger_than_a_read_is_read_to_the_last_byte(
    waiter: PortWaiter, pty: tuple[int, int]
) -> None:
    board, host = pty
    burst = b"".join(b"LOG\t%d\t[I]\tline %d\n" % (i, i) for i in range(20_000))
    assert len(burst) > 10 * READ_MAX
    writer = threading.Thread(target=lambda: _write_all(board, burst), daemon=True)
    writer.start()
    m = port_on(host)
    got = bytearray()
    deadline = time.monotonic() + 20.0
    while len(got) < len(burst) and time.monotonic() < deadline:
        ready = waiter.wait({host: READ | EDGE}, 0.0 if m.pending else 0.5)
        if host in ready or m.pending:
            got += m.read_buffered() if waiter.edge_triggered else m.read()
    writer.join(5.0)
    assert bytes(got) == burst, f"{len(got)} of {len(burst)} bytes read, then the port went quiet"


@needs_epoll
def test_a_hang_up_is_reported_and_the_read_says_the_link_is_lost(
    edge_waiter: Waiter, pty: tuple[int, int]
) -> None:
    board, host = pty
    m = port_on(host)
    os.write(board, b"PONG\t7\n")
    assert edge_waiter.wait({host: READ | EDGE}, 1.0) == {host: READ}
    os.close(board)  # a pty's hang-up throws away what was unread, as a board reset does
    got = edge_waiter.wait({host: READ | EDGE}, 1.0)
    assert got.get(host, 0) & HUP
    m.hung_up = True
    with pytest.raises(LinkLostError):
        m.read_buffered()


@needs_epoll
def test_a_forgotten_descriptor_reused_is_watched_afresh() -> None:
    """The engine forgets a port before closing it: epoll drops a closed file by itself,
    and the same number, reused, would otherwise look registered already."""
    waiter = Waiter()
    try:
        r1, w1 = os.pipe()
        waiter.wait({r1: READ | EDGE}, 0.0)
        waiter.forget(r1)
        os.close(r1)
        os.close(w1)
        r2, w2 = os.pipe()  # most likely the same numbers
        os.write(w2, b"x")
        assert waiter.wait({r2: READ | EDGE}, 1.0) == {r2: READ}
        os.close(r2)
        os.close(w2)
    finally:
        waiter.close()


def test_the_engine_passes_on_every_byte_of_a_burst_then_silence(pty: tuple[int, int]) -> None:
    """End to end: an engine on a real pty gets a burst far bigger than one read, after
    which the board says nothing more: every byte still reaches the session."""
    burst = b"".join(b"MSENSE\tM0 %d 1 2 3\n" % i for i in range(30_000))
    _burst_through_engine(pty, "thread", burst)


def _burst_through_engine(
    pty: tuple[int, int],
    mode: Literal["thread", "process"],
    burst: bytes,
    first: Callable[[EngineHandle, str], bool] | None = None,
) -> None:
    """An engine of `mode` on the pty's host side; once it is open (and `first` holds),
    the board writes `burst` and then nothing: every byte must reach the session."""
    board, host = pty
    url = os.ttyname(host)
    handle = EngineHandle([ModulePlan("A", url)], EngineOptions(realtime=False), mode)
    got: list[bytes] = []
    stop = threading.Event()

    def drain_board() -> None:  # the engine's own writes (BELL, CONFIG) must go somewhere
        while not stop.is_set():
            try:
                os.read(board, 4096)
            except OSError:
                time.sleep(0.01)

    drain = threading.Thread(target=drain_board, daemon=True)
    try:
        wait_until(lambda: _collect(handle, got, "opened"), timeout=10.0)
        drain.start()
        if first is not None:
            wait_until(lambda: first(handle, url), timeout=5.0)
        _write_all(board, burst)
        wait_until(lambda: _collect(handle, got) and sum(map(len, got)) >= len(burst), 10.0)
        assert b"".join(got).endswith(burst)
    finally:
        stop.set()
        handle.send("stop")
        handle.join(5.0)
        handle.close()


def _collect(handle: EngineHandle, got: list[bytes], until: str | None = None) -> bool:
    seen = False
    while handle.events.poll(0.01):
        for item in handle.events.recv() or []:
            if isinstance(item, tuple) and item[0] == "rx":
                got.append(item[3])
            if isinstance(item, tuple) and item[0] == until:
                seen = True
    return seen if until else True


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view[:4096])
        view = view[n:]


def test_a_socket_port_whose_peer_closes_is_lost_and_reopened() -> None:
    """A socket:// port has a descriptor but no tty: it is waited on level-triggered and its
    end of file (a read of b"") still tells the engine that the link is gone."""
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    server.settimeout(0.05)
    accepts: list[float] = []
    done = threading.Event()

    def serve() -> None:  # a board host that hangs up right after every connect
        while not done.is_set():
            try:
                conn, _ = server.accept()
            except OSError:  # the timeout: look at `done` again
                continue
            accepts.append(time.monotonic())
            conn.settimeout(1.0)
            with contextlib.suppress(OSError):
                conn.recv(100)  # take what the engine sent: the close is then a clean FIN
            time.sleep(0.1)
            conn.close()

    server_thread = threading.Thread(target=serve, daemon=True)
    server_thread.start()
    url = f"socket://127.0.0.1:{server.getsockname()[1]}"
    options = EngineOptions(realtime=False, reconnect_backoff=(0.05,))
    handle = EngineHandle([ModulePlan("A", url)], options, "thread")
    got: list[bytes] = []
    try:
        wait_until(lambda: _collect(handle, got) and len(accepts) >= 3, timeout=10.0)
    finally:
        handle.send("stop")
        handle.join(5.0)
        handle.close()
        done.set()
        server_thread.join(5.0)
        server.close()


# ---------------------------------------------------------------------- the SIGIO wait
@needs_sigio
def test_the_signal_wait_never_puts_a_tty_in_a_poll(
    signal_waiter: SignalWaiter, pty: tuple[int, int], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The whole point: no poll() or select() of the port, which could wait for the kernel's
    receive worker. Data still wakes the wait at once, and the wait sleeps its full time
    when nothing comes."""
    import select

    board, host = pty
    polled: list[int] = []
    real = select.select

    def watching(r: list[int], w: list[int], x: list[int], timeout: float) -> Any:
        polled.extend(r + w + x)
        return real(r, w, x, timeout)

    monkeypatch.setattr(select, "select", watching)
    m = port_on(host)
    assert signal_waiter.wait({host: READ | EDGE}, 5.0) == {host: READ}, "a new port: read it"
    start = time.monotonic()
    assert signal_waiter.wait({host: READ | EDGE}, 0.2) == {host: READ}, "every wait: read it"
    assert time.monotonic() - start >= 0.19, "no signal, no early wake-up"
    assert m.read_buffered() == b""
    threading.Timer(0.05, lambda: os.write(board, b"INIT\t4\n")).start()
    start = time.monotonic()
    assert signal_waiter.wait({host: READ | EDGE}, 5.0) == {host: READ}
    assert time.monotonic() - start < 2.0, "the line discipline's SIGIO woke the wait"
    assert m.read_buffered() == b"INIT\t4\n"
    assert host not in polled and polled, "pipes were selected, the tty never"


@needs_sigio
def test_the_signal_wait_finds_a_hang_up_at_the_next_wake_up(
    signal_waiter: SignalWaiter, pty: tuple[int, int]
) -> None:
    board, host = pty
    m = port_on(host)
    signal_waiter.wait({host: READ | EDGE}, 0.0)
    os.close(board)  # a hang-up raises no SIGIO; the read after any wake-up finds it
    assert signal_waiter.wait({host: READ | EDGE}, 0.05) == {host: READ}
    with pytest.raises(LinkLostError):
        m.read_buffered()


@needs_sigio
def test_a_port_waiting_to_write_is_retried_without_a_poll(
    signal_waiter: SignalWaiter, pty: tuple[int, int]
) -> None:
    _, host = pty
    start = time.monotonic()
    got = signal_waiter.wait({host: READ | WRITE | EDGE}, 5.0)
    assert got == {host: READ | WRITE}
    assert time.monotonic() - start < 1.0, "its room to write is tried every few ms"


@needs_sigio
def test_the_signal_wait_gives_back_what_it_took(pty: tuple[int, int]) -> None:
    """SIGIO is the port's only while watched: forgotten, it has no O_ASYNC; closed, the
    waiter puts back the wake-up descriptor and leaves SIGIO ignored (its default would end
    the process)."""
    import fcntl
    import signal

    _, host = pty
    before = signal.getsignal(signal.SIGIO)
    w = SignalWaiter()
    w.wait({host: READ | EDGE}, 0.0)
    assert fcntl.fcntl(host, fcntl.F_GETFL) & os.O_ASYNC
    w.forget(host)
    assert not fcntl.fcntl(host, fcntl.F_GETFL) & os.O_ASYNC
    w.wait({host: READ | EDGE}, 0.0)
    w.close()
    w.close()  # twice is harmless
    assert not fcntl.fcntl(host, fcntl.F_GETFL) & os.O_ASYNC
    assert signal.set_wakeup_fd(-1) == -1, "no wake-up descriptor left behind"
    expected = signal.SIG_IGN if before in (signal.SIG_DFL, None) else before
    assert signal.getsignal(signal.SIGIO) == expected
    signal.signal(signal.SIGIO, before)


@needs_sigio
def test_only_the_main_thread_may_wait_by_signal_and_the_others_get_epoll() -> None:
    got: list[object] = []
    thread = threading.Thread(target=lambda: got.append(make_waiter(signals=True)))
    thread.start()
    thread.join()
    assert isinstance(got[0], Waiter)
    got[0].close()  # type: ignore[attr-defined]


@needs_sigio
@pytest.mark.parametrize(("asked", "kind"), [("", SignalWaiter), ("epoll", Waiter)])
def test_the_environment_may_turn_the_signal_wait_off(
    monkeypatch: pytest.MonkeyPatch, asked: str, kind: type
) -> None:
    monkeypatch.setenv(WAIT_ENV, asked)
    w = make_waiter(signals=True)
    try:
        assert type(w) is kind
    finally:
        w.close()
    monkeypatch.setenv(WAIT_ENV, "select")
    w = make_waiter(signals=True)
    assert isinstance(w, Waiter) and not w.edge_triggered
    w.close()


@needs_sigio
def test_an_engine_in_its_own_process_takes_its_port_by_signal(pty: tuple[int, int]) -> None:
    """End to end, as the console runs it: the engine child's port has O_ASYNC (seen in
    /proc), and a burst then silence still arrives whole."""
    burst = b"".join(b"DSENSE\tD1 %d 2 3 4 1\n" % i for i in range(20_000))
    _burst_through_engine(pty, "process", burst, lambda h, url: _async_flag(h._worker.pid, url))


def _async_flag(pid: int, path: str) -> bool:
    """Whether process `pid` has `path` open with O_ASYNC (its /proc fdinfo flags, octal)."""
    fds = f"/proc/{pid}/fd"
    for name in os.listdir(fds):
        with contextlib.suppress(OSError):
            if os.readlink(f"{fds}/{name}") == path:
                with open(f"/proc/{pid}/fdinfo/{name}") as info:
                    flags = next(line for line in info if line.startswith("flags:"))
                if int(flags.split()[1], 8) & os.O_ASYNC:
                    return True
    return False


@needs_sigio
def test_a_port_opener_thread_takes_no_sigio(monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the engine's thread may take SIGIO: an open runs in a thread of its own, whose
    system calls a port just given O_ASYNC (owned by the process for a moment) must not
    interrupt."""
    import signal

    from creature_tui.errors import PortNotFoundError
    from creature_tui.session import opener as opener_module

    masks: list[set[int]] = []

    def fake_open(url: str) -> object:
        masks.append(set(signal.pthread_sigmask(signal.SIG_BLOCK, [])))
        raise PortNotFoundError(f"{url}: no such port")

    monkeypatch.setattr(opener_module, "open_port", fake_open)
    opener = opener_module.PortOpener()
    try:
        opener.start("A", "/dev/ttyNOPE", None, True)
        wait_until(lambda: bool(masks), timeout=5.0)
        assert signal.SIGIO in masks[0]
        assert signal.SIGIO not in signal.pthread_sigmask(signal.SIG_BLOCK, []), "ours only"
    finally:
        opener.close()


@needs_sigio
def test_what_a_port_received_before_it_was_watched_is_read_at_once(
    signal_waiter: SignalWaiter, pty: tuple[int, int]
) -> None:
    """Bytes that came before O_ASYNC raised no SIGIO (a board answering the engine's first
    bytes, a port reopened under a reused number): the port's first wait does not sleep."""
    board, host = pty
    os.write(board, b"INIT\t4\n")
    time.sleep(0.05)  # in the line discipline before the port is watched
    m = port_on(host)
    start = time.monotonic()
    assert signal_waiter.wait({host: READ | EDGE}, 5.0) == {host: READ}
    assert time.monotonic() - start < 1.0
    assert m.read_buffered() == b"INIT\t4\n"
    signal_waiter.forget(host)  # as the engine does for a reopened port: the same again
    os.write(board, b"READY\t1\n")
    time.sleep(0.05)
    start = time.monotonic()
    assert signal_waiter.wait({host: READ | EDGE}, 5.0) == {host: READ}
    assert time.monotonic() - start < 1.0
    assert m.read_buffered() == b"READY\t1\n"


@needs_sigio
def test_a_port_closes_with_sigio_held_off(signal_waiter: SignalWaiter) -> None:
    """A serial port's close waits for its output to drain; a signal would cut that short
    and what was not sent yet (an ESTOP) would be lost. SIGIO stays pending meanwhile."""
    import signal

    assert signal.SIGIO not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    with signal_waiter.quiet():
        assert signal.SIGIO in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    assert signal.SIGIO not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    other = Waiter()
    with other.quiet():  # the other waits have nothing to hold off
        assert signal.SIGIO not in signal.pthread_sigmask(signal.SIG_BLOCK, [])
    other.close()
