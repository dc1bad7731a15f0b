"""Turning one module's raw chunks into line and message events, in order, losing nothing."""

from __future__ import annotations

from creature_tui.protocol import BadLine, Decoder, limits
from creature_tui.session.events import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    MessageReceived,
)

_IN, _OUT = Direction.IN, Direction.OUT


class Ingest:
    """Per module: lines and their decoded messages, the raw bytes kept for the recorder.

    The splitting (partial lines, `\r\n`, over-long lines) is the Decoder's, through
    `Decoder.feed_lines`: one place decides what a line is.
    """

    __slots__ = ("_decoder", "module")

    def __init__(self, module: str, max_line: int = limits.BOARD_LINE_MAX_BYTES) -> None:
        self.module = module
        self._decoder = Decoder(max_line)

    def received(self, t: float, data: bytes) -> list[Event]:
        """Events for every line `data` completes: LineIO, then the message or bad line."""
        module = self.module
        out: list[Event] = []
        append = out.append
        for raw, decoded in self._decoder.feed_lines(data):
            append(LineIO(module, t, _IN, raw))
            if decoded is None:
                continue
            if isinstance(decoded, BadLine):
                append(BadLineReceived(module, t, decoded))
            else:
                append(MessageReceived(module, t, decoded))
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
