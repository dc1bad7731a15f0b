"""One module's port as the engine drives it: its link, descriptor, write queue and retries."""

from __future__ import annotations

import contextlib
import os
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
        self.partial = b""
        self.attempts = 0
        self.serial = self.serial or result.serial
        self.ever_opened = True

    def close(self) -> None:
        if self.port is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                self.port.close()
        self.port, self.fd, self.queue, self.held = None, None, None, False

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
