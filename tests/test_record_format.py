"""Recording rows: every event kind survives a row and back; odd bytes come back exactly."""

from __future__ import annotations

import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from creature_tui.errors import RecordingError
from creature_tui.protocol import LinkState
from creature_tui.record import format as fmt
from creature_tui.session import (
    ArmedChanged,
    Direction,
    EstopSent,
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

T0 = 1000.0

EVENTS = [
    LinkStateChanged("A", T0 + 1.5, LinkState.READY, "READY: loaded", 4),
    LinkStateChanged("B", T0 + 1.5, LinkState.WAITING_INIT),
    PingMeasured("A", T0 + 2.0, 0.0125),
    ModuleLost("A", T0 + 3.0, True, 2.5),
    ArmedChanged(T0 + 4.0, True, "operator"),
    EstopSent(T0 + 5.0, ("A", "B"), "space bar"),
    Notice("A", T0 + 6.0, Level.WARNING, "CONFIG resent", "config-resent"),
    Notice(None, T0 + 6.5, Level.ERROR, "ünïcode ✓ text", "info"),
    SafetyAlert(T0 + 7.0, "A.MP_IN.W", 31.5, 30.0, "limit", "motor power over 30 W"),
    StaleChanged("A", T0 + 8.0, "DSENSE", True, 1.25),
    SessionError(None, T0 + 9.0, "listener failed: boom", "ValueError('boom')"),
]


@pytest.mark.parametrize("event", EVENTS, ids=lambda e: type(e).__name__)
def test_event_rows_round_trip(event: object) -> None:
    row = fmt.parse_row(fmt.event_row(event, T0).encode(), T0)  # type: ignore[arg-type]
    assert isinstance(row, fmt.EventRow)
    assert row.event == event
    assert row.t == pytest.approx(event.t - T0)  # type: ignore[attr-defined]


@pytest.mark.parametrize(
    ("raw", "key"),
    [
        (b"BSENSE\tTEMP 85.20\tVBUS 5.0 0.1 0.5", "line"),
        (b"\x07", "line"),
        (b"", "line"),
        (b"LOG\t12\t[I]\tcaf\xc3\xa9", "line"),  # valid UTF-8 stays readable
        (b"garbage\xff\xfe\x00junk", "b64"),
        (b"\x80", "b64"),
        (b'quote " backslash \\ tab \t cr \r', "line"),
    ],
)
def test_line_rows_keep_the_bytes_exactly(raw: bytes, key: str) -> None:
    text = fmt.line_row(LineIO("A", T0 + 0.25, Direction.IN, raw), T0)
    assert key in json.loads(text)
    row = fmt.parse_row(text.encode(), T0)
    assert row == fmt.LineRow(0.25, "A", Direction.IN, raw)


@given(st.binary(max_size=200), st.sampled_from([Direction.IN, Direction.OUT]))
def test_any_bytes_round_trip(raw: bytes, direction: Direction) -> None:
    raw = raw.replace(b"\n", b"")  # a line never holds its own newline
    text = fmt.line_row(LineIO("A", T0, direction, raw), T0)
    assert "\n" not in text
    assert fmt.parse_row(text.encode(), T0) == fmt.LineRow(0.0, "A", direction, raw)


def test_row_time_keeps_microseconds() -> None:
    text = fmt.line_row(LineIO("A", T0 + 12.3456789, Direction.OUT, b"PING\t1"), T0)
    assert json.loads(text)["t"] == 12.345679


@pytest.mark.parametrize(
    "data",
    [
        b"{not json",
        b"[1, 2]",
        b'{"m": "A", "d": "in", "line": "x"}',  # no time
        b'{"t": 1, "m": "A", "d": "sideways", "line": "x"}',
        b'{"t": 1, "m": "A", "d": "in", "b64": "***"}',
        b'{"t": 1, "m": 7, "d": "in", "line": "x"}',
        b'{"t": 1, "e": "link", "module": "A", "state": "NOWHERE"}',
        b'{"t": 1, "e": "ping", "module": "A"}',  # missing rtt
        b'{"t": 1, "e": "warp", "module": "A"}',
        b'{"t": "soon", "m": "A", "d": "in", "line": "x"}',
    ],
)
def test_bad_rows_raise_value_error(data: bytes) -> None:
    with pytest.raises(ValueError):
        fmt.parse_row(data, T0)


def test_header_round_trip_and_refusals() -> None:
    head = fmt.header("Heron", {"A": "/dev/ttyACM0"}, T0)
    parsed = fmt.parse_header(fmt.dumps(head).encode())
    assert (parsed.creature, parsed.ports, parsed.t0, parsed.version) == (
        "Heron",
        {"A": "/dev/ttyACM0"},
        T0,
        fmt.VERSION,
    )
    assert parsed.started.endswith("+00:00")
    with pytest.raises(RecordingError, match="not a creature-tui recording"):
        fmt.parse_header(b'{"t": 1, "m": "A"}')
    newer = dict(head, version=fmt.VERSION + 1)
    with pytest.raises(RecordingError, match="newer"):
        fmt.parse_header(fmt.dumps(newer).encode())


def test_unknown_fields_are_ignored() -> None:
    """A newer host may add fields; this one still reads the row."""
    row = fmt.parse_row(b'{"t": 1, "e": "ping", "module": "A", "rtt": 0.5, "new": 2}', T0)
    assert row == fmt.EventRow(1.0, PingMeasured("A", T0 + 1, 0.5))
    line = fmt.parse_row(b'{"t": 1, "m": "A", "d": "in", "line": "x", "new": 2}', T0)
    assert line == fmt.LineRow(1.0, "A", Direction.IN, b"x")
