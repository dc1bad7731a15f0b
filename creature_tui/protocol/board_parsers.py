"""Board -> host parsing of one line's text, field by field for the sensor and STATS lines."""

from __future__ import annotations

from collections.abc import Callable

from creature_tui.protocol.messages import (
    BadField,
    BadLine,
    BadLineReason,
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

LEVELS = {f"[{lvl.letter}]": lvl for lvl in LogLevel} | {lvl.letter: lvl for lvl in LogLevel}
_TYPE_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")
_FLAG = {"1": True, "0": False}
FLOAT_STATS = frozenset({"TEMP", "UP_HRS", "MTR_HRS"})  # every other STATS value is a counter
_RAIL = (("volts", float), ("amps", float), ("watts", float))
_Spec = tuple[tuple[str, Callable[[str], object]], ...]
_VALUES: dict[str, _Spec] = {
    "BSENSE": _RAIL,
    "MSENSE": (("position", float), *_RAIL),
    "DSENSE": (("temperature", float), ("load", int), ("millivolts", int), ("position", int),
               ("online flag", _FLAG.__getitem__)),
}  # fmt: skip
"""Each value of a field, in order, as the reason for a bad one names it: (words, parser)."""


# LOG messages, the commonest line, are filled through their slots' descriptors, not the
# frozen __init__: the same object at half the cost; a DSENSE reading is one tuple.__new__
# call, past the Python-level __new__ a NamedTuple adds (figure 1).
_new = object.__new__
_LOG_MS, _LOG_LEVEL, _LOG_TEXT = (getattr(Log, n).__set__ for n in ("board_ms", "level", "message"))
_tuple = tuple.__new__


def _log(fields: list[str]) -> Log:
    if len(fields) < 4:
        raise ValueError("LOG needs a time, a level and a message")
    msg = _new(Log)
    _LOG_MS(msg, int(fields[1]))
    _LOG_LEVEL(msg, LEVELS[fields[2]])
    _LOG_TEXT(msg, fields[3] if len(fields) == 4 else "\t".join(fields[3:]))
    return msg


def _log_problem(fields: list[str]) -> str:
    if len(fields) < 4:
        return "LOG needs a time, a level and a message"
    if fields[2] not in LEVELS:
        return f"LOG: unknown log level {fields[2][:20]!r}"
    return f"LOG: time {fields[1][:20]!r} is not a whole number"


def parse_free_log(line: bytes) -> Decoded | None:
    """A LOG line whose message holds bytes that are not ASCII: the firmware quotes line noise
    raw (`unable to parse incoming message: ...`), and a message is free text, so it is shown
    with replacement characters. None when the bytes that are not ASCII are outside a message.
    """
    parts = line.split(b"\t", 3)
    if len(parts) < 4 or parts[0] != b"LOG" or not (parts[1] + parts[2]).isascii():
        return None
    fields = [p.decode("utf-8", "replace") for p in parts]
    try:
        return _log(fields)
    except (ValueError, KeyError):
        return BadLine(line, BadLineReason.MALFORMED, _log_problem(fields))


def _bad_field(kind: str, text: str) -> BadField:
    """The field and why it did not parse (asked only once it failed: the slow road)."""
    name, _, rest = text.partition(" ")
    values = rest.split(" ") if rest else []
    if not name or (kind[0] in "MD" and name[0] != kind[0]):
        return BadField(text, f"{name[:20]!r} is not a name {kind} uses")
    spec: _Spec = (
        ("temperature" if name == "TEMP" else "value", float if name in FLOAT_STATS else int),
    )
    if kind != "STATS" and name != "TEMP":
        spec = _VALUES[kind]
    fewest = 3 if kind == "DSENSE" else len(spec)  # older firmware: no position, no flag
    if not fewest <= len(values) <= len(spec):
        wanted = f"{fewest} to {len(spec)}" if fewest < len(spec) else str(fewest)
        return BadField(text, f"{name}: {len(values)} values, {kind} has {wanted}")
    for (what, parse), value in zip(spec, values, strict=False):
        try:
            parse(value)
        except (ValueError, KeyError):
            wanted = (
                "a whole number" if parse is int else "a number" if parse is float else "0 or 1"
            )
            return BadField(text, f"{name}: {what} {value[:20]!r} is not {wanted}")
    return BadField(text, f"{name}: not a reading")


def _no_field(kind: str, fields: list[str], bad: list[BadField]) -> BadLine:
    """A sensor or STATS line without one usable field."""
    why = f"{kind}: no usable field ({bad[0].reason})" if bad else f"{kind} without any field"
    return BadLine("\t".join(fields).encode("ascii"), BadLineReason.MALFORMED, why)


def _bsense(fields: list[str]) -> BoardSensors | BadLine:
    temperature: float | None = None
    rails: dict[str, Rail] = {}
    bad: list[BadField] = []
    for f in fields[1:]:
        try:
            if f[:5] == "TEMP ":
                temperature = float(f[5:])
                continue
            name, v, a, w = f.split(" ")
            rails[name] = (float(v), float(a), float(w))
        except ValueError:
            bad.append(_bad_field("BSENSE", f))
    if not rails and temperature is None:
        return _no_field("BSENSE", fields, bad)
    return BoardSensors(temperature, rails, tuple(bad))


def _msense(fields: list[str]) -> MotorSensors | BadLine:
    motors: dict[str, MotorReading] = {}
    bad: list[BadField] = []
    for f in fields[1:]:
        try:
            name, pos, v, a, w = f.split(" ")
            if name[:1] != "M":
                raise ValueError(name)
            # ticks are whole on the wire: keep them ints, as the reading's repr shows them
            ticks = int(pos) if pos.isdigit() else float(pos)
            motors[name] = (ticks, float(v), float(a), float(w))
        except ValueError:
            bad.append(_bad_field("MSENSE", f))
    if not motors:
        return _no_field("MSENSE", fields, bad)
    return MotorSensors(motors, tuple(bad))


def _dsense(fields: list[str]) -> DynamixelSensors | BadLine:
    servos: dict[str, DynamixelReading] = {}
    bad: list[BadField] = []
    for f in fields[1:]:
        vals = f.split(" ")
        n = len(vals)
        try:
            name = vals[0]
            if name[:1] != "D" or not 3 < n < 7:  # older firmware sends no position or flag
                raise ValueError(name)
            servos[name] = _tuple(DynamixelReading, (
                float(vals[1]), int(vals[2]), int(vals[3]),
                int(vals[4]) if n > 4 else None, _FLAG[vals[5]] if n > 5 else None))  # fmt: skip
        except (ValueError, KeyError):
            bad.append(_bad_field("DSENSE", f))
    if not servos:
        return _no_field("DSENSE", fields, bad)
    return DynamixelSensors(servos, tuple(bad))


def _stats(fields: list[str]) -> Stats | BadLine:
    values: dict[str, int | float] = {}
    bad: list[BadField] = []
    for f in fields[1:]:
        name, _, value = f.partition(" ")
        try:
            if not name:
                raise ValueError(f)
            # int() refuses nan, inf and 1.5: a counter is whole, only TEMP and hours are not
            values[name] = float(value) if name in FLOAT_STATS else int(value)
        except ValueError:
            bad.append(_bad_field("STATS", f))
    if not values:
        return _no_field("STATS", fields, bad)
    return Stats(values, tuple(bad))


_PARSERS: dict[str, Callable[[list[str]], Decoded]] = {
    "LOG": _log,
    "DSENSE": _dsense,
    "BSENSE": _bsense,
    "MSENSE": _msense,
    "STATS": _stats,
    "PONG": lambda fields: Pong(int(fields[1]) if len(fields) > 1 else None),
    "INIT": lambda fields: Init(int(fields[1] if len(fields) == 2 else "")),
    "READY": lambda fields: Ready(),
}
_PROBLEMS = {"INIT": "INIT needs one version field, a whole number",
             "PONG": "PONG's board time is not a whole number"}  # fmt: skip


def parse_text(text: str) -> Decoded | None:
    """One board line whose checksum, `\\r` and doubled tabs are dealt with; None when blank.

    Never raises: what does not parse is a BadLine that says why.
    """
    fields = text.split("\t")
    kind = fields[0]
    parser = _PARSERS.get(kind)
    if parser is None:
        if not text:
            return None
        if not _TYPE_CHARS.issuperset(kind):
            return BadLine(text.encode("ascii"), BadLineReason.MALFORMED, "no message type")
        return Unknown(kind, tuple(fields[1:]))
    try:
        return parser(fields)
    except (ValueError, KeyError):
        why = _log_problem(fields) if kind == "LOG" else _PROBLEMS[kind]
        return BadLine(text.encode("ascii"), BadLineReason.MALFORMED, why)
