"""The encoder refuses, naming the limit, every line the board would mangle; it never truncates."""

from __future__ import annotations

import pytest

from creature_tui.errors import LocalProtocolError
from creature_tui.protocol import (
    Bell,
    Config,
    DynamixelConfig,
    DynamixelReading,
    DynamixelSensors,
    Estop,
    HostMessage,
    Ping,
    Pos,
    ServoConfig,
    checksum,
    encode,
    encode_board,
    frame,
    limits,
    parse_host_line,
)


def refused(msg: HostMessage, *words: str) -> str:
    with pytest.raises(LocalProtocolError) as info:
        encode(msg)
    text = str(info.value)
    for word in words:
        assert word in text, f"{word!r} not in {text!r}"
    return text


def test_bell_is_one_byte() -> None:
    assert encode(Bell()) == b"\x07"


def test_checksum_wraps_at_65536() -> None:
    assert checksum("~" * 600) == (126 * 600) % 65536
    assert checksum(b"") == 0


def test_27_motors_fit_and_28_do_not() -> None:
    ids = range(1, 29)
    line = encode(Pos(tuple((f"D{i}", 1) for i in ids[:27])))
    assert len(line) - 1 <= limits.LINE_MAX_CHARS
    assert line.count(b"\t") == 28
    refused(Pos(tuple((f"D{i}", 1) for i in ids)), "28 data fields", "27")


def test_long_line_refused_never_truncated() -> None:
    # 25 Dynamixels with four-digit positions: the fields fit, the line does not
    msg = Pos(tuple((f"D{100 + i}", 4000 + i) for i in range(25)))
    text = refused(msg, "POS", "255")
    assert "discards" in text


def test_long_config_refused() -> None:
    motors = tuple(DynamixelConfig(200 + i, 1000, 4000, 267) for i in range(12))
    text = refused(Config(motors), "CONFIG", "255")
    assert "discards" in text


def test_field_over_39_chars_refused() -> None:
    body = "LOGTEXT\t" + "x" * 40
    with pytest.raises(LocalProtocolError, match="39"):
        frame(body)
    assert frame("PING\t" + "1" * 39).startswith(b"PING\t" + b"1" * 39 + b"\tCS ")


@pytest.mark.parametrize(
    ("msg", "words"),
    [
        (Pos(()), ("POS", "at least one")),
        (Config(()), ("CONFIG", "at least one")),
        (Pos((("8", 1500),)), ("'8'", "0-7")),
        (Pos((("-1", 1500),)), ("'-1'", "0-7")),
        (Pos((("07", 1500),)), ("'07'", "0-7")),  # the board reads a pin's first digit only
        (Pos((("²", 1500),)), ("'²'", "0-7")),
        (Pos((("D05", 100),)), ("D1-D253",)),
        (Pos((("0", 0),)), ("pulse", "1-20000")),
        (Pos((("0", 20001),)), ("pulse", "1-20000")),
        (Pos((("D0", 100),)), ("D1-D253",)),
        (Pos((("D254", 100),)), ("D1-D253",)),
        (Pos((("Dx", 100),)), ("D1-D253",)),
        (Pos((("D5", 4096),)), ("position", "0-4095")),
        (Pos((("D5", -1),)), ("position", "0-4095")),
        (Pos((("0", 1500.5),)), ("whole number",)),  # type: ignore[arg-type]
        (Pos((("0", True),)), ("whole number",)),
        (Config((ServoConfig(8, 1000, 2000),)), ("servo pin", "0-7")),
        (Config((ServoConfig(0, 0, 2000),)), ("min_us", "1-20000")),
        (Config((ServoConfig(0, 1000, 0),)), ("max_us", "1-20000")),
        (Config((ServoConfig(0, 2000, 1000),)), ("min_us 2000 > max_us 1000",)),
        (Config((DynamixelConfig(0, 0, 10, 0),)), ("dynamixel id", "1-253")),
        (Config((DynamixelConfig(254, 0, 10, 0),)), ("dynamixel id", "1-253")),
        (Config((DynamixelConfig(1, 0, 4096, 0),)), ("max_pos", "0-4095")),
        (Config((DynamixelConfig(1, 20, 10, 0),)), ("min_pos 20 > max_pos 10",)),
        (Config((DynamixelConfig(1, 0, 10, 268),)), ("profile_velocity", "0-267")),
        (Config((DynamixelConfig(1, 0, 10, -1),)), ("profile_velocity", "0-267")),
        (Ping(-1), ("PING", "0-")),
        (Pos((("٣", 1500),)), ("0-7",)),  # a digit, but not one the board reads
    ],
    ids=repr,
)
def test_refusals_name_the_limit(msg: HostMessage, words: tuple[str, ...]) -> None:
    refused(msg, *words)


@pytest.mark.parametrize(
    ("body", "word"),
    [
        ("PING\tcafé", "ASCII"),
        ("PING\t1\n", "control"),
        ("PING\t1\x00", "control"),
        ("PING\t1\x07", "control"),
        ("PING\t\t1", "empty field"),
        ("", "message type"),
        ("POSITION\t1", "1-7"),
    ],
)
def test_frame_refusals(body: str, word: str) -> None:
    with pytest.raises(LocalProtocolError, match=word):
        frame(body)


def test_edges_are_accepted() -> None:
    msg = Config((ServoConfig(7, 1, 20000), DynamixelConfig(253, 0, 4095, 267)))
    assert parse_host_line(encode(msg)[:-1]) == msg
    pos = Pos((("0", 1), ("7", 20000), ("D1", 0), ("D253", 4095)))
    assert parse_host_line(encode(pos)[:-1]) == pos
    assert encode(Estop()) == b"ESTOP\t1\tCS 453\n"


def test_encode_board_refuses_online_without_position() -> None:
    reading = DynamixelReading(90.0, 1, 7400, None, True)
    with pytest.raises(LocalProtocolError, match="online"):
        encode_board(DynamixelSensors({"D1": reading}))
