"""Opening ports off the engine's thread, so a slow open cannot hold up a frame or an ESTOP.

A `socket://` or `rfc2217://` board whose host is down takes seconds to fail (pyserial's
connect timeout); a device path can block in the kernel. Each open runs in a short-lived
thread and hands its result back through a pipe the engine selects on. The thread blocks
SIGIO: the engine's ports wake the engine's own thread with it (session/waiter.py), and an
open's system calls must not be interrupted by a port that has just been given O_ASYNC.
"""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import threading
from dataclasses import dataclass
from typing import Any

import serial

from creature_tui.errors import CreatureError
from creature_tui.transport.ports import device_with_serial, open_port, serial_number_of


@dataclass(frozen=True, slots=True)
class Opened:
    """How one open ended: a port, or the one-line error and its kind."""

    key: str
    url: str
    port: Any = None
    error: str = ""
    kind: str = ""  # the error's class name (PortNotFoundError, ...)
    serial: str | None = None  # the USB serial number, looked up on a first open


class PortOpener:
    """Opens ports in threads; `fileno()` turns readable when a result is waiting."""

    def __init__(self) -> None:
        self._r, self._w = os.pipe()
        os.set_blocking(self._r, False)
        self._results: queue.SimpleQueue[Opened] = queue.SimpleQueue()
        self._threads: dict[str, threading.Thread] = {}
        self._lock = threading.Lock()
        self._closed = False

    def fileno(self) -> int:
        return self._r

    def busy(self, key: str) -> bool:
        """An open for `key` is under way."""
        thread = self._threads.get(key)
        return thread is not None and thread.is_alive()

    def start(self, key: str, url: str, serial_number: str | None, first: bool) -> None:
        """Open `url` (or the device now carrying `serial_number`) in the background."""
        args = (key, url, serial_number, first)
        thread = threading.Thread(target=self._open, args=args, name=f"open {key}", daemon=True)
        self._threads[key] = thread
        thread.start()

    def results(self) -> list[Opened]:
        """Every open that has ended since the last call."""
        with contextlib.suppress(BlockingIOError):
            os.read(self._r, 4096)
        out = []
        while True:
            try:
                out.append(self._results.get_nowait())
            except queue.Empty:
                return out

    def close(self, timeout: float = 5.0) -> None:
        """Wait for opens under way and close whatever they opened; close the pipe."""
        for thread in self._threads.values():
            thread.join(timeout)
        with self._lock:
            self._closed = True  # an open still under way closes its own port
            for result in self.results():
                close_quietly(result.port)
            os.close(self._r)
            os.close(self._w)

    def _open(self, key: str, url: str, serial_number: str | None, first: bool) -> None:
        if hasattr(signal, "SIGIO") and hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGIO})  # the engine's alone
        if serial_number and not first:
            # a board that reset or was replugged may come back under another device name
            url = device_with_serial(serial_number) or url
        try:
            port = open_port(url)
            result = Opened(key, url, port, serial=_serial_of(url) if first else None)
        except CreatureError as err:
            result = Opened(key, url, error=str(err), kind=type(err).__name__)
        except Exception as err:  # a bug must show as a failed open, not a silent thread
            result = Opened(key, url, error=f"{url}: open failed: {err!r}", kind="TransportError")
        with self._lock:
            if self._closed:
                close_quietly(result.port)
                return
            self._results.put(result)
            os.write(self._w, b"x")


def _serial_of(url: str) -> str | None:
    if "://" in url:
        return None
    try:
        return serial_number_of(url)
    except Exception:  # no serial number is no reason to drop a port that opened
        return None


def close_quietly(port: Any) -> None:
    """Close a port, ignoring errors: it is being dropped anyway."""
    if port is not None:
        with contextlib.suppress(serial.SerialException, OSError):
            port.close()
