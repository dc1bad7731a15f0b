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
which does not wait either) and marks the port pending while more is left. The control
pipes, with the epoll descriptor, are in a plain `select()`. Elsewhere (macOS, BSD) it is
`select()` over everything, as before. A port that is not a tty (`socket://`) has no line
discipline to wait for: it stays in the `select()`, level-triggered, where its end of file
is a plain read of b"".

Left to do: polling the epoll descriptor still polls each tty on epoll's ready list, and a
tty whose bytes were read after its last wake-up is polled there with no input (so, now and
then, the same wait). Only a wait that never polls a tty removes it; see BENCHMARKS.md.
"""

from __future__ import annotations

import contextlib
import select
from dataclasses import dataclass, field

READ = 1
WRITE = 2
EDGE = 4  # a port: edge-triggered where the platform allows it
HUP = 8  # in results: the descriptor hung up or failed

_HAS_EPOLL = hasattr(select, "epoll")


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
