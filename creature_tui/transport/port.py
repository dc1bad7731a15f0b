"""One open board port: chunked reads, non-blocking bounded writes, and ESTOP ahead of the rest."""

from __future__ import annotations

import contextlib
import fcntl
import os
import struct
import termios
from typing import Any

import serial

from creature_tui.errors import LinkLostError
from creature_tui.protocol import limits
from creature_tui.transport.ports import device_with_serial, open_port, serial_number_of

READ_MAX = 16384  # bytes per read: bounds how long one read can delay a frame
WRITE_MAX = 16384  # bytes waiting for a port before it counts as lost (~100 POS frames)


class Port:
    """A board's port for a single-threaded I/O loop; every failure is a LinkLostError.

    Writes never block: a board that stops reading would otherwise hold the loop, and with
    it every other module's frames and ESTOP. What the port cannot take yet waits here, up to
    WRITE_MAX bytes; `backed_up` tells the loop to send no more frames until it drains.
    """

    def __init__(self, serial_port: Any, url: str, serial_number: str | None = None) -> None:
        self.url = url
        self.serial_number = serial_number
        self._port = serial_port
        self._waiting = bytearray()
        try:
            self.fd: int | None = serial_port.fileno()
        except (AttributeError, NotImplementedError, OSError, serial.SerialException):
            self.fd = None  # a URL without a descriptor (loop://): the loop polls it
        self.tty = self.fd is not None and os.isatty(self.fd)

    @classmethod
    def open(cls, url: str, serial_number: str | None = None) -> Port:
        """Open `url`, or the device that now carries `serial_number` (a board that was
        replugged may come back under another name). Raises the TransportError subclasses
        of `open_port`."""
        if serial_number:
            url = device_with_serial(serial_number) or url
        port = open_port(url)
        if serial_number is None and "://" not in url:
            with contextlib.suppress(Exception):  # no serial number is no reason to fail
                serial_number = serial_number_of(url)
        return cls(port, url, serial_number)

    @property
    def backed_up(self) -> bool:
        """The port has not taken everything written to it yet."""
        return bool(self._waiting)

    def unsent(self) -> int:
        """Bytes written but not yet on their way to the board: ours, and for a tty the
        kernel's (TIOCOUTQ; a USB port's pending transfers). 0 where it cannot be known."""
        kernel = 0
        if self.tty and self.fd is not None:
            with contextlib.suppress(OSError):
                kernel = _unsent(self.fd)
        return len(self._waiting) + kernel

    def read(self) -> bytes:
        """What the port has now (b"" if nothing). Raises LinkLostError, also at end of file."""
        try:
            if self.fd is None:
                return bytes(self._port.read(self._port.in_waiting or 1))
            data = os.read(self.fd, READ_MAX)
        except BlockingIOError:
            return b""
        except (serial.SerialException, OSError) as err:
            raise LinkLostError(str(err)) from err
        if not data:
            raise LinkLostError("the port closed")
        return data

    def write(self, data: bytes) -> None:
        """Write what the port takes now and keep the rest, in order. Raises LinkLostError."""
        if self._waiting:
            self._waiting += data
            self.flush()
        else:
            self._waiting += data[self._put(data) :]
        if len(self._waiting) > WRITE_MAX:
            raise LinkLostError(f"the board is not reading ({len(self._waiting)} bytes waiting)")

    def write_first(self, data: bytes) -> bytes:
        """`data` (ESTOP) as the next thing the board reads: output it has not taken yet is
        discarded, in our queue and, for a tty, in the kernel's (a wedged board would
        otherwise read seconds of stale frames first). A bell goes before it where a line
        may have been cut in half, so that line does not swallow it. Returns what it wrote.
        Raises LinkLostError."""
        # A tty's flush may cut a line anywhere, and says nothing of it: the bell always.
        discarded = bool(self._waiting) or self.tty
        self._waiting.clear()
        if self.tty and self.fd is not None:
            with contextlib.suppress(termios.error, OSError):
                termios.tcflush(self.fd, termios.TCOFLUSH)
        data = limits.BELL + data if discarded else data
        self.write(data)
        return data

    def flush(self) -> None:
        """Move what waits to the port, as much as it takes. Raises LinkLostError."""
        if self._waiting:
            del self._waiting[: self._put(bytes(self._waiting))]

    def _put(self, data: bytes) -> int:
        try:
            if self.fd is None:
                return int(self._port.write(data) or 0)
            return os.write(self.fd, data)
        except (BlockingIOError, InterruptedError):
            return 0
        except (serial.SerialException, OSError) as err:
            raise LinkLostError(f"write failed: {err}") from err

    def power_cycle_simulated(self) -> bool:
        """Power-cycle the simulated board behind a `sim://` port; False for any other port."""
        board = getattr(self._port, "sim_board", None) if self.url.startswith("sim://") else None
        cycle = getattr(board, "power_cycle", None)
        if cycle is None:
            return False
        cycle()
        return True

    def close(self) -> None:
        """Close the port; errors are ignored, it is being dropped anyway."""
        self._waiting.clear()
        with contextlib.suppress(serial.SerialException, OSError):
            self._port.close()


def _unsent(fd: int) -> int:
    """Bytes the kernel still holds for the board (TIOCOUTQ)."""
    return int(struct.unpack("i", fcntl.ioctl(fd, termios.TIOCOUTQ, b"\0" * 4))[0])
