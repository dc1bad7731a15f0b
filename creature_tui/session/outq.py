"""Non-blocking writes to one port: what the kernel cannot take yet waits here, bounded.

A board that stops reading (firmware hung, USB stalled) fills the port's buffer; a
blocking write would then hold the whole engine, and with it every other module's frames
and ESTOP. Here a write never blocks: the rest waits for the descriptor to be writable.
"""

from __future__ import annotations

import os

from creature_tui.errors import LinkLostError
from creature_tui.protocol import limits

PENDING_MAX = 16384  # bytes waiting for one port before it counts as lost (~100 POS frames)


class WriteQueue:
    """Bytes for one descriptor opened non-blocking (pyserial opens ports O_NONBLOCK)."""

    __slots__ = ("fd", "limit", "pending")

    def __init__(self, fd: int, limit: int = PENDING_MAX) -> None:
        self.fd = fd
        self.limit = limit
        self.pending = bytearray()

    @property
    def waiting(self) -> int:
        """How many bytes the port has not taken yet."""
        return len(self.pending)

    def write(self, data: bytes) -> None:
        """Write what the port takes now; keep the rest in order.

        Raises LinkLostError when too much is waiting, OSError when the port failed.
        """
        if self.pending:
            self.pending += data
            self.flush()
        else:
            self.pending += data[self._put(data) :]
        if len(self.pending) > self.limit:
            raise LinkLostError(f"the board is not reading ({len(self.pending)} bytes waiting)")

    def write_first(self, data: bytes) -> None:
        """`data` ahead of everything waiting, which is dropped (ESTOP).

        A line already half written is cut off by the bell first, so the board's parser
        starts clean. Raises OSError when the port failed.
        """
        if self.pending:
            self.pending = bytearray(limits.BELL + data)
            self.flush()
        else:
            self.write(data)

    def flush(self) -> None:
        """Move what waits to the port, as much as it takes. Raises OSError."""
        if self.pending:
            del self.pending[: self._put(bytes(self.pending))]

    def _put(self, data: bytes) -> int:
        try:
            return os.write(self.fd, data)
        except (BlockingIOError, InterruptedError):
            return 0
