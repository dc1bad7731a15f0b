"""Fast paths for the common board lines: the reference parser's exact result in fewer steps.

Each parser takes the text after the type and its tab, and raises (anything) when the line
is not on its fast path; the caller then asks the reference parser, which has the last word
on every odd line. So a fast path may refuse too much, never accept differently; the tests
compare both on every vector and on fuzzed lines.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import repeat
from typing import Any

from creature_tui.protocol.board_parsers import LEVELS, number
from creature_tui.protocol.messages import (
    BoardMessage,
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    Log,
    MotorSensors,
    Pong,
    Rail,
    Stats,
)

_Setter = Callable[[object, Any], None]
_new = object.__new__
_count = str.count
_FLAGS = frozenset(("0", "1"))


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


def _spaces_each(rest: str, spaces: int) -> bool:
    """Whether every tab-separated field holds exactly `spaces` spaces: then a flat split
    of the whole text lines up, field by field, with a split of each field."""
    fields = rest.split("\t")
    return list(map(_count, fields, repeat(" "))).count(spaces) == len(fields)


def _flat(rest: str, step: int, initial: str) -> list[str] | None:
    """All the values of a line of `<name> <v>…` fields in one flat list, or None.

    The flat split lines up with a field-by-field one exactly when every field starts with
    `initial` and there are `step` tokens per tab-separated field: a value slot holding a
    name (which starts with a letter) would fail int()/float() on the way, so the tabs can
    only sit before the names.
    """
    t = rest.replace("\t", " ").split(" ")
    fields = rest.count("\t") + 1
    if len(t) != step * fields or ("\t" + rest).count("\t" + initial) != fields:
        return None
    return t


def _msense(rest: str) -> BoardMessage:
    t = _flat(rest, 5, "M")
    if t is None:
        raise ValueError("not M<n> with 4 values each")
    # int() first: a position that is not an int takes the reference path (int, else float)
    pos, v, a, w = map(int, t[1::5]), map(float, t[2::5]), map(float, t[3::5]), map(float, t[4::5])
    msg = _new(MotorSensors)
    _MS_MOTORS(msg, dict(zip(t[0::5], zip(pos, v, a, w, strict=False), strict=False)))
    return msg


def _dsense(rest: str) -> BoardMessage:
    positions: Any
    online: Any
    t = _flat(rest, 6, "D")  # new firmware: temp load mV position online
    if t is not None:
        flags = t[5::6]
        if not _FLAGS.issuperset(flags):
            raise ValueError("online flag is not 0 or 1")
        positions, online, step = map(int, t[4::6]), map("1".__eq__, flags), 6
    else:
        t = _flat(rest, 4, "D")  # old firmware: temp load mV
        if t is None:
            raise ValueError("mixed or odd value counts: the reference path decides")
        positions, online, step = repeat(None), repeat(None), 4
    temps, loads, mvs = map(float, t[1::step]), map(int, t[2::step]), map(int, t[3::step])
    servos: dict[str, DynamixelReading] = {}
    new, set_t, set_load, set_mv, set_pos, set_on = _new, _DR_T, _DR_LOAD, _DR_MV, _DR_POS, _DR_ON
    # one loop, no call per servo: this is the heaviest line the board sends
    for name, temp, load, mv, pos, on in zip(
        t[0::step], temps, loads, mvs, positions, online, strict=False
    ):
        r = new(DynamixelReading)
        set_t(r, temp)
        set_load(r, load)
        set_mv(r, mv)
        set_pos(r, pos)
        set_on(r, on)
        servos[name] = r
    msg = _new(DynamixelSensors)
    _DS_SERVOS(msg, servos)
    return msg


def _stats(rest: str) -> BoardMessage:
    if not _spaces_each(rest, 1):
        raise ValueError("not <NAME> <value> per field")
    t = rest.replace("\t", " ").split(" ")
    msg = _new(Stats)
    # number() tries int() and falls back on float(); a digits-only value skips the try
    values = {
        k: int(v) if v.isdigit() else number(v) for k, v in zip(t[0::2], t[1::2], strict=True)
    }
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
