"""Fast paths for the common board lines: the reference parser's exact result in fewer steps.

Each parser takes the text after the type and its tab, and raises (anything) when the line
is not on its fast path; the caller then asks the reference parser, which has the last word
on every odd line (strtok's empty fields, checksums, odd numbers). So a fast path may refuse
too much, never accept differently; the tests compare both on every vector and on fuzzed
lines. The speed comes from no call layers per field and from building the frozen
dataclasses through their slot descriptors.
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
    # its slots' own descriptors build the very same object at a third of the cost.
    return tuple(getattr(cls, name).__set__ for name in names)


_LOG_MS, _LOG_LEVEL, _LOG_TEXT = _setters(Log, "board_ms", "level", "message")
(_PONG_MS,) = _setters(Pong, "board_ms")
_BS_TEMP, _BS_RAILS = _setters(BoardSensors, "temperature", "rails")
(_MS_MOTORS,) = _setters(MotorSensors, "motors")
(_DS_SERVOS,) = _setters(DynamixelSensors, "servos")
(_ST_VALUES,) = _setters(Stats, "values")
_DR_T, _DR_LOAD, _DR_MV, _DR_POS, _DR_ON = _setters(
    DynamixelReading, "temperature_f", "load", "voltage_mv", "position", "online"
)


def _log(rest: str) -> BoardMessage:
    ms, level, text = rest.split("\t", 2)
    msg = _new(Log)
    _LOG_MS(msg, int(ms))
    _LOG_LEVEL(msg, LEVELS[level])
    _LOG_TEXT(msg, text)
    return msg


def _pong(rest: str) -> BoardMessage:
    if "\t" in rest:
        raise ValueError(rest)
    msg = _new(Pong)
    _PONG_MS(msg, int(rest))
    return msg


def _bsense(rest: str) -> BoardMessage:
    temperature: float | None = None
    rails: dict[str, Rail] = {}
    for f in rest.split("\t"):
        name, _, values = f.partition(" ")
        if name == "TEMP":
            temperature = float(values)
            continue
        v, a, w = values.split(" ")
        rails[name] = (float(v), float(a), float(w))
    if temperature is None:
        raise ValueError("no TEMP")
    msg = _new(BoardSensors)
    _BS_TEMP(msg, temperature)
    _BS_RAILS(msg, rails)
    return msg


def _msense(rest: str) -> BoardMessage:
    motors: dict[str, MotorReading] = {}
    for f in rest.split("\t"):
        name, pos, v, a, w = f.split(" ")
        if name[:1] != "M":
            raise ValueError(name)
        motors[name] = (int(pos) if pos.isdigit() else number(pos), float(v), float(a), float(w))
    msg = _new(MotorSensors)
    _MS_MOTORS(msg, motors)
    return msg


def _dsense(rest: str) -> BoardMessage:
    servos: dict[str, DynamixelReading] = {}
    new, set_t, set_load, set_mv, set_pos, set_on = _new, _DR_T, _DR_LOAD, _DR_MV, _DR_POS, _DR_ON
    # no call per servo: this is the heaviest line the board sends
    for f in rest.split("\t"):
        vals = f.split(" ")
        n = len(vals)
        if vals[0][:1] != "D" or not 4 <= n <= 6:
            raise ValueError(f)
        r = new(DynamixelReading)
        set_t(r, float(vals[1]))
        set_load(r, int(vals[2]))
        set_mv(r, int(vals[3]))
        set_pos(r, int(vals[4]) if n > 4 else None)
        if n > 5:
            flag = vals[5]
            if flag != "1" and flag != "0":
                raise ValueError(flag)
            set_on(r, flag == "1")
        else:
            set_on(r, None)
        servos[vals[0]] = r
    msg = _new(DynamixelSensors)
    _DS_SERVOS(msg, servos)
    return msg


def _stats(rest: str) -> BoardMessage:
    values: dict[str, int | float] = {}
    for f in rest.split("\t"):
        name, value = f.split(" ")
        # number() tries int() and falls back on float(); a digits-only value skips the try
        values[name] = int(value) if value.isdigit() else number(value)
    msg = _new(Stats)
    _ST_VALUES(msg, values)
    return msg


FAST: dict[str, Callable[[str], BoardMessage]] = {
    "LOG": _log,
    "DSENSE": _dsense,
    "BSENSE": _bsense,
    "MSENSE": _msense,
    "STATS": _stats,
    "PONG": _pong,
}
