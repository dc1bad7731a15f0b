"""The decoder's fast paths give exactly what the reference parser gives, line for line."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from impls import IMPLS, using

from creature_tui.protocol import (
    BoardSensors,
    Decoder,
    DynamixelReading,
    DynamixelSensors,
    Log,
    LogLevel,
    MotorSensors,
    Pong,
    Stats,
    decode_line,
)
from creature_tui.protocol.board_parsers import decode_reference
from creature_tui.protocol.fast_parsers import KINDS


@pytest.fixture(autouse=True, scope="module", params=IMPLS)
def impl(request: pytest.FixtureRequest) -> Iterator[str]:
    """Every test here runs with the C hot loop and with the pure Python one."""
    with using(request.param):
        yield request.param


VECTORS: dict[str, Any] = json.loads((Path(__file__).parent / "vectors.json").read_text())
BASES: list[bytes] = [v["line"].encode("latin-1").rstrip(b"\n") for v in VECTORS["decode"]] + [
    b"DSENSE\tD1 109.0 -36 7249 516 1\tD2 95.5 86 7255 475 0",
    b"DSENSE\tD1 95.0 -120 7400\tD2 93.5 50 7350",
    b"DSENSE\tD1 95.0 -120 7400 12\tD2 93.5 50 7350 1 1",
    b"MSENSE\tM0 843 4.95 0.25 0.25\tM1 937.5 4.95 0.81 0.60",
    b"STATS\tHEAP_FREE 100\tTEMP 84.25\tNEW_ONE -3",
    b"BSENSE\tTEMP 85.33\tVBUS 5.012 0.210 1.052\tMP_IN 7.400 1.250 9.250",
    b"LOG\t12\t[E]\tInvalid position requested for 3: 2600 (valid is: 1000 - 2000)",
    b"PONG\t99",
]
PIECES = ["\t", " ", "D", "M", "-", ".", "0", "1", "9", "x", "e", "+", "_", "\r", "CS ", "\t\t"]


def same(raw: bytes) -> None:
    fast, ref = decode_line(raw), decode_reference(raw)
    # repr, not ==: it also tells 512 from 512.0 and sees the order of the names
    assert repr(fast) == repr(ref), raw
    streamed = Decoder().feed(raw + b"\n")
    assert repr(streamed) == repr([] if ref is None else [ref]), raw


def test_every_base_line() -> None:
    for raw in BASES:
        same(raw)
        same(raw + b"\r")
        same(raw + b"\r\r")  # only one \r is the line end's


def reference_of(lines: list[bytes]) -> list[object]:
    return [m for m in map(decode_reference, lines) if m is not None]


def test_a_crlf_block_is_its_lines() -> None:
    lines = [*BASES, b"\tINI\r", b"", b"PONG\t3\r"]
    data = b"\r\n".join(lines) + b"\r\n"
    assert repr(Decoder().feed(data)) == repr(reference_of(data.split(b"\n")[:-1]))


@st.composite
def mutated(draw: st.DrawFn) -> bytes:
    text = draw(st.sampled_from(BASES)).decode("latin-1")
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 3))
        text = text[:at] + draw(st.sampled_from(PIECES)) + text[at + cut :]
    return text.encode("latin-1")


@settings(max_examples=1500)
@given(mutated())
def test_mutated_lines_agree(raw: bytes) -> None:
    same(raw)


@given(st.sampled_from(KINDS), st.text(" \t-.0123456789DMx[]IEW", max_size=40))
def test_random_bodies_agree(kind: str, body: str) -> None:
    same(f"{kind}\t{body}".encode("ascii"))


def test_fast_built_objects_are_ordinary() -> None:
    # built through slot descriptors, not __init__: they must still equal, hash and repr alike
    msgs = Decoder().feed(
        b"LOG\t1\t[I]\thi\nPONG\t5\nDSENSE\tD1 1.5 -2 3 4 1\nMSENSE\tM0 1 2.0 3.0 4.0\n"
        b"BSENSE\tTEMP 1.0\tVBUS 1.0 2.0 3.0\nSTATS\tA 1\tTEMP 2.5\n"
    )
    assert msgs == [
        Log(1, LogLevel.INFO, "hi"),
        Pong(5),
        DynamixelSensors({"D1": DynamixelReading(1.5, -2, 3, 4, True)}),
        MotorSensors({"M0": (1, 2.0, 3.0, 4.0)}),
        BoardSensors(1.0, {"VBUS": (1.0, 2.0, 3.0)}),
        Stats({"A": 1, "TEMP": 2.5}),
    ]
    assert hash(msgs[0]) == hash(Log(1, LogLevel.INFO, "hi"))
    reading = msgs[2].servos["D1"]  # type: ignore[attr-defined]
    assert type(reading) is DynamixelReading and reading.is_online
    assert hash(reading) == hash(DynamixelReading(1.5, -2, 3, 4, True))
    with pytest.raises(dataclasses.FrozenInstanceError):
        reading.load = 7
    assert repr(msgs[1]) == "Pong(board_ms=5)"


@settings(max_examples=300)
@given(st.lists(st.tuples(mutated(), st.sampled_from([b"\n", b"\r\n"])), max_size=12))
def test_mutated_blocks_agree(picks: list[tuple[bytes, bytes]]) -> None:
    # whole blocks take the chunk-level road (one check for \r, CS and length per chunk)
    data = b"".join(line + end for line, end in picks)
    lines = data.split(b"\n")[:-1]
    assert repr(Decoder().feed(data)) == repr(reference_of(lines))
