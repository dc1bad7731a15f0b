"""Turning one module's raw chunks into line and message events, in order, losing nothing."""

from __future__ import annotations

from collections.abc import Callable

from creature_tui.protocol import BadLine, Decoder, limits
from creature_tui.session.events import (
    BadLineReceived,
    Direction,
    Event,
    LineIO,
    MessageReceived,
)

_IN, _OUT = Direction.IN, Direction.OUT


class LineCounts:
    """Lines and bytes (each line with its newline) one module's Ingest saw, both ways.

    Kept whether or not LineIO events are built, so the counts need no event per line.
    Written on the dispatch thread only; plain ints, so any thread may read them.
    """

    __slots__ = ("bytes_in", "bytes_out", "lines_in", "lines_out")

    def __init__(self) -> None:
        self.lines_in = 0
        self.bytes_in = 0
        self.lines_out = 0
        self.bytes_out = 0


class Ingest:
    """Per module: lines and their decoded messages, the raw bytes kept for the recorder.

    The splitting (partial lines, `\r\n`, over-long lines) is the Decoder's, through
    `Decoder.feed_lines`: one place decides what a line is.
    """

    __slots__ = ("_decoder", "counts", "module")

    def __init__(self, module: str, max_line: int = limits.BOARD_LINE_MAX_BYTES) -> None:
        self.module = module
        self._decoder = Decoder(max_line)
        self.counts = LineCounts()

    def received(self, t: float, data: bytes) -> list[Event]:
        """Events for every line `data` completes: LineIO, then the message or bad line."""
        out: list[Event] = []
        self.dispatch(t, data, out.append, lines=True)
        return out

    def dispatch(self, t: float, data: bytes, emit: Callable[[Event], None], lines: bool) -> None:
        """`emit` each line's events as `received` lists them; LineIO only when `lines`.

        Each line is counted before its events go out, so a listener that reads `counts`
        while handling a message sees that message's line counted and no later one.
        """
        module, counts = self.module, self.counts
        n, size = counts.lines_in, counts.bytes_in
        for raw, decoded in self._decoder.feed_lines(data):
            n += 1
            size += len(raw) + 1
            counts.lines_in, counts.bytes_in = n, size
            if lines:
                emit(LineIO(module, t, _IN, raw))
            if decoded is None:
                continue
            if isinstance(decoded, BadLine):
                emit(BadLineReceived(module, t, decoded))
            else:
                emit(MessageReceived(module, t, decoded))

    def sent(self, t: float, data: bytes) -> list[Event]:
        """LineIO events for what the host wrote (a bell is a line of its own)."""
        module = self.module
        out: list[Event] = []
        if data.startswith(limits.BELL):
            out.append(LineIO(module, t, _OUT, limits.BELL))
            data = data[1:]
        out.extend(LineIO(module, t, _OUT, line) for line in data.split(b"\n") if line)
        counts = self.counts
        counts.lines_out += len(out)
        counts.bytes_out += sum(len(e.raw) + 1 for e in out if isinstance(e, LineIO))
        return out
