"""The C hot loop gives exactly what the Python one gives, line for line, and leaks nothing."""

from __future__ import annotations

import gc
import os
import random
import shutil
import sys
import sysconfig
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import Decoded, decoder, speedups

c_block = speedups.c_decode_block
needs_c = pytest.mark.skipif(c_block is None, reason="the C speed-up is not built here")
sys.path.insert(0, str(Path(__file__).parent.parent / "bench"))
from bench_decoder import traffic  # noqa: E402  - the benchmark's own mixed traffic


def both(text: str, limit: int = 255) -> tuple[str, str]:
    """repr of (C results, blank flag) and of the Python loop's, for one block."""
    assert c_block is not None
    ours: list[Decoded | None] = []
    theirs: list[Decoded | None] = []
    dec = decoder.Decoder(limit)
    c_blank = c_block(text, ours, dec._careful_line, limit)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(decoder, "c_decode_block", None)
        py_blank = dec._decode_block(text.encode("ascii"), theirs)
    # repr tells 5 from 5.0 and -0.0 from 0.0, and shows the names' order
    return repr((ours, c_blank)), repr((theirs, py_blank))


def test_speedups_built() -> None:
    # where a compiler is at hand the install builds the C loop: losing it silently would
    # cost figure 1 (bench/bench_decoder.py) a factor of four
    pure = os.environ.get("CREATURE_TUI_PURE_PYTHON", "") not in ("", "0")
    compiler = shutil.which(str(sysconfig.get_config_var("CC") or "cc").split()[0])
    if compiler and not pure:
        assert speedups.IMPLEMENTATION == "c"
    else:
        assert speedups.IMPLEMENTATION == "python"


@needs_c
def test_the_benchmark_traffic_agrees() -> None:
    text = traffic(3000, seed=5).decode("ascii").rstrip("\n")
    c, py = both(text)
    assert c == py


NUMBERS = [
    "0",
    "-0",
    "7",
    "-7",
    "007",
    "+7",
    "1_0",
    " 7",
    "7 ",
    "",
    "-",
    ".",
    "-.",
    "0.0",
    "-0.0",
    "0.1",
    "0.30000000000000004",
    "123456789012345",
    "1234567890123456",
    "12345678901234567890",
    "999999999999999999",
    "9999999999999999999",
    "1.5e3",
    "1e5",
    ".5",
    "5.",
    "1..2",
    "1.2.3",
    "inf",
    "nan",
    "-inf",
    "0x10",
    "1.7976931348623157",
    "179769313486231570000000000000000000000.0",
    "0.000000000000000000000000000001",
]


@needs_c
@pytest.mark.parametrize("n", NUMBERS)
def test_every_number_shape_agrees(n: str) -> None:
    lines = [
        f"LOG\t{n}\t[I]\tx",
        f"PONG\t{n}",
        f"STATS\tA {n}\tTEMP {n}",
        f"BSENSE\tTEMP {n}\tVBUS {n} {n} {n}",
        f"MSENSE\tM0 {n} {n} {n} {n}",
        f"DSENSE\tD1 {n} {n} {n} {n} 1\tD2 {n} {n} {n}",
    ]
    for line in lines:
        c, py = both(line)
        assert c == py, line


SHAPES = [
    "LOG\t1\t[I]\t",
    "LOG\t1\tI\tmsg\twith\ttabs",
    "LOG\t1\t[i]\tx",
    "LOG\t1\t[X]\tx",
    "LOG\t1\t[I]",
    "LOG\t1",
    "LOG",
    "LOGS\t1\t[I]\tx",
    "PONG",
    "PONG\t",
    "PONG\t1\t2",
    "BSENSE\tTEMP 1.0",
    "BSENSE\tVBUS 1 2 3",
    "BSENSE\tTEMP 1\tTEMP 2",
    "BSENSE\tTEMP",
    "BSENSE\tTEMP ",
    "BSENSE\tTEMPX 1 2 3\tTEMP 1",
    "BSENSE\t\tTEMP 1",
    "BSENSE\tTEMP 1\t",
    "BSENSE\tTEMP 1\tA 1 2",
    "BSENSE\tTEMP 1\tA 1 2 3 4",
    "BSENSE\tTEMP 1\t 1 2 3",
    "MSENSE\tM0 1 2 3 4\tM0 5 6 7 8",
    "MSENSE\tX0 1 2 3 4",
    "MSENSE\tM0 1 2 3",
    "MSENSE\t",
    "MSENSE\tM0  1 2 3 4",
    "DSENSE\tD1 1 2 3 4 2",
    "DSENSE\tD1 1 2 3 4 1 0",
    "DSENSE\tD1 1 2",
    "DSENSE\tX1 1 2 3",
    "DSENSE\tD1 1.5 2 3 4.5",
    "STATS\tA",
    "STATS\tA 1 2",
    "STATS\t A",
    "STATS\tAVERYLONGCOUNTERNAME_OVER_SIXTEEN 5",
    "STATS\tA -5\tB 1.25\tC x",
    "",
    "INIT\t3",
    "READY\t1",
    "WHAT\t1",
    "lower\t1",
    "\t",
    "M",
    "D",
    "S",
    "B",
    "P",
    "L",
]


@needs_c
def test_every_shape_agrees() -> None:
    for line in SHAPES:
        c, py = both(line)
        assert c == py, line
    c, py = both("\n".join(SHAPES))  # and all as one block, blank lines among them
    assert c == py


ODD = [
    "PONG\t5\r",
    "LOG\t1\t[I]\tx\r",
    "LOG\t1\t[I]\tx\r\r",
    "PONG\r5",
    "STATS\tA 1\tCS 9",
    "STATS\tA 1\tCS 50",
    "LOG\t1\t[I]\tquoting\tCS 12",
    "PONG\t5\tCS 1x",
    "INIT\t3\tCS 200",
    "LOG\t1\t[I]\t" + "x" * 300,
    "MSENSE\tM0 1 2 3 4" * 20,
    "\r",
]


@needs_c
def test_odd_lines_take_the_python_road() -> None:
    for line in ODD:
        c, py = both(line)
        assert c == py, line
    c, py = both("\n".join(ODD + SHAPES))
    assert c == py


PIECES = [*"\t -.0123456789DMTEMPLOGSAT[]IWx\r", "CS ", "\tCS 1", "TEMP ", "D1 ", "M0 "]


@needs_c
@settings(max_examples=800, deadline=None)
@given(
    st.lists(st.lists(st.sampled_from(PIECES), max_size=25).map("".join), min_size=1, max_size=8),
    st.integers(0, 5),
    st.sampled_from([12, 40, 255]),
)
def test_fuzzed_blocks_agree(bodies: list[str], kind: int, limit: int) -> None:
    heads = ["LOG\t", "PONG\t", "BSENSE\t", "MSENSE\t", "DSENSE\t", "STATS\t"]
    text = "\n".join(heads[(kind + i) % 6] + body for i, body in enumerate(bodies))
    c, py = both(text, limit)
    assert c == py


@needs_c
def test_names_that_collide_in_the_cache_stay_apart() -> None:
    # 600 distinct names through a 256-slot name cache: each must come back as itself
    rnd = random.Random(3)
    names = [f"N{rnd.randrange(10**6)}" for _ in range(600)]
    text = "STATS\t" + "\t".join(f"{n} {i}" for i, n in enumerate(names))
    c, py = both(text)
    assert c == py


@needs_c
def test_no_references_leak() -> None:
    assert c_block is not None
    text = traffic(400, seed=9).decode("ascii").rstrip("\n") + "\n" + "\n".join(SHAPES)

    def run(times: int) -> None:
        for _ in range(times):
            out: list[Decoded | None] = []
            c_block(text, out, decoder._decode_text, 255)

    run(20)  # warm: the name cache, interned strings, free lists
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    run(200)
    gc.collect()
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    # a leak of one object per line would be 200 x 450 x 50 bytes = 4.5 MB
    assert grown < 64_000, grown
    line = "STATS\tA 1"
    refs = sys.getrefcount(line)
    run(1)
    assert sys.getrefcount(line) == refs


@needs_c
def test_bad_arguments_raise_type_errors() -> None:
    assert c_block is not None
    with pytest.raises(TypeError):
        c_block(b"PONG\t1", [], decoder._decode_text, 255)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        c_block("PONG\t1", [], decoder._decode_text)  # type: ignore[call-arg]
    with pytest.raises(ValueError):
        c_block("PONG\t1\u00e9", [], decoder._decode_text, 255)
    with pytest.raises(ZeroDivisionError):  # the slow path's error is not swallowed
        c_block("INIT\t3", [], lambda line: 1 / 0, 255)
