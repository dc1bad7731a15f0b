"""Board -> host decoding: a streaming decoder that never raises on what the board sends."""

from __future__ import annotations

from creature_tui.protocol import limits
from creature_tui.protocol.board_parsers import decode_reference, decode_stripped
from creature_tui.protocol.fast_parsers import BY_FIRST
from creature_tui.protocol.messages import BadLine, BadLineReason, Decoded
from creature_tui.protocol.speedups import c_decode_block

_TOO_LONG = BadLineReason.TOO_LONG
_by_first = BY_FIRST.get
Lines = list[tuple[bytes, Decoded | None]]


def _decode_text(text: str) -> Decoded | None:
    """One ASCII line without `\\n`, `\\r` or over-long trouble: a fast path, else the reference."""
    # a `CS <n>` field needs checking and stripping: the reference path does that
    if "\tCS " not in text:
        fast = _by_first(text[:1])
        if fast is not None:
            try:
                return fast(text)
            except Exception:  # not on the fast path: the reference decides
                pass
    return decode_stripped(text.encode("ascii"))


def decode_line(raw: bytes) -> Decoded | None:
    """Decode one line (without its `\\n`); None for a blank line. Never raises."""
    try:
        line = raw.decode("ascii")
    except UnicodeDecodeError:
        return decode_reference(raw)
    return _decode_text(line[:-1] if line[-1:] == "\r" else line)


def _fast_block(lines: list[str], out: list[Decoded | None]) -> bool:
    """Append one result per line; True when a line was blank (None appended).

    The lines carry no `\\r`, no `\\tCS ` and none is over-long: the caller made sure once
    per chunk, so the hot loop does not ask per line. (Inlining the LOG parser here, 40%
    of the traffic, saves 5% of a LOG line's instructions, 0.4% of the mixed traffic's:
    not worth a second copy to keep in step.)
    """
    append = out.append
    by_first = _by_first
    blank = False
    for line in lines:
        fast = by_first(line[:1])  # a one-character slice is a cached string: no allocation
        if fast is not None:
            try:
                append(fast(line))
                continue
            except Exception:  # not on the fast path: the reference decides
                pass
        decoded = decode_stripped(line.encode("ascii"))
        append(decoded)
        if decoded is None:
            blank = True
    return blank


class Decoder:
    """Bytes in, in any chunking; messages and BadLine events out, in order.

    Handles `\\n` and `\\r\\n`, non-ASCII bytes, over-long lines, unknown types and
    checksums. A bad line never costs its neighbours; `feed` never raises. `feed_lines`
    gives the same results next to the raw line each came from, for a recorder.
    """

    __slots__ = ("_discarding", "_max", "_partial")

    def __init__(self, max_line_bytes: int = limits.BOARD_LINE_MAX_BYTES) -> None:
        self._partial = b""
        self._max = max_line_bytes
        self._discarding = False

    def feed(self, data: bytes | bytearray | memoryview) -> list[Decoded]:
        """Decode every line completed by `data`; keep the unfinished rest for next time."""
        head, long_tail = self._take(data)
        out: list[Decoded | None] = []
        if head is not None and self._decode_block(head, out):
            out = [d for d in out if d is not None]
        if long_tail is not None:
            out.append(self._too_long(long_tail))
        return out  # type: ignore[return-value]  # the Nones of blank lines are gone

    def feed_lines(self, data: bytes | bytearray | memoryview) -> Lines:
        """Like `feed`, but every line completed by `data` as (raw bytes, its result).

        The raw line lacks its `\\n` (a `\\r` stays); the result is None for a blank line.
        An over-long line comes whole, with its TOO_LONG BadLine; one still unfinished
        comes as far as it got, and the rest of it, when it arrives, not at all.
        """
        head, long_tail = self._take(data)
        pairs: Lines = []
        if head is not None:
            results: list[Decoded | None] = []
            self._decode_block(head, results)
            pairs = list(zip(head.split(b"\n"), results, strict=True))
        if long_tail is not None:
            pairs.append((long_tail, self._too_long(long_tail)))
        return pairs

    def _take(self, data: bytes | bytearray | memoryview) -> tuple[bytes | None, bytes | None]:
        """The splitting, for both feeds: (the complete lines joined by `\\n`, or None when
        `data` completes none; the start of an over-long line that `data` leaves unfinished
        and that is now being discarded, or None)."""
        if type(data) is not bytes:  # a bytearray or memoryview from a reader: own a copy
            data = bytes(data)
        if self._partial:
            data = self._partial + data
        end = data.rfind(b"\n")
        head: bytes | None = None
        if end < 0:
            tail = data
        else:
            head, tail = data[:end], data[end + 1 :]
            if self._discarding:  # the first line is the rest of one already reported
                self._discarding = False
                cut = head.find(b"\n")
                head = None if cut < 0 else head[cut + 1 :]
        self._partial = b""
        if self._discarding:
            return head, None
        if len(tail) > self._max:
            self._discarding = True
            return head, tail
        self._partial = tail
        return head, None

    def _too_long(self, raw: bytes) -> BadLine:
        return BadLine(raw[: self._max], _TOO_LONG, f"over {self._max} bytes")

    def _decode_block(self, head: bytes, out: list[Decoded | None]) -> bool:
        """Append one result per line of `head`; True when a line was blank."""
        try:
            text = head.decode("ascii")
        except UnicodeDecodeError:
            return self._decode_bytes(head.split(b"\n"), out)
        if c_decode_block is not None:  # it sends the odd lines to _careful_line itself
            return c_decode_block(text, out, self._careful_line, self._max)
        limit = self._max
        if "\tCS " in text or (len(text) > limit and max(map(len, text.split("\n"))) > limit):
            return self._decode_careful(text.split("\n"), out)
        if "\r" in text:  # the board may end lines in \r\n: one \r off each line end
            text = text.replace("\r\n", "\n")
            if text[-1:] == "\r":
                text = text[:-1]
        return _fast_block(text.split("\n"), out)

    def _careful_line(self, line: str) -> Decoded | None:
        """One ASCII line that may be over-long, end in `\r` or carry a `CS` field."""
        if len(line) > self._max:
            return self._too_long(line.encode("ascii"))
        return _decode_text(line[:-1] if line[-1:] == "\r" else line)

    def _decode_careful(self, lines: list[str], out: list[Decoded | None]) -> bool:
        """Line by line, for a chunk with an over-long line or a `CS` field in it."""
        blank = False
        for line in lines:
            decoded = self._careful_line(line)
            out.append(decoded)
            blank = blank or decoded is None
        return blank

    def _decode_bytes(self, lines: list[bytes], out: list[Decoded | None]) -> bool:
        """The slow road for a chunk with non-ASCII bytes in it: line by line."""
        blank = False
        for raw in lines:
            decoded = self._too_long(raw) if len(raw) > self._max else decode_line(raw)
            out.append(decoded)
            blank = blank or decoded is None
        return blank

    @property
    def pending(self) -> bytes:
        """The bytes of the line not finished yet."""
        return self._partial
