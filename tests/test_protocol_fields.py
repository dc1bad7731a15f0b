"""Sensor and STATS lines field by field, LOG messages as free text, odd lines as plain cases."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import (
    BadField,
    BadLine,
    BadLineReason,
    BoardSensors,
    Decoded,
    Decoder,
    DynamixelReading,
    DynamixelSensors,
    Init,
    Log,
    LogLevel,
    MotorSensors,
    Pong,
    Ready,
    Stats,
    Unknown,
    decode_line,
)

INFO, ERROR = LogLevel.INFO, LogLevel.ERROR
MALFORMED, CHECKSUM = BadLineReason.MALFORMED, BadLineReason.CHECKSUM


def bad(text: str, reason: str) -> BadField:
    return BadField(text, reason)


# (line, what it decodes to; a BadLine by its reason alone)
CASES: list[tuple[str, Decoded | BadLineReason | None]] = [
    ("LOG\t1\t[I]\t", Log(1, INFO, "")),
    ("LOG\t1\tI\tmsg\twith\ttabs", Log(1, INFO, "msg\twith\ttabs")),
    ("LOG\t1\t[i]\tx", MALFORMED),
    ("LOG\t1\t[I]", MALFORMED),
    ("LOGS\t1\t[I]\tx", Unknown("LOGS", ("1", "[I]", "x"))),
    ("PONG", Pong(None)),
    ("PONG\t", Pong(None)),
    ("PONG\tx", MALFORMED),
    ("PONG\t5\r", Pong(5)),
    ("PONG\t5\tCS 1x", Pong(5)),  # not a checksum field: digits only
    ("INIT\t3\t4", MALFORMED),
    ("INIT\t3\tCS 200", CHECKSUM),
    ("READY\tCS 373", Ready()),
    ("STATS\tA 1\tCS 9", CHECKSUM),
    ("BSENSE\tTEMP 1.0", BoardSensors(1.0, {})),
    ("BSENSE\t\tTEMP 1", BoardSensors(1.0, {})),
    ("BSENSE\tVBUS 1 2 3", BoardSensors(None, {"VBUS": (1.0, 2.0, 3.0)})),
    ("BSENSE\tTEMP 1\tA 1 2", BoardSensors(1.0, {}, (bad("A 1 2", "A: 2 values, BSENSE has 3"),))),
    ("BSENSE\tTEMP", MALFORMED),
    ("MSENSE\tM0 1.5 2 3 4", MotorSensors({"M0": (1.5, 2.0, 3.0, 4.0)})),
    ("MSENSE\tX0 1 2 3 4", MALFORMED),
    ("MSENSE\tM0  1 2 3 4", MALFORMED),
    ("MSENSE\t", MALFORMED),
    ("DSENSE\tD1 1 2 3 4 2", MALFORMED),
    ("DSENSE\tD1 1.5 2 3 4.5", MALFORMED),
    ("DSENSE\tD1 1 2", MALFORMED),
    ("STATS\t A", MALFORMED),
    ("STATS\tA 1 2", MALFORMED),
    ("\t", None),
    ("WHAT\t1", Unknown("WHAT", ("1",))),
    ("M", Unknown("M", ())),
    ("lower\t1", MALFORMED),
]


@pytest.mark.parametrize(("line", "want"), CASES, ids=[repr(c[0]) for c in CASES])
def test_line_cases(line: str, want: Decoded | BadLineReason | None) -> None:
    got = decode_line(line.encode("ascii"))
    assert Decoder().feed(line.encode("ascii") + b"\n") == ([] if got is None else [got])
    if isinstance(want, BadLineReason):
        assert isinstance(got, BadLine) and got.reason is want and got.detail, got
    else:
        assert got == want


def test_one_bad_servo_keeps_the_other() -> None:
    # issue 16: the bad load of D1 hid D2's 160 °F from the watchdog
    msg = decode_line(b"DSENSE\tD1 86.0 nan 7400 2048 1\tD2 160.0 20 7400 2048 1")
    assert msg == DynamixelSensors(
        {"D2": DynamixelReading(160.0, 20, 7400, 2048, True)},
        (bad("D1 86.0 nan 7400 2048 1", "D1: load 'nan' is not a whole number"),),
    )
    assert msg.bad_fields[0].name == "D1"


def test_one_bad_rail_keeps_the_temperature_and_the_rest() -> None:
    msg = decode_line(b"BSENSE\tTEMP 205.0\tVBUS 5.0 x 1.0\tMP_IN 7.4 1.2 9.0")
    assert msg == BoardSensors(
        205.0,
        {"MP_IN": (7.4, 1.2, 9.0)},
        (bad("VBUS 5.0 x 1.0", "VBUS: amps 'x' is not a number"),),
    )
    no_temp = decode_line(b"BSENSE\tTEMP hot\tMP_IN 7.4 5.0 37.0")
    assert isinstance(no_temp, BoardSensors) and no_temp.temperature is None
    assert no_temp.rails["MP_IN"][2] == 37.0 and no_temp.bad_fields[0].name == "TEMP"


def test_a_counter_is_whole_and_temp_a_float() -> None:
    msg = decode_line(
        b"STATS\tCHKFAIL nan\tF_PARSE inf\tIN_DROP 1e3\tOUT_DROP 1.5\tTEMP 84.5\tS_PARSE 7"
    )
    assert isinstance(msg, Stats)
    assert msg.values == {"TEMP": 84.5, "S_PARSE": 7}
    assert [(b.name, b.reason) for b in msg.bad_fields] == [
        ("CHKFAIL", "CHKFAIL: value 'nan' is not a whole number"),
        ("F_PARSE", "F_PARSE: value 'inf' is not a whole number"),
        ("IN_DROP", "IN_DROP: value '1e3' is not a whole number"),
        ("OUT_DROP", "OUT_DROP: value '1.5' is not a whole number"),
    ]
    nan_temp = decode_line(b"STATS\tTEMP nan")  # a temperature may read nan: the reading says so
    assert isinstance(nan_temp, Stats) and math.isnan(nan_temp.values["TEMP"])


def test_a_line_with_no_usable_field_is_a_bad_line_that_says_why() -> None:
    out = decode_line(b"DSENSE\tD1 86.0 nan 7400 2048 1\tD2 x 20 7400")
    assert isinstance(out, BadLine) and out.reason is MALFORMED
    assert out.detail == "DSENSE: no usable field (D1: load 'nan' is not a whole number)"
    empty = decode_line(b"STATS")
    assert isinstance(empty, BadLine) and empty.detail == "STATS without any field"


def test_old_firmware_servos_and_names_that_are_not_servos() -> None:
    msg = decode_line(b"DSENSE\tD1 95.0 -120 7400\tX2 1 2 3\tD3 80.5 3 7300 100")
    assert isinstance(msg, DynamixelSensors)
    assert msg.servos == {
        "D1": DynamixelReading(95.0, -120, 7400),
        "D3": DynamixelReading(80.5, 3, 7300, 100),
    }
    assert msg.bad_fields == (bad("X2 1 2 3", "'X2' is not a name DSENSE uses"),)


NOISE = b"LOG\t1120\t[E]\tunable to parse incoming message: \xe9\xff"


def test_a_log_quoting_line_noise_is_a_log() -> None:
    # issue 15: the firmware quotes a bad host line raw, non-ASCII bytes and all
    want = Log(1120, ERROR, "unable to parse incoming message: \ufffd\ufffd")
    assert decode_line(NOISE) == want
    assert decode_line(NOISE + b"\r") == want
    assert decode_line(b"LOG\t5\t[W]\tcaf\xc3\xa9") == Log(5, LogLevel.WARNING, "caf\u00e9")
    # in a chunk with other lines; the recorder gets the raw bytes, not the shown text
    pairs = Decoder().feed_lines(b"PONG\t1\n" + NOISE + b"\nPONG\t2\n")
    assert pairs == [(b"PONG\t1", Pong(1)), (NOISE, want), (b"PONG\t2", Pong(2))]


@pytest.mark.parametrize(
    "line",
    [
        b"LOG\t11\xe9\t[E]\tx",  # in the time
        b"LOG\t11\t[\xe9]\tx",  # in the level
        b"DSENSE\tD1 95.0 -120 7400\xe9",
        b"PONG\t5\xff",
        b"\xe9LOG\t1\t[I]\tx",
    ],
)
def test_non_ascii_outside_a_log_message_is_a_bad_line(line: bytes) -> None:
    out = decode_line(line)
    assert out == BadLine(line, MALFORMED, "bytes that are not ASCII")
    assert Decoder().feed(b"INIT\t3\n" + line + b"\n") == [Init(3), out]


def test_a_bad_level_in_a_log_of_line_noise_is_named() -> None:
    out = decode_line(b"LOG\t1\t[Q]\tnoise \xff")
    assert isinstance(out, BadLine) and "level" in out.detail


def test_built_objects_are_ordinary() -> None:
    # Log and DynamixelReading are built through slot descriptors, not __init__: they must
    # still equal, hash, repr and refuse changes like any other
    msgs = Decoder().feed(b"LOG\t1\t[I]\thi\nDSENSE\tD1 1.5 -2 3 4 1\n")
    assert msgs == [
        Log(1, INFO, "hi"),
        DynamixelSensors({"D1": DynamixelReading(1.5, -2, 3, 4, True)}),
    ]
    assert hash(msgs[0]) == hash(Log(1, INFO, "hi"))
    reading = msgs[1].servos["D1"]  # type: ignore[union-attr]
    assert type(reading) is DynamixelReading and reading.is_online
    assert hash(reading) == hash(DynamixelReading(1.5, -2, 3, 4, True))
    with pytest.raises(AttributeError):  # a tuple: as immutable as the frozen dataclasses
        reading.load = 7  # type: ignore[misc]
    assert repr(reading) == (
        "DynamixelReading(temperature_f=1.5, load=-2, voltage_mv=3, position=4, online=True)"
    )
    assert repr(msgs[0]) == "Log(board_ms=1, level=<LogLevel.INFO: 2>, message='hi')"


BASES = [
    "DSENSE\tD1 109.0 -36 7249 516 1\tD2 95.5 86 7255 475 0\tD3 95.0 -120 7400",
    "MSENSE\tM0 843 4.95 0.25 0.25\tM1 937.5 4.95 0.81 0.60",
    "STATS\tHEAP_FREE 100\tTEMP 84.25\tNEW_ONE -3\tCHKFAIL 0",
    "BSENSE\tTEMP 85.33\tVBUS 5.012 0.210 1.052\tMP_IN 7.400 1.250 9.250",
    "LOG\t12\t[E]\tInvalid position requested for 3: 2600 (valid is: 1000 - 2000)",
    "PONG\t99",
]
PIECES = ["\t", " ", "D", "M", "-", ".", "0", "9", "x", "e", "nan", "inf", "\r", "CS ", "\xe9"]


@st.composite
def mutated(draw: st.DrawFn) -> bytes:
    text = draw(st.sampled_from(BASES))
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 3))
        text = text[:at] + draw(st.sampled_from(PIECES)) + text[at + cut :]
    return text.encode("latin-1")


# 400 a run, as the suite's other properties (300): some 65 mutants of each base line with
# one to four edits; each run draws new ones and the example database replays any failure.
@settings(max_examples=400)
@given(mutated())
def test_mutated_lines_are_decoded_field_by_field(raw: bytes) -> None:
    out = decode_line(raw)
    assert repr(Decoder().feed(raw + b"\n")) == repr([] if out is None else [out])
    if isinstance(out, BoardSensors | MotorSensors | DynamixelSensors | Stats):
        fields = raw.decode("ascii").removesuffix("\r").split("\t")[1:]  # as the decoder: one CR
        assert all(b.text in fields and b.reason for b in out.bad_fields)
        readings = (
            {"TEMP"} if isinstance(out, BoardSensors) and out.temperature is not None else set()
        )
        for name in ("rails", "motors", "servos", "values"):
            readings |= set(getattr(out, name, {}))
        assert readings, "a message has one usable field at least"
