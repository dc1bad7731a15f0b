"""Round trips: encode_board -> Decoder and encode -> parse_host_line give every message back."""

from __future__ import annotations

import re

from hypothesis import given
from hypothesis import strategies as st

from creature_tui.protocol import (
    BoardMessage,
    BoardSensors,
    Config,
    Decoder,
    DynamixelConfig,
    DynamixelReading,
    DynamixelSensors,
    Estop,
    HostMessage,
    Init,
    Log,
    LogLevel,
    MotorSensors,
    Ping,
    Pong,
    Pos,
    Ready,
    ServoConfig,
    Stats,
    Unknown,
    encode,
    encode_board,
    parse_host_line,
)

KNOWN = {"INIT", "READY", "PONG", "LOG", "BSENSE", "MSENSE", "DSENSE", "STATS"}
CS_FIELD = re.compile(r"CS \d+")
ASCII_TEXT = st.text(st.characters(min_codepoint=0x20, max_codepoint=0x7E), max_size=60)
NAMES = st.text("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_", min_size=1, max_size=10)
FLOATS = st.floats(allow_nan=False, allow_infinity=False)  # repr() survives the text trip
COUNT = st.integers(min_value=0, max_value=2**40)


def _log_message(text: str) -> bool:
    # a message whose last tab-separated part reads `CS <n>` is a checksum field by the spec
    parts = [p for p in text.split("\t") if p]
    return not parts or not CS_FIELD.fullmatch(parts[-1])


LOG_TEXT = st.lists(ASCII_TEXT, max_size=3).map("\t".join).filter(_log_message)
RAILS = st.dictionaries(NAMES.filter(lambda n: n != "TEMP"), st.tuples(FLOATS, FLOATS, FLOATS))
READING = st.one_of(
    # every value given: builds() would fill the defaults of a NamedTuple too
    st.builds(DynamixelReading, FLOATS, st.integers(-2048, 2048), COUNT, st.none(), st.none()),
    st.builds(DynamixelReading, FLOATS, st.integers(), COUNT, COUNT, st.none()),
    st.builds(DynamixelReading, FLOATS, st.integers(), COUNT, COUNT, st.booleans()),
)
UNKNOWN_FIELD = ASCII_TEXT.filter(lambda f: f.strip(" ") == f and f and not CS_FIELD.fullmatch(f))

BOARD: st.SearchStrategy[BoardMessage] = st.one_of(
    st.builds(Init, COUNT),
    st.just(Ready()),
    st.builds(Pong, st.none() | COUNT),
    st.builds(Log, COUNT, st.sampled_from(LogLevel), LOG_TEXT),
    # a sensor or STATS line needs one field at least: an empty one is a bad line
    st.builds(BoardSensors, FLOATS, RAILS),
    st.builds(BoardSensors, st.none(), RAILS.filter(bool)),
    st.builds(
        MotorSensors,
        st.dictionaries(
            st.integers(0, 7).map(lambda n: f"M{n}"),
            st.tuples(FLOATS | COUNT, FLOATS, FLOATS, FLOATS),
            min_size=1,
        ),
    ),
    st.builds(
        DynamixelSensors,
        st.dictionaries(st.integers(1, 253).map(lambda n: f"D{n}"), READING, min_size=1),
    ),
    # counters are whole; TEMP is the float among them
    st.builds(Stats, st.dictionaries(NAMES.filter(lambda n: n != "TEMP"), COUNT, min_size=1)),
    st.builds(lambda v, t: Stats({**v, "TEMP": t}), st.dictionaries(NAMES, COUNT), FLOATS),
    st.builds(
        Unknown,
        NAMES.filter(lambda n: n not in KNOWN),
        st.lists(UNKNOWN_FIELD, max_size=5).map(tuple),
    ),
)


def _same_order(a: object, b: object) -> None:
    for name in ("rails", "motors", "servos", "values"):
        if hasattr(a, name):
            assert list(getattr(a, name)) == list(getattr(b, name))


@given(st.lists(BOARD, min_size=1, max_size=8), st.integers(min_value=1, max_value=64))
def test_board_messages_survive_the_wire(msgs: list[BoardMessage], chunk: int) -> None:
    data = b"".join(encode_board(m) for m in msgs)
    dec = Decoder()
    out = []
    for i in range(0, len(data), chunk):
        out += dec.feed(data[i : i + chunk])
    assert out == msgs
    for got, want in zip(out, msgs, strict=True):
        _same_order(got, want)


SERVO = st.builds(
    lambda pin, a, b: ServoConfig(pin, min(a, b), max(a, b)),
    st.integers(0, 7),
    st.integers(1, 20000),
    st.integers(1, 20000),
)
DYNAMIXEL = st.builds(
    lambda ident, a, b, v: DynamixelConfig(ident, min(a, b), max(a, b), v),
    st.integers(1, 253),
    st.integers(0, 4095),
    st.integers(0, 4095),
    st.integers(0, 267),
)
POSITION = st.one_of(
    st.tuples(st.integers(0, 7).map(str), st.integers(1, 20000)),
    st.tuples(st.integers(1, 253).map(lambda n: f"D{n}"), st.integers(0, 4095)),
)
# 8 CONFIG fields and 24 POS fields fit in 255 characters whatever their numbers
HOST: st.SearchStrategy[HostMessage] = st.one_of(
    st.builds(Config, st.lists(SERVO | DYNAMIXEL, min_size=1, max_size=8).map(tuple)),
    st.builds(Pos, st.lists(POSITION, min_size=1, max_size=24).map(tuple)),
    st.builds(Ping, st.integers(0, 10**12)),
    st.just(Estop()),
)


@given(HOST)
def test_host_messages_survive_the_wire(msg: HostMessage) -> None:
    line = encode(msg)
    assert line.endswith(b"\n") and len(line) - 1 <= 255
    assert parse_host_line(line[:-1]) == msg
    assert parse_host_line(line[:-1] + b"\r") == msg


@given(
    st.lists(st.tuples(st.integers(0, 7).map(str), st.integers(1, 20000)), min_size=27, max_size=27)
)
def test_pwm_only_frames_of_27_always_fit(positions: list[tuple[str, int]]) -> None:
    pos = Pos(tuple(positions))
    assert parse_host_line(encode(pos)[:-1]) == pos
