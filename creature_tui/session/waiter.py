"""The engine's wait for its descriptors, without ever asking a tty whether it has input.

Linux's tty layer answers `poll()` (and so `select()`) on a port with no input buffered by
first waiting for the kernel worker that moves received bytes into the line discipline
(`n_tty_poll` calls `tty_buffer_flush_work`). That worker runs at normal priority, so under
a line flood, with a busy console beside it, a `select()` over the port could return
milliseconds after its own timeout: the engine, however high its priority, waited for it.

So on Linux the engine's tty ports sit in an epoll set, edge-triggered: epoll then polls a port
only when the line discipline has just woken its readers with new bytes (input is there,
nothing to wait for), or once when the port is added or its mask changes. Readiness is an
edge: the engine reads what is buffered (`ModulePort.read_buffered`, sized by TIOCINQ,
which never waits for the worker to be scheduled, only, for microseconds, for one that is
copying bytes in: it takes the termios lock the worker holds meanwhile) and marks the port
pending while more is left. The control pipes, with the epoll descriptor, are in a plain
`select()`. Elsewhere (macOS, BSD) it is
`select()` over everything, as before. A port that is not a tty (`socket://`) has no line
discipline to wait for: it stays in the `select()`, level-triggered, where its end of file
is a plain read of b"".

Polling the epoll descriptor still polls each tty on epoll's ready list, though, and a tty
whose bytes were read after its last wake-up is polled there with no input (so, now and then,
the same wait). The engine's own process (the console's) therefore waits with no tty in any
poll at all (`SignalWaiter`): each tty is opened for SIGIO (O_ASYNC), sent to the engine's
thread alone (F_SETOWN_EX), and Python's C-level handler writes the signal into a wake-up
pipe (`signal.set_wakeup_fd`) that sits in the `select()` with the control pipes. The line
discipline raises SIGIO where it wakes its readers, so the wake-up comes as early as epoll's;
and since every tty is read (by TIOCINQ) after every wake-up, a signal only makes a wake-up
early, and one that came to nothing costs nothing; a port's first wait does not sleep (what
it received before O_ASYNC raised no signal). A hang-up raises no SIGIO: a hung-up tty
answers TIOCINQ with EIO at the next wake-up (the engine wakes at least at every frame
deadline, so within 20 ms). The engine closes a port with SIGIO held off (`quiet`), and
ends by closing the waiter first. Taking SIGIO needs the process's main thread (Python
delivers signals there), so a thread engine keeps epoll. `CREATURE_TUI_ENGINE_WAIT=epoll` (or
`select`) turns it off.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import select
import signal
import struct
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

READ = 1
WRITE = 2
EDGE = 4  # a port: edge-triggered where the platform allows it
HUP = 8  # in results: the descriptor hung up or failed

_HAS_EPOLL = hasattr(select, "epoll")
_HAS_SIGIO = sys.platform.startswith("linux") and hasattr(signal, "SIGIO")
WAIT_ENV = "CREATURE_TUI_ENGINE_WAIT"  # "signal", "epoll" or "select": the best there is if unset
# fcntl's F_SETOWN_EX and F_OWNER_TID (Linux), which Python 3.11's fcntl does not name.
_F_SETOWN_EX, _F_OWNER_TID = 15, 0
# While a port is backed up its room to write is tried this often: asking a tty's poll
# whether it can take more would wait for its receive worker just as asking about input.
WRITE_RETRY_S = 0.002


class PortWaiter(Protocol):
    """What the engine needs of a wait (Waiter, SignalWaiter)."""

    @property
    def edge_triggered(self) -> bool: ...

    def wait(self, wanted: dict[int, int], timeout: float) -> dict[int, int]: ...

    def forget(self, fd: int) -> None: ...

    def quiet(self) -> contextlib.AbstractContextManager[None]: ...

    def close(self) -> None: ...


def make_waiter(signals: bool) -> PortWaiter:
    """The engine's wait: `signals` where the engine owns its process (a SignalWaiter needs
    the main thread), else epoll, else select; `CREATURE_TUI_ENGINE_WAIT` may ask for less."""
    asked = os.environ.get(WAIT_ENV, "").strip().lower()
    if signals and asked in ("", "signal") and _HAS_SIGIO:
        with contextlib.suppress(ValueError, OSError):  # not the main thread, after all
            return SignalWaiter()
    return Waiter(use_epoll=_HAS_EPOLL and asked != "select")


@dataclass(slots=True)
class Waiter:
    """Waits on a set of descriptors, each with a mask of READ, WRITE and EDGE."""

    use_epoll: bool = _HAS_EPOLL
    _epoll: select.epoll | None = None
    _registered: dict[int, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.use_epoll:
            self._epoll = select.epoll()

    @property
    def edge_triggered(self) -> bool:
        """Ports report readiness once per arrival: the caller must keep track of what is left."""
        return self._epoll is not None

    def wait(self, wanted: dict[int, int], timeout: float) -> dict[int, int]:
        """Until one of `wanted` is ready or `timeout` seconds pass: {fd: READ|WRITE|HUP}.

        With epoll, the ports (EDGE) sit in the epoll set and everything else, with the epoll
        descriptor itself, in a `select()`: its timeout keeps microseconds (epoll's own has
        whole milliseconds in Python 3.11, rounded up: frames would leave up to 1 ms late).
        Polling an epoll descriptor asks only the ports it has just seen woken."""
        if self._epoll is None:
            return _select(wanted, timeout)
        ports = {fd: mask for fd, mask in wanted.items() if mask & EDGE}
        self._sync(ports)
        rest = {fd: mask for fd, mask in wanted.items() if not mask & EDGE}
        if ports:
            rest[self._epoll.fileno()] = READ
        out = _select(rest, timeout)
        if out.pop(self._epoll.fileno(), 0):
            for fd, events in self._epoll.poll(0):
                mask = READ if events & select.EPOLLIN else 0
                mask |= WRITE if events & select.EPOLLOUT else 0
                mask |= HUP if events & (select.EPOLLHUP | select.EPOLLERR) else 0
                out[fd] = out.get(fd, 0) | mask
        return out

    def _sync(self, wanted: dict[int, int]) -> None:
        """Bring the epoll set in line with `wanted` (the ports). A port is registered again,
        and so polled once, only when its mask changes: it opens, or starts or stops backing
        up."""
        assert self._epoll is not None
        for fd in [fd for fd in self._registered if fd not in wanted]:
            self._forget(fd)
        for fd, mask in wanted.items():
            have = self._registered.get(fd)
            if have == mask:
                continue
            events = select.EPOLLIN if mask & READ else 0
            events |= select.EPOLLOUT if mask & WRITE else 0
            events |= select.EPOLLET if mask & EDGE else 0
            try:
                if have is None:
                    self._epoll.register(fd, events)
                else:
                    self._epoll.modify(fd, events)
            except FileNotFoundError:  # closed and reused under us: register it anew
                self._epoll.register(fd, events)
            self._registered[fd] = mask

    def _forget(self, fd: int) -> None:
        assert self._epoll is not None
        del self._registered[fd]
        with contextlib.suppress(OSError, ValueError):  # a closed one has left the set already
            self._epoll.unregister(fd)

    def forget(self, fd: int) -> None:
        """Drop `fd` before it is closed (a closed fd's number may be reused at once)."""
        if self._epoll is not None and fd in self._registered:
            self._forget(fd)

    def quiet(self) -> contextlib.AbstractContextManager[None]:
        """Nothing to hold off here (see SignalWaiter.quiet)."""
        return contextlib.nullcontext()

    def close(self) -> None:
        if self._epoll is not None:
            self._epoll.close()
            self._registered.clear()


def _select(wanted: dict[int, int], timeout: float) -> dict[int, int]:
    readers = [fd for fd, mask in wanted.items() if mask & READ]
    writers = [fd for fd, mask in wanted.items() if mask & WRITE]
    readable, writable, _ = select.select(readers, writers, [], max(timeout, 0.0))
    out: dict[int, int] = {}
    for fd in readable:
        out[fd] = READ
    for fd in writable:
        out[fd] = out.get(fd, 0) | WRITE
    return out


def _no_async(fd: int) -> None:
    """`fd` without O_ASYNC (a closed one has no signals to stop)."""
    with contextlib.suppress(OSError):
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_ASYNC)


def _noop(signum: int, frame: Any) -> None:
    """SIGIO's Python handler: its C half has written the wake-up byte already."""


class SignalWaiter:
    """Waits without ever polling a tty: ttys wake it by SIGIO, through a wake-up pipe.

    The ports (EDGE) are not in the wait. Each is opened for SIGIO, owned by the thread
    that made this waiter (it must be the main thread: Python runs signal handlers there,
    and only there may `set_wakeup_fd` be called), so that the signal interrupts no other
    thread's system calls. Every wait returns every port as READ (and WRITE while it waits
    to write): the caller reads each by TIOCINQ, which finds a hang-up too (EIO).
    """

    edge_triggered = True

    def __init__(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            raise ValueError("a SignalWaiter needs the main thread")
        self._tid = threading.get_native_id()
        self._r, self._w = os.pipe()
        for fd in (self._r, self._w):
            os.set_blocking(fd, False)
        self._ports: dict[int, bool] = {}  # each port: whether it signals (else it is polled)
        self._closed = False
        self._old_handler = signal.signal(signal.SIGIO, _noop)
        try:
            self._old_wakeup = signal.set_wakeup_fd(self._w, warn_on_full_buffer=False)
        except ValueError:
            signal.signal(signal.SIGIO, self._old_handler)
            self._close_pipe()
            raise

    def wait(self, wanted: dict[int, int], timeout: float) -> dict[int, int]:
        """Until a control descriptor or a port's SIGIO, or `timeout`: {fd: READ|WRITE}.

        Descriptors without EDGE (pipes, sockets) are in a `select()` as in Waiter."""
        ports = {fd: mask for fd, mask in wanted.items() if mask & EDGE}
        for fd in [fd for fd in self._ports if fd not in ports]:
            self.forget(fd)
        fresh = [fd for fd in ports if fd not in self._ports]
        for fd in fresh:
            self._own(fd)
        rest = {fd: mask for fd, mask in wanted.items() if not mask & EDGE}
        rest[self._r] = READ
        if fresh:
            timeout = 0.0  # what a new port received before O_ASYNC raised no signal: read it
        elif any(mask & WRITE for mask in ports.values()) or not all(self._ports.values()):
            timeout = min(timeout, WRITE_RETRY_S)
        out = _select(rest, timeout)
        if out.pop(self._r, 0):
            self._drain()  # before the ports are read: a byte that comes later is a new wake-up
        for fd, mask in ports.items():
            out[fd] = out.get(fd, 0) | READ | (mask & WRITE)
        return out

    def _own(self, fd: int) -> None:
        """SIGIO for `fd`, to our thread; a descriptor that refuses it is polled instead."""
        try:
            # O_ASYNC first: a tty takes it as the moment to make the process the owner.
            flags = fcntl.fcntl(fd, fcntl.F_GETFL)
            fcntl.fcntl(fd, fcntl.F_SETFL, flags | os.O_ASYNC)
            fcntl.fcntl(fd, _F_SETOWN_EX, struct.pack("ii", _F_OWNER_TID, self._tid))
        except OSError:
            _no_async(fd)  # not left signalling the whole process
            self._ports[fd] = False
        else:
            self._ports[fd] = True

    def _drain(self) -> None:
        # One read: a byte per signal, and more than 4096 left only makes the next wait
        # return at once.
        with contextlib.suppress(BlockingIOError):
            os.read(self._r, 4096)

    @contextlib.contextmanager
    def quiet(self) -> Iterator[None]:
        """SIGIO held off in this thread (it stays pending). Closing a serial port waits for
        its output to drain, and a signal would cut that wait short: the bytes not yet sent
        (an ESTOP, say) would be thrown away."""
        before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGIO})
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, before)

    def forget(self, fd: int) -> None:
        """Stop the signals of `fd`; before it is closed (its number may be reused at once)."""
        if self._ports.pop(fd, None) is not None:
            _no_async(fd)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for fd in list(self._ports):
            self.forget(fd)
        with contextlib.suppress(ValueError):
            signal.set_wakeup_fd(self._old_wakeup)
        # SIGIO's default ends the process: a port left with O_ASYNC must not do that.
        old = self._old_handler
        signal.signal(signal.SIGIO, signal.SIG_IGN if old in (signal.SIG_DFL, None) else old)
        self._close_pipe()

    def _close_pipe(self) -> None:
        for fd in (self._r, self._w):
            with contextlib.suppress(OSError):
                os.close(fd)
