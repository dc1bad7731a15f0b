"""Decoder.feed_lines: each line's raw bytes next to its result, split as feed splits."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import (
    BadLine,
    BadLineReason,
    Decoded,
    Decoder,
    Init,
    Log,
    LogLevel,
    Pong,
    Ready,
)
from creature_tui.record.format import LineRow, line_row, parse_row
from creature_tui.session.events import BadLineReceived, LineIO, MessageReceived
from creature_tui.session.ingest import Ingest

PIECES = [
    b"LOG\t1\t[I]\thello\n",
    b"INIT\t3\r\n",
    b"\n",
    b"\t\t\n",
    b"\xff\xfe",
    b"PONG\t5\tCS 1\n",
    b"DSENSE\tD1 1.5 -2 3 4 1\n",
    b"z" * 60,
    b"READY\t1\n",
]


def split_at(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    return [data[a:b] for a, b in itertools.pairwise(points)]


def test_each_line_with_its_result() -> None:
    dec = Decoder()
    assert dec.feed_lines(b"INIT\t3\r\n\nPONG\t") == [(b"INIT\t3\r", Init(3)), (b"", None)]
    assert dec.feed_lines(b"5\nREADY\t1\n") == [(b"PONG\t5", Pong(5)), (b"READY\t1", Ready())]
    assert dec.feed_lines(b"") == [] and dec.feed_lines(b"\n") == [(b"", None)]


def test_over_long_lines_come_whole_then_not_at_all() -> None:
    dec = Decoder(max_line_bytes=8)
    bad = BadLine(b"01234567", BadLineReason.TOO_LONG, "over 8 bytes")
    assert dec.feed_lines(b"0123456789\nINIT\t3\n") == [(b"0123456789", bad), (b"INIT\t3", Init(3))]
    # unfinished: as far as it got, once; the rest of it is dropped with its newline
    assert dec.feed_lines(b"0123456789") == [(b"0123456789", bad)]
    assert dec.feed_lines(b"abc") == []
    assert dec.feed_lines(b"def\nPONG\t1\n") == [(b"PONG\t1", Pong(1))]


@settings(max_examples=300)
@given(
    st.lists(st.sampled_from(PIECES), max_size=20),
    st.lists(st.integers(min_value=0), max_size=12),
    st.sampled_from([30, 80, 4096]),
)
def test_feed_lines_is_feed_with_the_raw_lines(
    picks: list[bytes], cuts: list[int], limit: int
) -> None:
    data = b"".join(picks)
    chunks = split_at(data, cuts)
    plain, paired = Decoder(limit), Decoder(limit)
    fed: list[Decoded] = []
    pairs: list[tuple[bytes, Decoded | None]] = []
    for chunk in chunks:
        fed += plain.feed(chunk)
        pairs += paired.feed_lines(chunk)
    assert repr([d for _, d in pairs if d is not None]) == repr(fed)
    # both keep the same unfinished rest: a newline completes it alike
    rest = paired.feed_lines(b"\n")
    assert repr([d for _, d in rest if d is not None]) == repr(plain.feed(b"\n"))
    # every raw line is a line of the stream, in order (the rest of a long one excepted)
    lines = data.split(b"\n")
    at = 0
    for raw, decoded in pairs:
        while lines[at] != raw and not lines[at].startswith(raw):
            at += 1
        if isinstance(decoded, BadLine) and decoded.reason is BadLineReason.TOO_LONG:
            assert len(raw) > limit and decoded.raw == raw[:limit]
        at += 1


def test_ingest_gives_the_line_then_its_message() -> None:
    ingest = Ingest("A", max_line=16)
    events = ingest.received(2.0, b"INIT\t3\n\nINIT\tx\n" + b"q" * 20)
    assert [type(e) for e in events] == [
        LineIO,
        MessageReceived,
        LineIO,  # the blank line: recorded, nothing to decode
        LineIO,
        BadLineReceived,
        LineIO,  # the unfinished over-long line, as far as it got
        BadLineReceived,
    ]
    assert [e.raw for e in events if isinstance(e, LineIO)] == [
        b"INIT\t3",
        b"",
        b"INIT\tx",
        b"q" * 20,
    ]
    assert events[1].message == Init(3)  # type: ignore[union-attr]
    assert ingest.received(2.5, b"qq\nPONG\t4\n")[1].message == Pong(4)  # type: ignore[union-attr]


def test_a_log_quoting_line_noise_is_a_log_and_the_recording_keeps_its_bytes() -> None:
    # issue 15: the firmware echoes a bad host line raw; it is a LOG, not a bad line
    noise = b"LOG\t1120\t[E]\tunable to parse incoming message: \xe9\xff"
    events = Ingest("A").received(3.0, noise + b"\nLOG\t1121\t[I]\tok\n")
    assert [type(e) for e in events] == [LineIO, MessageReceived, LineIO, MessageReceived]
    log = events[1].message  # type: ignore[union-attr]
    assert isinstance(log, Log) and log.board_ms == 1120 and log.level is LogLevel.ERROR
    assert log.message == "unable to parse incoming message: \ufffd\ufffd"
    line = events[0]
    assert isinstance(line, LineIO) and line.raw == noise
    row = parse_row(line_row(line, 1.0).encode(), 1.0)  # as the recorder writes and reads it
    assert isinstance(row, LineRow) and row.raw == noise
