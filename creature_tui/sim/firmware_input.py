"""The firmware's input side: bell, line limits, strtok fields, stringToU16 and the checksum."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from creature_tui.protocol import limits

Say = Callable[[str, str], None]  # (level letter, message): one firmware log line
_TOKEN = re.compile(rb"[^\t]+")
_DIGITS = {10: re.compile(r"[+-]?[0-9]+"), 16: re.compile(r"[+-]?(0[xX])?[0-9a-fA-F]+")}
U16_MAX = 65535


def to_u16(text: str, say: Say) -> int:
    """The firmware's stringToU16: strtoul (base 16 after `0x`), trailing junk ignored.

    No digits, a negative number (strtoul wraps it) or a value over 65535 gives 0 and a
    warning, as on the board.
    """
    s = text.lstrip(" \t\n\r\f\v")
    if not s:
        return 0
    base = 16 if s[:2] in ("0x", "0X") else 10
    m = _DIGITS[base].match(s)
    value = -1 if m is None else int(m.group(), base)
    if m is None or value < 0 or value > U16_MAX:
        say("W", f'Failed to convert string to u16: "{s}"')
        return 0
    return value


@dataclass(frozen=True, slots=True)
class BellReceived:
    """A 0x07 arrived: the partial line was dropped."""


@dataclass(frozen=True, slots=True)
class OverlongLine:
    """A line over 255 characters (a trailing `\\r` counts) ended: it was discarded whole."""

    length: int


@dataclass(frozen=True, slots=True)
class BlankLine:
    """A `\\n` with nothing before it (a lone `\\r` is not blank: it fails to parse)."""


@dataclass(frozen=True, slots=True)
class CompleteLine:
    """A line within the limits, without its `\\n`; a `\\r` before it is kept, as on the board."""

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
        room = limits.LINE_MAX_CHARS - len(self._buf)
        if room > 0:
            self._buf += chunk[:room]
        self._length += len(chunk)

    def _finish(self) -> InputEvent:
        raw, length = bytes(self._buf), self._length
        self.reset()
        if length > limits.LINE_MAX_CHARS:
            return OverlongLine(length)
        if not raw:
            return BlankLine()
        return CompleteLine(raw)


@dataclass(frozen=True, slots=True)
class Fields:
    """A line whose checksum matched: its type and fields as the firmware sees them.

    `tokens` holds every field after the type, the checksum field last: a handler that
    reads past its data (PING without a time) reads the checksum field, as on the board.
    """

    kind: str
    tokens: tuple[str, ...]

    @property
    def data(self) -> tuple[str, ...]:
        return self.tokens[:-1]


@dataclass(frozen=True, slots=True)
class ChecksumMismatch:
    """The number after the first space of the last field is not the body's sum."""

    expected: int
    calculated: int


@dataclass(frozen=True, slots=True)
class Unparseable:
    """Fewer than two fields, or no number after a space in the last one."""


Parsed = Fields | ChecksumMismatch | Unparseable


def c_string(raw: bytes) -> bytes:
    """What C sees of a buffer: everything before its first NUL."""
    return raw.split(b"\0", 1)[0]


def text(raw: bytes) -> str:
    """Host bytes as a str that encodes back to the same bytes (latin-1)."""
    return raw.decode("latin-1")


def split_fields(raw: bytes, say: Say) -> Parsed:
    """Tokenise like the firmware: strtok on tabs, at most 29 fields, each cut at 39 chars.

    The expected checksum is read from the last field kept; the sum runs over everything
    before the line's last tab (so a line of more than 29 fields fails its checksum).
    """
    raw = c_string(raw)
    matches = list(_TOKEN.finditer(raw))[: limits.MAX_FIELDS]
    if len(matches) < 2:
        say("W", f"not enough tokens in message: {text(raw)}")
        return Unparseable()
    tokens = [text(m.group())[: limits.FIELD_MAX_CHARS] for m in matches]
    _, space, number = tokens[-1].partition(" ")
    if not space or not number:
        return Unparseable()
    expected = to_u16(number, say)
    calculated = sum(raw[: raw.rindex(b"\t")]) % limits.CHECKSUM_MODULUS
    if expected != calculated:
        return ChecksumMismatch(expected, calculated)
    return Fields(tokens[0][: limits.TYPE_MAX_CHARS], tuple(tokens[1:]))
