"""The engine's handshake filter: only INIT/READY/PONG lines, whatever the chunking."""

from __future__ import annotations

import itertools

from hypothesis import given
from hypothesis import strategies as st
from test_session_link import make_link

from creature_tui.protocol import limits
from creature_tui.session.modport import ModulePort

KINDS = (b"INIT", b"READY", b"PONG")


def port() -> ModulePort:
    return ModulePort(make_link())


def test_only_handshake_lines_come_out() -> None:
    m = port()
    data = b"LOG\t1\t[I]\tPONG in a log\nINIT\t4\nSTATS\tA 1\nPONG\t5\r\nREADY\t1\nBSENSE\tTEMP 1"
    assert m.lines(data, KINDS) == [b"INIT\t4", b"PONG\t5\r", b"READY\t1"]
    assert m.partial == b"BSENSE\tTEMP 1"


def test_a_flood_chunk_without_any_keeps_its_partial_line() -> None:
    m = port()
    assert m.lines(b"LOG\t1\t[I]\tx\nMSENSE\tM0 1 2 3 4\nREA", KINDS) == []
    assert m.lines(b"DY\t1\nLOG", KINDS) == [b"READY\t1"]
    assert m.partial == b"LOG"


def test_an_over_long_partial_line_is_dropped() -> None:
    m = port()
    assert m.lines(b"x" * (limits.BOARD_LINE_MAX_BYTES + 1), KINDS) == []
    assert m.partial == b""


@given(st.lists(st.integers(0, 200), max_size=8))
def test_any_chunking_gives_the_same_lines(cuts: list[int]) -> None:
    data = b"LOG\t1\t[I]\thi\nINIT\t3\nDSENSE\tD1 1 2 3\nPONG\t9\nSTATS\tA 1\nREADY\t1\n" * 3
    points = sorted({0, len(data), *(c % len(data) for c in cuts)})
    m = port()
    got = [line for a, b in itertools.pairwise(points) for line in m.lines(data[a:b], KINDS)]
    assert got == [b"INIT\t3", b"PONG\t9", b"READY\t1"] * 3
