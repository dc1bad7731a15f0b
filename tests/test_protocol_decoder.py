"""The streaming decoder: any chunking, any garbage, never raises, a bad line costs only itself."""

from __future__ import annotations

import itertools
import json
import random
from pathlib import Path
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import (
    BadLine,
    BadLineReason,
    Decoded,
    Decoder,
    DynamixelSensors,
    Init,
    Log,
    LogLevel,
    Pong,
    Ready,
    Unknown,
    decode_line,
)

VECTORS: dict[str, Any] = json.loads((Path(__file__).parent / "vectors.json").read_text())
LINES: list[bytes] = [v["line"].encode("latin-1") for v in VECTORS["decode"]]
STREAM = b"".join(LINES)


def feed_chunks(chunks: list[bytes], dec: Decoder | None = None) -> list[Decoded]:
    dec = dec or Decoder()
    out: list[Decoded] = []
    for chunk in chunks:
        out += dec.feed(chunk)
    return out


def split_at(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts})
    bounds = [0, *points, len(data)]
    return [data[a:b] for a, b in itertools.pairwise(bounds)]


WHOLE = Decoder().feed(STREAM)


def test_whole_stream_gives_one_event_per_nonblank_line() -> None:
    assert len(WHOLE) == len(LINES) - 1  # the one blank line is skipped
    assert [m for line in LINES for m in Decoder().feed(line)] == WHOLE


def test_byte_by_byte_is_the_same() -> None:
    assert feed_chunks([STREAM[i : i + 1] for i in range(len(STREAM))]) == WHOLE


@given(st.lists(st.integers(min_value=0), max_size=40))
def test_any_chunking_is_the_same(cuts: list[int]) -> None:
    assert feed_chunks(split_at(STREAM, cuts)) == WHOLE


def test_crlf_and_lf_agree() -> None:
    crlf = STREAM.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
    assert Decoder().feed(crlf) == WHOLE


def test_partial_line_waits_for_its_newline() -> None:
    dec = Decoder()
    assert dec.feed(b"INIT\t") == []
    assert dec.feed(b"4") == []
    assert dec.feed(b"\r") == []
    assert dec.feed(b"\nREA") == [Init(4)]
    assert dec.feed(b"DY\t1\n") == [Ready()]
    assert dec.feed(b"\n") == []  # nothing was left over


def test_garbage_after_the_stream_is_counted_not_fatal() -> None:
    out = Decoder().feed(STREAM + b"\xff\x00garbage here\n\x01\x02\n" + b"PONG\t5\n")
    assert out[: len(WHOLE)] == WHOLE
    tail = out[len(WHOLE) :]
    assert [type(m) for m in tail] == [BadLine, BadLine, Pong]


def test_bad_line_never_costs_its_neighbours() -> None:
    for line in LINES:
        for bad in (b"INIT\tabc\n", b"\xfe\xff\n", b"READY\tCS 1\n", b"x" * 5000 + b"\n"):
            out = Decoder().feed(line + bad + line)
            good = Decoder().feed(line)
            assert out == [*good, *Decoder().feed(bad), *good]


def test_over_long_line_reported_once_and_the_next_survives() -> None:
    dec = Decoder(max_line_bytes=64)
    long = b"LOG\t1\t[I]\t" + b"z" * 500
    out = feed_chunks([long[i : i + 7] for i in range(0, len(long), 7)] + [b"\nPONG\t9\n"], dec)
    assert len(out) == 2
    assert isinstance(out[0], BadLine) and out[0].reason is BadLineReason.TOO_LONG
    assert len(out[0].raw) == 64
    assert out[1] == Pong(9)
    # the same, in one piece, and then again right away: each long line is one report
    out = dec.feed(long + b"\n" + long + b"\nINIT\t3\n")
    assert [type(m) for m in out] == [BadLine, BadLine, Init]


def test_over_long_line_ending_exactly_at_a_chunk_edge() -> None:
    dec = Decoder(max_line_bytes=8)
    assert len(dec.feed(b"0123456789")) == 1
    assert dec.feed(b"\n") == []
    assert dec.feed(b"INIT\t3\n") == [Init(3)]


def test_blank_and_tab_only_lines_are_skipped() -> None:
    assert Decoder().feed(b"\n\r\n\t\t\n\n") == []
    assert decode_line(b"") is None


def test_double_tabs_are_one_separator() -> None:
    assert decode_line(b"INIT\t\t4") == Init(4)


def test_log_levels_with_and_without_brackets() -> None:
    assert decode_line(b"LOG\t1\t[E]\toops") == Log(1, LogLevel.ERROR, "oops")
    assert decode_line(b"LOG\t1\tD\tdebug") == Log(1, LogLevel.DEBUG, "debug")
    bad = decode_line(b"LOG\t1\t[X]\tnope")
    assert isinstance(bad, BadLine) and "level" in bad.detail


def test_old_dsense_has_no_position_and_counts_online() -> None:
    msg = decode_line(b"DSENSE\tD1 95.0 -120 7400\tD9 80.5 3 7300 100")
    assert isinstance(msg, DynamixelSensors)
    assert msg.servos["D1"].position is None and msg.servos["D1"].online is None
    assert msg.servos["D1"].is_online
    assert msg.servos["D9"].position == 100 and msg.servos["D9"].online is None


def test_dsense_rejects_bad_online_flag_and_value_counts() -> None:
    for line in (b"DSENSE\tD1 1.0 2 3 4 7", b"DSENSE\tD1 1.0 2", b"DSENSE\tX1 1.0 2 3"):
        out = decode_line(line)
        assert isinstance(out, BadLine) and out.reason is BadLineReason.MALFORMED


def test_unknown_type_keeps_its_fields_and_lowercase_is_malformed() -> None:
    assert decode_line(b"WIBBLE\t1 2 3\tx") == Unknown("WIBBLE", ("1 2 3", "x"))
    out = decode_line(b"hello there")
    assert isinstance(out, BadLine) and out.reason is BadLineReason.MALFORMED


def test_checksummed_board_lines() -> None:
    body = b"PONG\t77"
    line = body + b"\tCS " + str(sum(body)).encode()
    assert decode_line(line) == Pong(77)
    out = decode_line(body + b"\tCS 1")
    assert isinstance(out, BadLine) and out.reason is BadLineReason.CHECKSUM


def _quoting(host_line: bytes) -> bytes:
    """The firmware's own wording when it cannot parse a host line (PROTOCOL.md)."""
    return b"LOG\t81234\t[E]\tunable to parse incoming message: " + host_line


def test_log_quoting_a_checksummed_host_line_is_a_log() -> None:
    host = b"POS\t0 1500\tD1 2048\tCS " + str(sum(b"POS\t0 1500\tD1 2048")).encode()
    line = _quoting(host)
    want = Log(81234, LogLevel.ERROR, "unable to parse incoming message: " + host.decode())
    assert decode_line(line) == want
    assert decode_line(line + b"\r") == want
    assert Decoder().feed(line + b"\nPONG\t5\n") == [want, Pong(5)]
    assert Decoder().feed_lines(line + b"\n") == [(line, want)]


def test_log_with_a_checksum_that_verifies_loses_it() -> None:
    body = _quoting(b"PING\t17")
    line = body + b"\tCS " + str(sum(body) % 65536).encode()
    want = Log(81234, LogLevel.ERROR, "unable to parse incoming message: PING\t17")
    assert decode_line(line) == want
    assert Decoder().feed(line + b"\n") == [want]


def test_other_lines_with_a_bad_checksum_stay_bad() -> None:
    for line in (b"PONG\t77\tCS 1", b"INIT\t4\tCS 2", b"DSENSE\tD1 1.5 -2 3 4 1\tCS 3"):
        out = Decoder().feed(line + b"\n")
        assert len(out) == 1 and isinstance(out[0], BadLine), line
        assert out[0].reason is BadLineReason.CHECKSUM


@settings(max_examples=300)
@given(st.binary(max_size=600), st.lists(st.integers(min_value=0), max_size=20))
def test_never_raises_on_arbitrary_bytes(data: bytes, cuts: list[int]) -> None:
    dec = Decoder(max_line_bytes=100)
    out = feed_chunks(split_at(data, cuts), dec)
    assert all(m is not None for m in out)
    assert len(out) <= data.count(b"\n") + 1
    # and it still works afterwards
    assert dec.feed(b"\nINIT\t3\n")[-1] == Init(3)


@given(st.lists(st.sampled_from(LINES), max_size=30), st.integers())
def test_random_mixes_of_vector_lines(picks: list[bytes], seed: int) -> None:
    data = b"".join(picks)
    rnd = random.Random(seed)
    cuts = [rnd.randrange(len(data) + 1) for _ in range(rnd.randrange(10))]
    expected = [m for line in picks for m in Decoder().feed(line)]
    assert feed_chunks(split_at(data, cuts)) == expected


def model(data: bytes, limit: int) -> list[Decoded]:
    """What the stream must give: each line on its own, an over-long one as one TOO_LONG."""
    *lines, rest = data.split(b"\n")
    out: list[Decoded] = []
    for line in lines:
        if len(line) > limit:
            out.append(BadLine(line[:limit], BadLineReason.TOO_LONG, f"over {limit} bytes"))
        elif (msg := decode_line(line)) is not None:
            out.append(msg)
    if len(rest) > limit:
        out.append(BadLine(rest[:limit], BadLineReason.TOO_LONG, f"over {limit} bytes"))
    return out


NOISY = st.lists(
    st.sampled_from([*LINES, b"\xff\xfe\n", b"\t\t\n", b"\r\n", b"LOG\t1\t[I]\t" + b"y" * 90]),
    max_size=12,
).map(b"".join)


@settings(max_examples=300)
@given(NOISY | st.binary(max_size=400), st.lists(st.integers(min_value=0), max_size=30))
def test_stream_equals_line_by_line_model(data: bytes, cuts: list[int]) -> None:
    out = feed_chunks(split_at(data, cuts), Decoder(max_line_bytes=80))
    assert repr(out) == repr(model(data, 80))


def test_bytearray_and_memoryview_chunks() -> None:
    dec = Decoder()
    assert dec.feed(bytearray(b"INIT\t3\nPON")) == [Init(3)]
    assert dec.feed(memoryview(b"G\t1\n")) == [Pong(1)]
    ((raw, _),) = dec.feed_lines(bytearray(b"PON")) + dec.feed_lines(memoryview(b"G\t1\n"))
    assert type(raw) is bytes  # a recorder keeps bytes, whatever the chunks were
