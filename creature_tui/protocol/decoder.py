"""Board -> host decoding: a streaming decoder that never raises on what the board sends."""

from __future__ import annotations

from creature_tui.protocol import limits
from creature_tui.protocol.board_parsers import decode_reference
from creature_tui.protocol.fast_parsers import FAST
from creature_tui.protocol.messages import BadLine, BadLineReason, Decoded

_TOO_LONG = BadLineReason.TOO_LONG
_fast_get = FAST.get


def _decode_text(line: str, out: list[Decoded]) -> None:
    """Append the message of one ASCII line (without its `\\n`), if it has one.

    Decoder._decode_lines runs a copy of this inline: keep the two the same.
    """
    text = line[:-1] if line[-1:] == "\r" else line
    kind, _, rest = text.partition("\t")
    fast = _fast_get(kind)
    # a `CS <n>` field needs checking and stripping: the reference path does that
    if fast is not None and "\tCS " not in text:
        try:
            out.append(fast(rest))
            return
        except Exception:  # not on the fast path: the reference decides
            pass
    msg = decode_reference(line.encode("ascii"))
    if msg is not None:
        out.append(msg)


def decode_line(raw: bytes) -> Decoded | None:
    """Decode one line (without its `\\n`); None for a blank line. Never raises."""
    try:
        line = raw.decode("ascii")
    except UnicodeDecodeError:
        return decode_reference(raw)
    out: list[Decoded] = []
    _decode_text(line, out)
    return out[0] if out else None


class Decoder:
    """Bytes in, in any chunking; messages and BadLine events out, in order.

    Handles `\\n` and `\\r\\n`, non-ASCII bytes, over-long lines, unknown types and
    checksums. A bad line never costs its neighbours; `feed` never raises.
    """

    __slots__ = ("_discarding", "_max", "_partial")

    def __init__(self, max_line_bytes: int = limits.BOARD_LINE_MAX_BYTES) -> None:
        self._partial = b""
        self._max = max_line_bytes
        self._discarding = False

    def feed(self, data: bytes | bytearray | memoryview) -> list[Decoded]:
        """Decode every line completed by `data`; keep the unfinished rest for next time."""
        out: list[Decoded] = []
        if type(data) is not bytes:  # a bytearray or memoryview from a reader: own a copy
            data = bytes(data)
        if self._partial:
            data = self._partial + data
        end = data.rfind(b"\n")
        if end < 0:
            self._keep(data, out)
            return out
        head, tail = data[:end], data[end + 1 :]
        try:
            lines = head.decode("ascii").split("\n")
        except UnicodeDecodeError:
            lines = []
            self._feed_bytes(head.split(b"\n"), out)
        if self._discarding:
            self._discarding = False
            del lines[:1]  # the rest of the over-long line, already reported
        self._decode_lines(lines, out)
        self._partial = b""
        self._keep(tail, out)
        return out

    def _decode_lines(self, lines: list[str], out: list[Decoded]) -> None:
        # the hot loop: _decode_text inlined, because a call per line costs a third of it
        limit = self._max
        append = out.append
        fast_get = _fast_get
        for line in lines:
            if len(line) > limit:
                append(BadLine(line[:limit].encode("ascii"), _TOO_LONG, f"over {limit} bytes"))
                continue
            text = line[:-1] if line[-1:] == "\r" else line
            if not text:
                continue
            kind, _, rest = text.partition("\t")
            fast = fast_get(kind)
            if fast is not None and "\tCS " not in text:
                try:
                    append(fast(rest))
                    continue
                except Exception:  # not on the fast path: the reference decides
                    pass
            msg = decode_reference(line.encode("ascii"))
            if msg is not None:
                append(msg)

    def _feed_bytes(self, lines: list[bytes], out: list[Decoded]) -> None:
        """The slow road for a chunk with non-ASCII bytes in it: line by line."""
        if self._discarding:
            self._discarding = False
            del lines[:1]
        limit = self._max
        for raw in lines:
            try:
                self._decode_lines([raw.decode("ascii")], out)
            except UnicodeDecodeError:
                if len(raw) > limit:
                    out.append(BadLine(raw[:limit], _TOO_LONG, f"over {limit} bytes"))
                    continue
                msg = decode_reference(raw)
                if msg is not None:
                    out.append(msg)

    def _keep(self, partial: bytes, out: list[Decoded]) -> None:
        if self._discarding:
            self._partial = b""
            return
        if len(partial) > self._max:
            bad = BadLine(partial[: self._max], _TOO_LONG, f"over {self._max} bytes")
            out.append(bad)
            self._discarding = True
            self._partial = b""
        else:
            self._partial = partial

    @property
    def pending(self) -> bytes:
        """The bytes of the line not finished yet."""
        return self._partial
