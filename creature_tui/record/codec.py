"""One event<->JSON codec: the event names and field shapes headless prints and recordings keep."""

from __future__ import annotations

import enum
import json
import math
import operator
import typing
from collections.abc import Callable, Mapping
from dataclasses import MISSING, fields, is_dataclass
from typing import Any

from creature_tui.config.model import MODULES
from creature_tui.session.events import (
    ArmedChanged,
    BadLineReceived,
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    MotionChanged,
    Notice,
    PingMeasured,
    SafetyAlert,
    SessionError,
    StaleChanged,
    TargetsReset,
)

NAMES: dict[type, str] = {
    LinkStateChanged: "link",
    LineIO: "line",
    MessageReceived: "message",
    BadLineReceived: "bad_line",
    PingMeasured: "ping",
    ModuleLost: "lost",
    ArmedChanged: "armed",
    EstopSent: "estop",
    Notice: "notice",
    SafetyAlert: "safety",
    StaleChanged: "stale",
    SessionError: "error",
    TargetsReset: "targets_reset",
    MotionChanged: "motion",
}
TYPES: dict[str, type] = {name: cls for cls, name in NAMES.items()}
# Durations that are never negative: a recorded "-3" or NaN here is a damaged row.
_NON_NEGATIVE = frozenset(
    {(PingMeasured, "rtt"), (ModuleLost, "silent_for"), (StaleChanged, "age")}
)

Converter = Callable[[Any], Any]
Check = Callable[[Any], Any]  # returns the decoded value or raises ValueError


def _same(value: Any) -> Any:
    return value


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


class Codec:
    """Events to JSON-ready dicts and back, in one style.

    `kind_key` names the event ("event" for headless, "e" in a recording); enums go by
    value (IntEnums by name) or, with `enum_names`, all by name. A float that is not
    finite is null; bytes are Latin-1 text; tuples are lists. Encoders are built once
    per event type, on first sight (headless prints thousands of messages a second).
    """

    def __init__(self, *, kind_key: str, enum_names: bool) -> None:
        self.kind_key = kind_key
        self.enum_names = enum_names
        self._converters: dict[type, Converter] = {}
        self._encoders: dict[type, Callable[[Any], dict[str, Any]]] = {}
        self._decoders: dict[type, list[tuple[str, Check, Any]]] = {}

    # ------------------------------------------------------------------ encoding
    def plain(self, value: Any) -> Any:
        """A value as JSON-ready data."""
        kind = type(value)
        if kind is str or kind is int or kind is bool or value is None:
            return value
        if kind is float:  # the commonest value in a sensor flood: no call for it
            return value if value - value == 0.0 else None  # inf and nan give nan here
        convert = self._converters.get(kind)
        if convert is None:
            convert = self._converters[kind] = self._converter_for(kind)
        return convert(value)

    def _converter_for(self, kind: type) -> Converter:
        """The conversion for every value of type `kind`, checked in the documented order."""
        plain = self.plain
        if issubclass(kind, enum.IntEnum) or (self.enum_names and issubclass(kind, enum.Enum)):
            return operator.attrgetter("name")
        if issubclass(kind, enum.Enum):
            return operator.attrgetter("value")
        if issubclass(kind, bytes):
            return lambda v: v.decode("latin-1")
        if issubclass(kind, float):
            return _finite
        if is_dataclass(kind):
            names = tuple(f.name for f in fields(kind))
            return lambda v: {n: plain(getattr(v, n)) for n in names}
        if issubclass(kind, tuple) and hasattr(kind, "_fields"):  # a NamedTuple: by name
            keys = kind._fields
            return lambda v: {n: plain(x) for n, x in zip(keys, v, strict=True)}
        if issubclass(kind, Mapping):
            return lambda v: {str(k): plain(x) for k, x in v.items()}
        if issubclass(kind, list | tuple):
            return lambda v: [plain(x) for x in v]
        return _same

    def to_json(self, event: Event) -> dict[str, Any]:
        """The event as a dict: the kind key first, then its fields in order (`t` among them).

        A MessageReceived's message becomes `type` (its class name) and `data` (its fields).
        """
        kind = type(event)
        encode = self._encoders.get(kind)
        if encode is None:
            encode = self._encoders[kind] = self._encoder_for(kind)
        return encode(event)

    def _encoder_for(self, kind: type) -> Callable[[Any], dict[str, Any]]:
        name, key, plain = NAMES.get(kind, kind.__name__), self.kind_key, self.plain
        names = tuple(f.name for f in fields(kind))
        if names == ("module", "t", "message"):  # MessageReceived: the hot path in a flood

            def encode_message(e: Any) -> dict[str, Any]:
                msg = e.message
                return {key: name, "module": e.module, "t": plain(e.t),
                        "type": type(msg).__name__, "data": plain(msg)}  # fmt: skip

            return encode_message

        def encode(e: Any) -> dict[str, Any]:
            out: dict[str, Any] = {key: name}
            for n in names:
                out[n] = plain(getattr(e, n))
            return out

        return encode

    # ------------------------------------------------------------------ decoding
    def from_json(self, kind: str, row: Mapping[str, Any], t: float) -> Event:
        """The event of kind `kind` at time `t` from its fields in `row` (other keys ignored).

        Every field is checked against its type: raises ValueError naming the kind and the
        field for a missing field or a value of the wrong shape. Lines and decoded messages
        are not decoded here (a recording keeps lines in rows of their own).
        """
        cls = TYPES.get(kind) if isinstance(kind, str) else None
        if cls is None or cls in (LineIO, MessageReceived, BadLineReceived):
            raise ValueError(f"unknown row kind {kind!r}")
        checks = self._decoders.get(cls)
        if checks is None:
            checks = self._decoders[cls] = self._checks_for(cls)
        args: dict[str, Any] = {}
        for name, check, default in checks:
            if name not in row:
                if default is MISSING:
                    raise ValueError(f"{kind}: field {name!r} is missing")
                continue
            try:
                args[name] = check(row[name])
            except (ValueError, TypeError, KeyError):
                raise ValueError(
                    f"{kind}: {name} {_show(row[name])} is not {_WHAT[check]}"
                ) from None
        return cls(t=t, **args)  # type: ignore[no-any-return]

    def _checks_for(self, cls: type) -> list[tuple[str, Check, Any]]:
        hints = typing.get_type_hints(cls)
        checks = []
        for f in fields(cls):
            if f.name == "t":
                continue
            check = _check_for(hints[f.name], self.enum_names)
            if (cls, f.name) in _NON_NEGATIVE:
                check = _duration
            if f.name in ("module", "modules"):  # a board's letter, not any text
                optional = type(None) in typing.get_args(hints[f.name])
                check = _modules if f.name == "modules" else (
                    _optional_module if optional else _module)  # fmt: skip
            checks.append((f.name, check, f.default))
        return checks


def _check_for(hint: Any, enum_names: bool) -> Check:
    """The decoder of one field type; the types events use, nothing more."""
    args = typing.get_args(hint)
    if type(None) in args:  # X | None
        inner = _check_for(next(a for a in args if a is not type(None)), enum_names)
        optional = _optional(inner)
        _WHAT[optional] = f"{_WHAT[inner]} or null"
        return optional
    if typing.get_origin(hint) is tuple and args[1:] == (Ellipsis,) and args[0] is str:
        return _texts
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        by_name = enum_names or issubclass(hint, enum.IntEnum)
        check = _enum_by_name(hint) if by_name else _enum_by_value(hint)
        names = [m.name if by_name else str(m.value) for m in hint]
        _WHAT[check] = f"one of {', '.join(names)}"
        return check
    simple = {str: _text, bool: _flag, int: _whole, float: _number}.get(hint)
    if simple is None:
        raise TypeError(f"no JSON decoder for field type {hint!r}")
    return simple


def _text(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError
    return v


def _flag(v: Any) -> bool:
    if not isinstance(v, bool):
        raise ValueError
    return v


def _whole(v: Any) -> int:
    if not isinstance(v, int) or isinstance(v, bool):
        raise ValueError
    return v


def _number(v: Any) -> float:
    """A number; null is a float that was not finite (the encoder writes it so)."""
    if v is None:
        return math.nan
    if not isinstance(v, int | float) or isinstance(v, bool):
        raise ValueError
    return float(v)


def _duration(v: Any) -> float:
    if not isinstance(v, int | float) or isinstance(v, bool) or not 0 <= v < math.inf:
        raise ValueError
    return float(v)


def _texts(v: Any) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ValueError
    return tuple(v)


def _optional(inner: Check) -> Check:
    return lambda v: None if v is None else inner(v)


def _enum_by_name(cls: type[enum.Enum]) -> Check:
    return lambda v: cls[_text(v)]


def _enum_by_value(cls: type[enum.Enum]) -> Check:
    return lambda v: cls(v)


def _module(v: Any) -> str:
    if v not in MODULES:  # a string, and one of ours: a board is module A-D
        raise ValueError
    return str(v)


def _modules(v: Any) -> tuple[str, ...]:
    return tuple(_module(x) for x in _texts(v))


_WHAT: dict[Check, str] = {
    _text: "text",
    _flag: "true or false",
    _whole: "a whole number",
    _number: "a number",
    _duration: "a number of seconds, 0 or more",
    _texts: "a list of text",
    _module: f"a module ({', '.join(MODULES)})",
    _modules: f"a list of modules ({', '.join(MODULES)})",
}
_optional_module = _optional(_module)
_WHAT[_optional_module] = f"{_WHAT[_module]} or null"


def _show(value: Any) -> str:
    """A value as the row has it (null, true, [1]), cut short."""
    try:
        text = repr(value) if isinstance(value, str) else json.dumps(value, ensure_ascii=False)
    except RecursionError:  # a value nested to the decoder's own limit: deeper here
        return "a deeply nested value"
    return text if len(text) <= 40 else text[:37] + "..."


HEADLESS = Codec(kind_key="event", enum_names=False)  # docs/headless.md
RECORDING = Codec(kind_key="e", enum_names=True)  # docs/recording.md
