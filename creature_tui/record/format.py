"""The recording file format: one JSON object per line; events to rows and rows back to events."""

from __future__ import annotations

import base64
import binascii
import datetime as dt
import enum
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from creature_tui import __version__
from creature_tui.errors import RecordingError
from creature_tui.protocol import LinkState
from creature_tui.session.events import (
    ArmedChanged,
    Direction,
    EstopSent,
    Event,
    Level,
    LineIO,
    LinkStateChanged,
    ModuleLost,
    Notice,
    PingMeasured,
    SafetyAlert,
    SessionError,
    StaleChanged,
)

FORMAT = "creature-tui-recording"
VERSION = 1

# The events a recording keeps besides lines. MessageReceived and BadLineReceived are not
# kept: replay derives them from the lines, exactly as the live session did.
EVENT_NAMES: dict[type, str] = {
    LinkStateChanged: "link",
    PingMeasured: "ping",
    ModuleLost: "lost",
    ArmedChanged: "armed",
    EstopSent: "estop",
    Notice: "notice",
    SafetyAlert: "safety",
    StaleChanged: "stale",
    SessionError: "error",
}
EVENT_TYPES: dict[str, type] = {name: cls for cls, name in EVENT_NAMES.items()}
RECORDED: frozenset[type] = frozenset((LineIO, *EVENT_NAMES))
_FIELDS: dict[type, frozenset[str]] = {
    cls: frozenset(f.name for f in fields(cls) if f.name != "t") for cls in EVENT_NAMES
}

# Fields that JSON cannot carry as they are: stored by enum name / as a list.
_DECODE: dict[tuple[str, str], Callable[[Any], Any]] = {
    ("link", "state"): lambda v: LinkState[v],
    ("notice", "level"): lambda v: Level[v],
    ("estop", "modules"): lambda v: tuple(str(m) for m in v),
}
_DIRECTIONS = {"in": Direction.IN, "out": Direction.OUT}
dumps = json.JSONEncoder(ensure_ascii=False, separators=(",", ":")).encode
_string: Callable[[str], str] = json.encoder.encode_basestring  # JSON string literal (C)
_MODULES: dict[str, str] = {}  # module letter -> its JSON literal


def header(creature_name: str | None, ports: Mapping[str, str], t0: float) -> dict[str, Any]:
    """The first row: what was recorded, where, when (wall clock) and by which host."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "creature": creature_name,
        "ports": dict(ports),
        "started": dt.datetime.now(dt.UTC).isoformat(timespec="microseconds"),
        "t0": t0,
        "host": f"creature-tui {__version__}",
    }


def line_row(event: LineIO, t0: float) -> str:
    """A line row; bytes that are not valid UTF-8 go as base64 so they come back exactly."""
    # The hot path of the writer thread (20,000 rows/s): a format string, no dict, no dumps.
    try:
        key, text = "line", event.raw.decode("utf-8")
    except UnicodeDecodeError:
        key, text = "b64", base64.b64encode(event.raw).decode("ascii")
    module = _MODULES.get(event.module)
    if module is None:
        module = _MODULES[event.module] = _string(event.module)
    d = "in" if event.direction is Direction.IN else "out"
    return f'{{"t":{event.t - t0:.6f},"m":{module},"d":"{d}","{key}":{_string(text)}}}'


def _plain(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.name
    if isinstance(value, tuple):
        return list(value)
    return value


def event_row(event: Event, t0: float) -> str:
    """A row for one of the non-line events in EVENT_NAMES."""
    row: dict[str, Any] = {"t": round(event.t - t0, 6), "e": EVENT_NAMES[type(event)]}
    for f in fields(event):
        if f.name != "t":
            row[f.name] = _plain(getattr(event, f.name))
    return dumps(row)


def end_row(t: float, t0: float, rows: int) -> str:
    """The last row of a cleanly closed recording (a crashed one simply lacks it)."""
    return dumps({"t": round(t - t0, 6), "e": "end", "rows": rows})


@dataclass(frozen=True, slots=True)
class Header:
    """The first row of a recording, checked."""

    creature: str | None
    ports: dict[str, str]
    started: str
    t0: float
    host: str
    version: int


def parse_header(data: bytes) -> Header:
    """Raises RecordingError when `data` is not the header row of a recording we can read."""
    try:
        row = json.loads(data)
        if not isinstance(row, dict) or row.get("format") != FORMAT:
            raise ValueError("not a creature-tui recording")
        version = int(row["version"])
        if version > VERSION:
            raise ValueError(f"format version {version} is newer than this host reads ({VERSION})")
        return Header(
            row.get("creature"),
            {str(k): str(v) for k, v in row.get("ports", {}).items()},
            str(row.get("started", "")),
            float(row.get("t0", 0.0)),
            str(row.get("host", "")),
            version,
        )
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise RecordingError(f"bad recording header: {err}") from err


@dataclass(frozen=True, slots=True)
class LineRow:
    """A line that crossed the wire; `t` is seconds since the recording started."""

    t: float
    module: str
    direction: Direction
    raw: bytes


@dataclass(frozen=True, slots=True)
class EventRow:
    """A non-line event; `t` is seconds since the start, the event's own `t` is t0 + that."""

    t: float
    event: Event


@dataclass(frozen=True, slots=True)
class EndRow:
    """The last row of a recording that was closed cleanly."""

    t: float
    rows: int


Row = LineRow | EventRow | EndRow


def parse_row(data: bytes, t0: float) -> Row:
    """One row. Raises ValueError (with a short reason) for anything that is not a valid row."""
    try:
        row = json.loads(data)
    except (ValueError, UnicodeDecodeError) as err:
        raise ValueError(f"not JSON ({err})") from err
    if not isinstance(row, dict):
        raise ValueError("not a JSON object")
    try:
        t = float(row.pop("t"))
        if "e" not in row:
            return _line(t, row)
        kind = row.pop("e")
        if kind == "end":
            return EndRow(t, int(row.get("rows", 0)))
        cls = EVENT_TYPES.get(kind)
        if cls is None:
            raise ValueError(f"unknown row kind {kind!r}")
        names = _FIELDS[cls]  # fields a newer host added are ignored, as the docs promise
        args = {k: _DECODE.get((kind, k), _same)(v) for k, v in row.items() if k in names}
        return EventRow(t, cls(t=round(t0 + t, 6), **args))
    except (KeyError, TypeError, binascii.Error) as err:
        raise ValueError(f"bad row ({type(err).__name__}: {err})") from err


def _same(value: Any) -> Any:
    return value


def _line(t: float, row: dict[str, Any]) -> LineRow:
    direction = _DIRECTIONS.get(row["d"])
    if direction is None:
        raise ValueError(f"bad direction {row['d']!r}")
    module = row["m"]
    if not isinstance(module, str):
        raise ValueError("module is not text")
    if "line" in row:
        text = row["line"]
        if not isinstance(text, str):
            raise ValueError("line is not text")
        raw = text.encode("utf-8")
    else:
        raw = base64.b64decode(row["b64"], validate=True)
    return LineRow(t, module, direction, raw)
