"""The firmware's input side: bell, line limits, strtok fields, truncation and the checksum."""

from __future__ import annotations

import re
from dataclasses import dataclass

from creature_tui.protocol import limits

_TOKEN = re.compile(rb"[^\t]+")
_ATOI = re.compile(r"\s*([+-]?\d+)")


def atoi(text: str) -> int:
    """C's atoi: leading blanks, a sign and digits; anything else stops it; no digits -> 0."""
    m = _ATOI.match(text)
    return int(m.group(1)) if m else 0


def printable(raw: bytes) -> str:
    """A line as the firmware would print it back: ASCII kept, anything else as `?`."""
    return "".join(chr(b) if 32 <= b < 127 or b == 9 else "?" for b in raw)


@dataclass(frozen=True, slots=True)
class BellReceived:
    """A 0x07 arrived: the partial line was dropped."""


@dataclass(frozen=True, slots=True)
class OverlongLine:
    """A line over 255 characters ended: it was discarded whole."""

    length: int


@dataclass(frozen=True, slots=True)
class BlankLine:
    """An empty line (or a lone `\\r`)."""


@dataclass(frozen=True, slots=True)
class CompleteLine:
    """A line within the limits, without its `\\n` / `\\r\\n`."""

    raw: bytes


InputEvent = BellReceived | OverlongLine | BlankLine | CompleteLine


class LineReader:
    """Splits the byte stream into the firmware's input events (bell, over-long, blank, line)."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._length = 0  # characters of the current line, kept even past the limit

    def reset(self) -> None:
        self._buf.clear()
        self._length = 0

    def feed(self, data: bytes) -> list[InputEvent]:
        events: list[InputEvent] = []
        start = 0
        for i, byte in enumerate(data):
            if byte == limits.FLUSH_BYTE:
                self.reset()
                events.append(BellReceived())
                start = i + 1
            elif byte == 0x0A:
                self._take(data[start:i])
                events.append(self._finish())
                start = i + 1
        self._take(data[start:])
        return events

    def _take(self, chunk: bytes) -> None:
        # Keep one byte past the limit so a 255-character line plus `\r` still fits.
        room = limits.LINE_MAX_CHARS + 1 - len(self._buf)
        if room > 0:
            self._buf += chunk[:room]
        self._length += len(chunk)

    def _finish(self) -> InputEvent:
        raw, length = bytes(self._buf), self._length
        self.reset()
        if raw.endswith(b"\r") and length == len(raw):
            raw, length = raw[:-1], length - 1
        if length > limits.LINE_MAX_CHARS:
            return OverlongLine(length)
        if not raw:
            return BlankLine()
        return CompleteLine(raw)


@dataclass(frozen=True, slots=True)
class Fields:
    """A line whose checksum matched: its type and data fields, as the firmware sees them."""

    kind: str
    data: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class ChecksumMismatch:
    """The number after the first space of the last field is not the body's sum."""

    expected: int
    calculated: int


@dataclass(frozen=True, slots=True)
class Unparseable:
    """No checksum field could be found."""


Parsed = Fields | ChecksumMismatch | Unparseable


def split_fields(raw: bytes) -> Parsed:
    """Tokenise like the firmware: strtok on tabs, at most 29 fields, each cut at 39 chars."""
    raw = raw.split(b"\0", 1)[0]  # a C string ends at its first NUL: the rest is unseen
    matches = list(_TOKEN.finditer(raw))[: limits.MAX_FIELDS]
    if len(matches) < 2:
        return Unparseable()
    tokens = [m.group().decode("latin-1")[: limits.FIELD_MAX_CHARS] for m in matches]
    last = tokens[-1]
    if " " not in last:
        return Unparseable()
    expected = atoi(last.split(" ", 1)[1])
    calculated = sum(raw[: matches[-1].start() - 1]) % limits.CHECKSUM_MODULUS
    if expected != calculated:
        return ChecksumMismatch(expected, calculated)
    return Fields(tokens[0][: limits.TYPE_MAX_CHARS], tuple(tokens[1:-1]))
