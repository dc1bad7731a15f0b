"""Opening ports off the I/O loop's thread, so a slow open cannot hold up a frame or an ESTOP.

A `socket://` board whose host is down takes seconds to fail, and a device path can block in
the kernel: each open runs in a short-lived thread and hands its result back through a pipe
the loop waits on.
"""

from __future__ import annotations

import contextlib
import os
import queue
import threading
from dataclasses import dataclass

from creature_tui.errors import CreatureError, TransportError
from creature_tui.transport.port import Port


@dataclass(frozen=True, slots=True)
class Opened:
    """How one open ended: a port, or the error that says why not."""

    key: str
    url: str
    port: Port | None = None
    error: TransportError | None = None


class PortOpener:
    """Opens ports in threads; `fileno()` turns readable when a result is waiting.

    A key stays `busy` from `start` until its result has been taken by `results()`, so a
    second open of a port cannot start while the first one's port waits to be picked up.
    """

    def __init__(self) -> None:
        self._r, self._w = os.pipe()
        os.set_blocking(self._r, False)
        self._results: queue.SimpleQueue[Opened] = queue.SimpleQueue()
        self._threads: dict[str, threading.Thread] = {}
        self._busy: set[str] = set()
        self._lock = threading.Lock()
        self._closed = False

    def fileno(self) -> int:
        return self._r

    def busy(self, key: str) -> bool:
        """An open for `key` is under way, or its result has not been taken yet."""
        return key in self._busy

    def start(self, key: str, url: str, serial_number: str | None) -> None:
        """Open `url` (or the device now carrying `serial_number`) in the background."""
        self._busy.add(key)
        thread = threading.Thread(
            target=self._open, args=(key, url, serial_number), name=f"open {key}", daemon=True
        )
        self._threads[key] = thread
        thread.start()

    def results(self) -> list[Opened]:
        """Every open that has ended since the last call."""
        with contextlib.suppress(BlockingIOError):
            os.read(self._r, 4096)
        out: list[Opened] = []
        while True:
            try:
                result = self._results.get_nowait()
            except queue.Empty:
                return out
            self._busy.discard(result.key)
            out.append(result)

    def close(self, timeout: float = 5.0) -> None:
        """Wait for opens under way and close whatever they opened; close the pipe."""
        for thread in self._threads.values():
            thread.join(timeout)
        with self._lock:
            self._closed = True  # an open still under way closes its own port
            for result in self.results():
                if result.port is not None:
                    result.port.close()
            os.close(self._r)
            os.close(self._w)

    def _open(self, key: str, url: str, serial_number: str | None) -> None:
        try:
            result = Opened(key, url, Port.open(url, serial_number))
        except TransportError as err:
            result = Opened(key, url, error=err)
        except CreatureError as err:
            result = Opened(key, url, error=TransportError(str(err)))
        except Exception as err:  # a bug must show as a failed open, not a silent thread
            result = Opened(key, url, error=TransportError(f"{url}: open failed: {err!r}"))
        with self._lock:
            if self._closed:
                if result.port is not None:
                    result.port.close()
                return
            self._results.put(result)
            os.write(self._w, b"x")
