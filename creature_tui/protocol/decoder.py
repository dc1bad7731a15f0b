"""Board -> host decoding: a streaming decoder that never raises on what the board sends."""

from __future__ import annotations

from creature_tui.protocol import limits
from creature_tui.protocol.board_parsers import parse_free_log, parse_text
from creature_tui.protocol.encoder import checksum
from creature_tui.protocol.messages import BadLine, BadLineReason, Decoded

Lines = list[tuple[bytes, Decoded | None]]
_MALFORMED = BadLineReason.MALFORMED


def decode_text(line: str) -> Decoded | None:
    """One ASCII line (without its `\\n`); None for a blank line. Never raises."""
    # The board sends none of these; the test keeps the common line off the slow road.
    if "\t\t" in line or "\tCS " in line or line[-1:] in "\r\t" or line[:1] == "\t":
        return _decode_odd(line)
    return parse_text(line)


def _decode_odd(line: str) -> Decoded | None:
    """A line with a `\\r` before its newline, runs of tabs (the firmware's strtok reads them
    as one), or a `CS <n>` checksum field."""
    text = line = line[:-1] if line[-1:] == "\r" else line  # the \r is the line end's
    if ("\t\t" in text or text[:1] == "\t" or text[-1:] == "\t") and text[:4] != "LOG\t":
        text = "\t".join(f for f in text.split("\t") if f)  # a LOG's message keeps its tabs
    body, _, last = text.rpartition("\t")
    if last[:3] == "CS " and last[3:].isdigit() and body:
        expected, actual = int(last[3:]), checksum(body)
        if expected == actual:
            text = body
        elif text[:4] != "LOG\t":
            why = f"checksum {expected} != {actual}"
            return BadLine(line.encode("ascii"), BadLineReason.CHECKSUM, why)
        # else a LOG quoting a host line (`unable to parse incoming message: POS\t…\tCS n`):
        # board lines carry no checksum, so a `CS n` that does not verify is message text
    decoded = parse_text(text)
    if isinstance(decoded, BadLine) and text != line:  # a bad line is shown as it came
        return BadLine(line.encode("ascii"), decoded.reason, decoded.detail)
    return decoded


def decode_line(raw: bytes) -> Decoded | None:
    """Decode one line (without its `\\n`); None for a blank line. Never raises."""
    try:
        return decode_text(raw.decode("ascii"))
    except UnicodeDecodeError:
        line = raw[:-1] if raw[-1:] == b"\r" else raw
        return parse_free_log(line) or BadLine(line, _MALFORMED, "bytes that are not ASCII")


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
        return [d for _, d in self.feed_lines(data) if d is not None]

    def feed_lines(self, data: bytes | bytearray | memoryview) -> Lines:
        """Like `feed`, but every line completed by `data` as (raw bytes, its result).

        The raw line lacks its `\\n` (a `\\r` stays); the result is None for a blank line.
        An over-long line comes whole, with its TOO_LONG BadLine; one still unfinished
        comes as far as it got, and the rest of it, when it arrives, not at all.
        """
        head, long_tail = self._take(data)
        pairs: Lines = []
        if head is not None:
            pairs = list(zip(head.split(b"\n"), self._decode_block(head), strict=True))
        if long_tail is not None:
            pairs.append((long_tail, self._too_long(long_tail)))
        return pairs

    def _take(self, data: bytes | bytearray | memoryview) -> tuple[bytes | None, bytes | None]:
        """(The complete lines joined by `\\n`, or None when `data` completes none; the start
        of an over-long line that `data` leaves unfinished and is now discarding, or None)."""
        data = self._partial + bytes(data)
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
        return BadLine(raw[: self._max], BadLineReason.TOO_LONG, f"over {self._max} bytes")

    def _decode_block(self, head: bytes) -> list[Decoded | None]:
        """One result per line of `head` (None for a blank one)."""
        limit, too_long = self._max, self._too_long
        try:
            lines = head.decode("ascii").split("\n")
        except UnicodeDecodeError:
            return [too_long(r) if len(r) > limit else decode_line(r) for r in head.split(b"\n")]
        if len(head) <= limit:
            return list(map(decode_text, lines))
        return [too_long(s.encode("ascii")) if len(s) > limit else decode_text(s) for s in lines]
