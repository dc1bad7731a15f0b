"""The recording file format: one JSON object per line; events to rows and rows back to events."""

from __future__ import annotations

import base64
import binascii
import datetime as dt
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from creature_tui import __version__
from creature_tui.config.model import MODULES, Creature, Motor, MotorKind
from creature_tui.errors import RecordingError
from creature_tui.record import codec
from creature_tui.session.events import (
    ArmedChanged,
    Direction,
    EstopSent,
    Event,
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

# The events a recording keeps besides lines, by the shared codec's names. MessageReceived
# and BadLineReceived are not kept: replay derives them from the lines, as the live session did.
EVENT_NAMES: dict[type, str] = {
    cls: codec.NAMES[cls]
    for cls in (LinkStateChanged, PingMeasured, ModuleLost, ArmedChanged, EstopSent, Notice,
                SafetyAlert, StaleChanged, SessionError)
}  # fmt: skip
RECORDED: frozenset[type] = frozenset((LineIO, *EVENT_NAMES))
# Row times: finite, and within what a recording can span. A row a little before t0 is
# real (a line read just before the recording started); 1e300 or inf would stall a replay.
T_EARLIEST = -60.0
T_LATEST = 1e7  # 116 days
_DIRECTIONS = {"in": Direction.IN, "out": Direction.OUT}
dumps = json.JSONEncoder(ensure_ascii=False, separators=(",", ":")).encode
_string: Callable[[str], str] = json.encoder.encode_basestring  # JSON string literal (C)
_MODULES: dict[str, str] = {}  # module letter -> its JSON literal


def header(
    creature_name: str | None, ports: Mapping[str, str], t0: float, creature: Creature | None = None
) -> dict[str, Any]:
    """The first row: what was recorded, where, when (wall clock) and by which host.

    With `creature`, its motors too, as a creature file writes them, so that a replay
    or an export names every motor without the file.
    """
    row = {
        "format": FORMAT,
        "version": VERSION,
        "creature": creature_name,
        "ports": dict(ports),
        "started": dt.datetime.now(dt.UTC).isoformat(timespec="microseconds"),
        "t0": t0,
        "host": f"creature-tui {__version__}",
    }
    if creature is not None and creature.motors:
        row["motors"] = [_motor_entry(m) for m in creature.motors]
    return row


def _motor_entry(m: Motor) -> dict[str, Any]:
    """One motor in our YAML creature file's words (config.parse_creature reads it back)."""
    pin_key = "dxl_id" if m.kind is MotorKind.DYNAMIXEL else "pin"
    return {"id": m.id, "name": m.name, "type": m.kind.value, "module": m.module, pin_key: m.pin,
            "min": m.min, "max": m.max, "smoothing": m.smoothing, "inverted": m.inverted,
            "default": m.default_position.value}  # fmt: skip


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


def event_row(event: Event, t0: float) -> str:
    """A row for one of the non-line events in EVENT_NAMES: `t`, `e`, then its fields."""
    fields = codec.RECORDING.to_json(event)
    del fields["t"]
    return dumps({"t": round(event.t - t0, 6), **fields})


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
    motors: object = None  # the creature's motors as recorded (a list), if the header has them


def _json(data: bytes) -> Any:
    """One row's JSON. Raises ValueError for one nested past the decoder's recursion limit,
    which no row of ours comes near (json's C decoder raises RecursionError there)."""
    try:
        return json.loads(data)
    except RecursionError:
        raise ValueError("nested too deep") from None


def parse_header(data: bytes) -> Header:
    """Raises RecordingError when `data` is not the header row of a recording we can read."""
    try:
        row = _json(data)
        if not isinstance(row, dict) or row.get("format") != FORMAT:
            raise ValueError("not a creature-tui recording")
        version = int(row["version"])
        if version > VERSION:
            raise ValueError(f"format version {version} is newer than this host reads ({VERSION})")
        t0 = row.get("t0", 0.0)
        if not isinstance(t0, int | float) or isinstance(t0, bool) or not math.isfinite(t0):
            raise ValueError(f"t0 {t0!r} is not a finite number")
        creature = row.get("creature")
        if creature is not None and not isinstance(creature, str):
            raise ValueError(f"creature {creature!r} is not a name")
        ports = {str(k): str(v) for k, v in row.get("ports", {}).items()}
        wrong = [m for m in ports if m not in MODULES]
        if wrong:
            raise ValueError(f"ports: {wrong[0]!r} is not a module ({', '.join(MODULES)})")
        return Header(
            creature,
            ports,
            str(row.get("started", "")),
            float(t0),
            str(row.get("host", "")),
            version,
            row.get("motors"),
        )
    except (ValueError, KeyError, TypeError, AttributeError, OverflowError) as err:
        raise RecordingError(f"bad recording header (row 1): {err}") from err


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
        row = _json(data)
    except (ValueError, UnicodeDecodeError) as err:
        raise ValueError(f"not JSON ({err})") from err
    if not isinstance(row, dict):
        raise ValueError("not a JSON object")
    try:
        t = _row_time(row.pop("t"))
        if "e" not in row:
            return _line(t, row)
        kind = row.pop("e")
        if kind == "end":
            rows = row.get("rows", 0)
            if not isinstance(rows, int) or isinstance(rows, bool):
                raise ValueError(f"end: rows {rows!r} is not a whole number")
            return EndRow(t, rows)
        # Fields a newer host added are ignored, as the docs promise; each known one is checked.
        return EventRow(t, codec.RECORDING.from_json(kind, row, round(t0 + t, 6)))
    except (KeyError, TypeError, binascii.Error) as err:
        raise ValueError(f"bad row ({type(err).__name__}: {err})") from err


def _row_time(value: Any) -> float:
    if not isinstance(value, int | float) or isinstance(value, bool):
        raise ValueError(f"t {value!r} is not a number")
    if not T_EARLIEST <= value <= T_LATEST:  # also refuses NaN and the infinities
        raise ValueError(f"t {value:g} is not a time within the recording "
                         f"({T_EARLIEST:g} to {T_LATEST:g} s)")  # fmt: skip
    return float(value)


def _line(t: float, row: dict[str, Any]) -> LineRow:
    direction = _DIRECTIONS.get(row["d"])
    if direction is None:
        raise ValueError(f"bad direction {row['d']!r}")
    module = row["m"]
    if not isinstance(module, str):
        raise ValueError("module is not text")
    if module not in MODULES:
        raise ValueError(f"module {module!r} is not a module ({', '.join(MODULES)})")
    if "line" in row:
        text = row["line"]
        if not isinstance(text, str):
            raise ValueError("line is not text")
        raw = text.encode("utf-8")
    else:
        raw = base64.b64decode(row["b64"], validate=True)
    return LineRow(t, module, direction, raw)
