"""One module's port as the engine drives it: its link, descriptor, write queue and retries."""

from __future__ import annotations

import contextlib
import fcntl
import os
import struct
import termios
from dataclasses import dataclass
from typing import Any

import serial

from creature_tui.errors import LinkLostError
from creature_tui.protocol import limits
from creature_tui.session.link import ModuleLink
from creature_tui.session.opener import Opened
from creature_tui.session.outq import WriteQueue

READ_MAX = 16384  # bytes per read: bounds how long one read can delay a frame


@dataclass(slots=True)
class ModulePort:
    """The engine's state for one module; LinkLostError means the engine must reconnect."""

    link: ModuleLink
    partial: bytes = b""
    port: Any = None
    fd: int | None = None
    retry_at: float = 0.0
    attempts: int = 0
    wanted: bool = True  # the operator wants it connected
    ever_opened: bool = False
    serial: str | None = None  # USB serial number seen at the first open, to find it again
    queue: WriteQueue | None = None  # non-blocking writes, for ports with a descriptor
    held: bool = False  # frames are being held back: the port has not taken the last ones
    # Edge-triggered waits (session/waiter.py): bytes are left in the line discipline, or
    # the port hung up, so it is read again without waiting for another edge.
    pending: bool = False
    hung_up: bool = False
    tty: bool = False  # a terminal device: only these are waited on edge-triggered

    @property
    def module(self) -> str:
        return self.link.plan.module

    @property
    def backed_up(self) -> bool:
        """The port has not taken everything written to it yet."""
        return self.queue is not None and self.queue.waiting > 0

    def attach(self, result: Opened) -> None:
        """Take the port an open produced."""
        self.port = result.port
        try:
            self.fd = self.port.fileno()
        except (AttributeError, NotImplementedError, OSError, serial.SerialException):
            self.fd = None  # a URL without a descriptor: polled
        self.queue = WriteQueue(self.fd) if self.fd is not None else None
        # A socket:// port has a descriptor too, but no line discipline to wait for: it
        # stays level-triggered, and its end of file is a plain read of b"".
        self.tty = self.fd is not None and os.isatty(self.fd)
        self.partial = b""
        self.pending = self.hung_up = False
        self.attempts = 0
        self.serial = self.serial or result.serial
        self.ever_opened = True

    def close(self) -> None:
        if self.port is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                self.port.close()
        self.port, self.fd, self.queue, self.held = None, None, None, False
        self.pending = self.hung_up = self.tty = False

    def write(self, data: bytes, first: bool = False) -> None:
        """Queue `data` without blocking (`first`: ahead of what waits). Raises LinkLostError."""
        try:
            if self.queue is None:
                self.port.write(data)  # a URL without a descriptor: pyserial's own write
            elif first:
                self.queue.write_first(data)
            else:
                self.queue.write(data)
        except (serial.SerialException, OSError, LinkLostError) as err:
            raise LinkLostError(f"write failed: {err}") from err

    def flush(self) -> None:
        """Move waiting bytes to the port. Raises LinkLostError."""
        if self.queue is not None:
            try:
                self.queue.flush()
            except OSError as err:
                raise LinkLostError(f"write failed: {err}") from err

    def read(self) -> bytes:
        """What the port has (b"" if nothing yet). Raises LinkLostError, also at end of file."""
        try:
            if self.fd is None:
                return bytes(self.port.read(self.port.in_waiting or 1))
            data = os.read(self.fd, READ_MAX)
        except (serial.SerialException, OSError) as err:
            raise LinkLostError(str(err)) from err
        if not data:
            raise LinkLostError("the port closed")
        return data

    def read_buffered(self) -> bytes:
        """What the line discipline holds now (b"" if nothing), for edge-triggered waits.

        Asks TIOCINQ first: a read of a tty with nothing buffered would, like its poll, wait
        for the kernel's receive worker (TIOCINQ waits at most, for microseconds, for one
        that is copying bytes in). Sets `pending` while more is left. Raises
        LinkLostError, also once a hung-up port has nothing left."""
        assert self.fd is not None
        try:
            buffered = struct.unpack("i", fcntl.ioctl(self.fd, termios.FIONREAD, b"\0" * 4))[0]
        except OSError as err:
            raise LinkLostError(str(err)) from err
        if buffered <= 0 and not self.hung_up:
            self.pending = False
            return b""
        try:
            data = os.read(self.fd, min(max(buffered, 1), READ_MAX))
        except OSError as err:
            raise LinkLostError(str(err)) from err
        if not data:
            raise LinkLostError("the port closed")
        self.pending = self.hung_up or buffered > len(data)
        return data

    def handshake_lines(self, data: bytes, kinds: tuple[bytes, ...]) -> list[bytes]:
        """The complete lines `data` finishes that start with one of `kinds`; an over-long
        partial line is dropped. Under a flood almost no chunk holds one: a scan of the
        chunk per kind, in C, then spares the engine splitting every line of it."""
        buf = self.partial + data
        end = buf.rfind(b"\n")
        head, self.partial = (b"", buf) if end < 0 else (buf[:end], buf[end + 1 :])
        if len(self.partial) > limits.BOARD_LINE_MAX_BYTES:
            self.partial = b""  # the session reports it; the engine only needs handshakes
        if not any(kind in head for kind in kinds):
            return []
        return [line for line in head.split(b"\n") if line.startswith(kinds)]

    def schedule_retry(self, now: float, backoff: tuple[float, ...], reconnect: bool) -> None:
        self.retry_at = now + backoff[min(self.attempts, len(backoff) - 1)]
        self.attempts += 1
        if not reconnect:
            self.wanted = False
