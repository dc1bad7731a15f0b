"""The reference board -> host line parser: plain, lenient, and the fallback of the fast paths."""

from __future__ import annotations

from collections.abc import Callable

from creature_tui.protocol import limits
from creature_tui.protocol.messages import (
    BadLine,
    BadLineReason,
    BoardMessage,
    BoardSensors,
    Decoded,
    DynamixelReading,
    DynamixelSensors,
    Init,
    Log,
    LogLevel,
    MotorReading,
    MotorSensors,
    Pong,
    Rail,
    Ready,
    Stats,
    Unknown,
)

_MALFORMED = BadLineReason.MALFORMED
LEVELS = {f"[{lvl.letter}]": lvl for lvl in LogLevel} | {lvl.letter: lvl for lvl in LogLevel}
_TYPE_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


class _MalformedError(Exception):
    """Internal: a field did not parse; the text says which."""


def number(text: str) -> int | float:
    """A counter is an int unless it does not parse as one (TEMP, for one)."""
    try:
        return int(text)
    except ValueError:
        return float(text)


def _parse_init(fields: list[str], text: str) -> BoardMessage:
    if len(fields) != 2:
        raise _MalformedError("INIT needs exactly one version field")
    return Init(int(fields[1]))


def _parse_ready(fields: list[str], text: str) -> BoardMessage:
    return Ready()


def _parse_pong(fields: list[str], text: str) -> BoardMessage:
    return Pong(int(fields[1]) if len(fields) > 1 else None)


def _parse_log(fields: list[str], text: str) -> BoardMessage:
    parts = text.split("\t", 3)
    if len(parts) < 4:
        raise _MalformedError("LOG needs a time, a level and a message")
    level = LEVELS.get(parts[2])
    if level is None:
        raise _MalformedError(f"unknown log level {parts[2]!r}")
    return Log(int(parts[1]), level, parts[3])


def _parse_bsense(fields: list[str], text: str) -> BoardMessage:
    temperature: float | None = None
    rails: dict[str, Rail] = {}
    for f in fields[1:]:
        name, _, rest = f.partition(" ")
        if name == "TEMP":
            temperature = float(rest)
            continue
        v, a, w = rest.split(" ")
        rails[name] = (float(v), float(a), float(w))
    if temperature is None:
        raise _MalformedError("BSENSE without TEMP")
    return BoardSensors(temperature, rails)


def _parse_msense(fields: list[str], text: str) -> BoardMessage:
    motors: dict[str, MotorReading] = {}
    for f in fields[1:]:
        name, pos, v, a, w = f.split(" ")
        if name[:1] != "M":
            raise _MalformedError(f"MSENSE field {name!r} is not M<n>")
        motors[name] = (number(pos), float(v), float(a), float(w))
    return MotorSensors(motors)


def _parse_dsense(fields: list[str], text: str) -> BoardMessage:
    servos: dict[str, DynamixelReading] = {}
    for f in fields[1:]:
        vals = f.split(" ")
        name = vals[0]
        n = len(vals)
        if name[:1] != "D" or not 4 <= n <= 6:
            raise _MalformedError(f"DSENSE field {f!r} is not D<id> with 3 to 5 values")
        position = int(vals[4]) if n > 4 else None
        online: bool | None = None
        if n > 5:
            if vals[5] not in ("0", "1"):
                raise _MalformedError(f"DSENSE online flag {vals[5]!r} is not 0 or 1")
            online = vals[5] == "1"
        servos[name] = DynamixelReading(
            float(vals[1]), int(vals[2]), int(vals[3]), position, online
        )
    return DynamixelSensors(servos)


def _parse_stats(fields: list[str], text: str) -> BoardMessage:
    values: dict[str, int | float] = {}
    for f in fields[1:]:
        name, value = f.split(" ")
        values[name] = number(value)
    return Stats(values)


_Parser = Callable[[list[str], str], BoardMessage]
_PARSERS: dict[str, _Parser] = {
    "INIT": _parse_init,
    "READY": _parse_ready,
    "PONG": _parse_pong,
    "LOG": _parse_log,
    "BSENSE": _parse_bsense,
    "MSENSE": _parse_msense,
    "DSENSE": _parse_dsense,
    "STATS": _parse_stats,
}


def decode_reference(raw: bytes) -> Decoded | None:
    """Decode one line (without its `\\n`); None for a blank line. Never raises.

    The fast paths in fast_parsers must give exactly what this gives; tests compare them.
    """
    return decode_stripped(raw[:-1] if raw[-1:] == b"\r" else raw)


def decode_stripped(raw: bytes) -> Decoded | None:
    """decode_reference of a line whose one `\r` is already off (another would stay)."""
    if not raw:
        return None
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        return BadLine(raw, _MALFORMED, "bytes that are not ASCII")
    fields = text.split("\t")
    if "" in fields:  # strtok semantics: runs of tabs are one separator
        fields = [f for f in fields if f]
        if not fields:
            return None
    last = fields[-1]
    if len(fields) > 1 and last[:3] == "CS " and last[3:].isdigit():
        body = text[: text.rindex("\t")]
        expected = int(last[3:])
        actual = sum(body.encode("ascii")) % limits.CHECKSUM_MODULUS
        if expected == actual:
            fields.pop()
            text = body
        elif fields[0] != "LOG":
            return BadLine(raw, BadLineReason.CHECKSUM, f"checksum {expected} != {actual}")
        # else a LOG quoting a host line (`unable to parse incoming message: POS\t…\tCS n`):
        # board lines carry no checksum, so a `CS n` that does not verify is message text
    kind = fields[0]
    parser = _PARSERS.get(kind)
    if parser is None:
        if not _TYPE_CHARS.issuperset(kind):
            return BadLine(raw, _MALFORMED, f"no message type in {kind[:20]!r}")
        return Unknown(kind, tuple(fields[1:]))
    try:
        return parser(fields, text)
    except _MalformedError as err:
        return BadLine(raw, _MALFORMED, str(err))
    except (ValueError, IndexError):
        return BadLine(raw, _MALFORMED, f"{kind}: a field is missing or not a number")
