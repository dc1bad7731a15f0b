"""Turning one module's raw chunks into line and message events, in order, losing nothing."""

from __future__ import annotations

from creature_tui.protocol import BadLine, BadLineReason, decode_line, limits
from creature_tui.session.events import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    MessageReceived,
)

_IN, _OUT = Direction.IN, Direction.OUT


class Ingest:
    """Per module: split chunks into lines (keeping the raw bytes for the recorder), decode."""

    __slots__ = ("_discarding", "_max", "_partial", "module")

    def __init__(self, module: str, max_line: int = limits.BOARD_LINE_MAX_BYTES) -> None:
        self.module = module
        self._partial = b""
        self._max = max_line
        self._discarding = False

    def received(self, t: float, data: bytes) -> list[Event]:
        """Events for every line `data` completes: LineIO, then the message or bad line."""
        module = self.module
        out: list[Event] = []
        lines = (self._partial + data).split(b"\n")
        tail = lines.pop()
        if self._discarding and lines:
            self._discarding = False
            lines = lines[1:]
        for line in lines:
            out.append(LineIO(module, t, _IN, line))
            if len(line) > self._max:
                bad = BadLine(line[: self._max], BadLineReason.TOO_LONG, f"over {self._max} bytes")
                out.append(BadLineReceived(module, t, bad))
                continue
            msg = decode_line(line)
            if msg is None:
                continue
            if isinstance(msg, BadLine):
                out.append(BadLineReceived(module, t, msg))
            else:
                out.append(MessageReceived(module, t, msg))
        if self._discarding:
            tail = b""
        elif len(tail) > self._max:
            out.append(LineIO(module, t, _IN, tail))
            bad = BadLine(tail[: self._max], BadLineReason.TOO_LONG, f"over {self._max} bytes")
            out.append(BadLineReceived(module, t, bad))
            self._discarding, tail = True, b""
        self._partial = tail
        return out

    def sent(self, t: float, data: bytes) -> list[Event]:
        """LineIO events for what the host wrote (a bell is a line of its own)."""
        module = self.module
        out: list[Event] = []
        if data.startswith(limits.BELL):
            out.append(LineIO(module, t, _OUT, limits.BELL))
            data = data[1:]
        out.extend(LineIO(module, t, _OUT, line) for line in data.split(b"\n") if line)
        return out
