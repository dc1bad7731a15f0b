"""Fast paths for the common board lines: the reference parser's exact result in fewer steps.

Each parser takes a whole line (no `\\r`, no `CS` field: the decoder sends those to the
reference) and raises (anything) when the line is not on its fast path; the caller then
asks the reference parser, which has the last word on every odd line (strtok's empty
fields, checksums, odd numbers). So a fast path may refuse too much, never accept
differently; the tests compare both on every vector, on fuzzed lines and fuzzed blocks.
The speed comes from one split per line or field, no call layers per field, the same
int()/float() the reference uses, and from building the frozen dataclasses through their
slot descriptors instead of their __init__ (or, for the Dynamixel readings, through a
twin class, below).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from creature_tui.protocol.board_parsers import LEVELS, number
from creature_tui.protocol.messages import (
    BoardMessage,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    Log,
    MotorReading,
    MotorSensors,
    Pong,
    Rail,
    Stats,
)

_Setter = Callable[[object, Any], None]
_new = object.__new__


def _setters(cls: type, *names: str) -> tuple[_Setter, ...]:
    # A frozen slotted dataclass's __init__ sets each field through object.__setattr__;
    # its slots' own descriptors build the very same object at half the cost.
    return tuple(getattr(cls, name).__set__ for name in names)


_LOG_MS, _LOG_LEVEL, _LOG_TEXT = _setters(Log, "board_ms", "level", "message")
(_PONG_MS,) = _setters(Pong, "board_ms")
_BS_TEMP, _BS_RAILS = _setters(BoardSensors, "temperature", "rails")
(_MS_MOTORS,) = _setters(MotorSensors, "motors")
(_DS_SERVOS,) = _setters(DynamixelSensors, "servos")
(_ST_VALUES,) = _setters(Stats, "values")
_FLAG = {"1": True, "0": False}


def _log(line: str) -> BoardMessage:
    kind, ms, level, text = line.split("\t", 3)
    if kind != "LOG":
        raise ValueError(kind)
    msg = _new(Log)
    _LOG_MS(msg, int(ms))
    _LOG_LEVEL(msg, LEVELS[level])
    _LOG_TEXT(msg, text)
    return msg


def _pong(line: str) -> BoardMessage:
    kind, ms = line.split("\t")
    if kind != "PONG":
        raise ValueError(kind)
    msg = _new(Pong)
    _PONG_MS(msg, int(ms))
    return msg


def _bsense(line: str) -> BoardMessage:
    fields = line.split("\t")
    if fields[0] != "BSENSE":
        raise ValueError(fields[0])
    temperature: float | None = None
    rails: dict[str, Rail] = {}
    for f in fields[1:]:
        vals = f.split(" ")
        name = vals[0]
        if name == "TEMP":
            temperature = float(f[5:])  # the reference: float() of all after "TEMP "
        elif len(vals) == 4:
            rails[name] = (float(vals[1]), float(vals[2]), float(vals[3]))
        else:
            raise ValueError(f)
    if temperature is None:
        raise ValueError("no TEMP")
    msg = _new(BoardSensors)
    _BS_TEMP(msg, temperature)
    _BS_RAILS(msg, rails)
    return msg


def _msense(line: str) -> BoardMessage:
    fields = line.split("\t")
    if fields[0] != "MSENSE":
        raise ValueError(fields[0])
    motors: dict[str, MotorReading] = {}
    for f in fields[1:]:
        name, pos, v, a, w = f.split(" ")
        if name[:1] != "M":
            raise ValueError(name)
        # int() where the reference's number() would give an int; a fractional
        # position raises here and takes the reference's road
        motors[name] = (int(pos), float(v), float(a), float(w))
    msg = _new(MotorSensors)
    _MS_MOTORS(msg, motors)
    return msg


def _dsense(line: str) -> BoardMessage:
    fields = line.split("\t")
    if fields[0] != "DSENSE":
        raise ValueError(fields[0])
    servos: dict[str, DynamixelReading] = {}
    position: int | None
    online: bool | None
    # no call per servo: this is the heaviest line the board sends
    for f in fields[1:]:
        vals = f.split(" ")
        n = len(vals)
        if n == 6:  # the current firmware
            name, t, load, mv, pos, flag = vals
            position, online = int(pos), _FLAG[flag]
        elif n == 4:
            name, t, load, mv = vals
            position = online = None
        else:  # 5 values, or a line for the reference to judge
            name, t, load, mv, pos = vals
            position, online = int(pos), None
        if name[:1] != "D":
            raise ValueError(name)
        servos[name] = DynamixelReading(float(t), int(load), int(mv), position, online)
    msg = _new(DynamixelSensors)
    _DS_SERVOS(msg, servos)
    return msg


def _stats(line: str) -> BoardMessage:
    fields = line.split("\t")
    if fields[0] != "STATS":
        raise ValueError(fields[0])
    values: dict[str, int | float] = {}
    for f in fields[1:]:
        name, value = f.split(" ")
        # number() tries int() and falls back on float(): digits skip its try, and a
        # value with a dot skips the int() that would raise
        if value.isdigit():
            values[name] = int(value)
        else:
            values[name] = float(value) if "." in value else number(value)
    msg = _new(Stats)
    _ST_VALUES(msg, values)
    return msg


KINDS = ("LOG", "DSENSE", "BSENSE", "MSENSE", "STATS", "PONG")

BY_FIRST: dict[str, Callable[[str], BoardMessage]] = {
    "L": _log,
    "D": _dsense,
    "B": _bsense,
    "M": _msense,
    "S": _stats,
    "P": _pong,
}
"""The fast parser to try for a line, by its first character."""
