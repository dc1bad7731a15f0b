"""parse_host_line: every encode vector parses back; bad host lines are refused with a reason."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from creature_tui.errors import RemoteProtocolError
from creature_tui.protocol import Bell, Estop, Ping, Pos, encode, parse_host_line

VECTORS: dict[str, Any] = json.loads((Path(__file__).parent / "vectors.json").read_text())


@pytest.mark.parametrize("vec", VECTORS["encode"], ids=lambda v: v["name"])
def test_encode_vector_parses_back(vec: dict[str, Any]) -> None:
    line = vec["line"].encode("latin-1")
    msg = parse_host_line(line[:-1])
    assert encode(msg) == line


def test_crlf_and_bell() -> None:
    assert parse_host_line(b"ESTOP\t1\tCS 453\r") == Estop()
    assert parse_host_line(b"\x07") == Bell()


def test_strtok_double_tabs_are_one_separator() -> None:
    body = b"POS\t\t0 1500"
    line = body + b"\tCS " + str(sum(body)).encode()
    assert parse_host_line(line) == Pos((("0", 1500),))


def _line(body: str) -> bytes:
    raw = body.encode("latin-1")
    return raw + b"\tCS " + str(sum(raw) % 65536).encode()


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        (b"", "blank line"),
        (b"PING\t1734200000\tCS 809", "checksum mismatch: 809 != 808"),
        (b"PING\t1734200000", "no trailing 'CS <n>'"),
        (_line("WIBBLE\t1"), "unknown host message type"),
        (_line("CONFIG\tSTEPPER 1 2 3"), "unknown motor type: STEPPER"),
        (_line("CONFIG"), "CONFIG needs at least one motor"),
        (_line("POS"), "POS needs at least one motor"),
        (_line("POS\t8 1500"), "POS: '8' is not a PWM pin 0-7"),
        (_line("POS\t07 1500"), "POS: '07' is not a PWM pin 0-7"),  # the board would read 0
        (_line("POS\tD254 100"), "POS: 'D254' is not a Dynamixel id D1-D253"),
        (_line("POS\tD5 4096"), "POS D5 position 4096 is outside 0-4095"),
        (_line("POS\t0 +1500"), "POS 0 value '+1500' is not a whole number"),
        (_line("POS\t01500"), "is not '<pin> <value>'"),
        (_line("CONFIG\tSERVO 0 0 2000"), "servo 0 min_us 0 is outside"),
        (_line("CONFIG\tSERVO 0 1000"), "SERVO needs <pin> <min_us> <max_us>"),
        (_line("CONFIG\tSERVO 0 1000 x"), "SERVO max_us 'x' is not a whole number"),
        (_line("CONFIG\tDYNAMIXEL 1 10 5 100"), "min_pos 10 > max_pos 5"),
        (_line("CONFIG\tDYNAMIXEL 1 0 5 268"), "profile_velocity 268 is outside 0-267"),
        (_line("CONFIG\tDYNAMIXEL 0 0 5 20"), "dynamixel id 0 is outside 1-253"),
        (_line("PING\t1\t2"), "PING needs exactly one"),
        (_line("PING\tsoon"), "is not a whole number"),
        (_line("POS\t0 1500\x07"), "control character"),
        (_line("POS\t0 1500\xe9"), "not ASCII"),
        (_line("POSITION\t0 1500"), "message type 'POSITION' must be 1-7 chars"),
        (
            _line("POS\t" + "\t".join("0 1500" for _ in range(28))),
            "POS: 28 data fields, the board reads at most 27",
        ),
        (_line("POS\t0 " + "1" * 40), "the board cuts fields at 39"),
        (_line("PING" + ("\t" + "x" * 35) * 7), "the board discards lines over 255"),
    ],
)
def test_refusals_name_the_reason(line: bytes, reason: str) -> None:
    with pytest.raises(RemoteProtocolError) as info:
        parse_host_line(line)
    assert reason in str(info.value)


def test_estop_needs_only_its_type() -> None:
    assert parse_host_line(_line("ESTOP")) == Estop()
    assert parse_host_line(_line("PING\t0")) == Ping(0)
