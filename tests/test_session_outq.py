"""WriteQueue on a real pipe: never blocks, keeps order, is bounded, lets ESTOP go first."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from creature_tui.errors import LinkLostError
from creature_tui.session.outq import WriteQueue


@pytest.fixture
def pipe() -> Iterator[tuple[int, int]]:
    r, w = os.pipe()
    os.set_blocking(w, False)
    yield r, w
    os.close(r)
    os.close(w)


def fill(fd: int) -> int:
    """Write until the pipe takes no more; how much went in."""
    total = 0
    while True:
        try:
            total += os.write(fd, b"x" * 65536)
        except BlockingIOError:
            return total


def drain(fd: int, n: int) -> bytes:
    out = b""
    while len(out) < n:
        out += os.read(fd, n - len(out))
    return out


def test_writes_straight_through_when_the_port_takes_it(pipe: tuple[int, int]) -> None:
    r, w = pipe
    q = WriteQueue(w)
    q.write(b"POS\t0 1500\n")
    assert q.waiting == 0 and os.read(r, 100) == b"POS\t0 1500\n"


def test_a_full_port_queues_in_order_without_blocking(pipe: tuple[int, int]) -> None:
    r, w = pipe
    size = fill(w)
    q = WriteQueue(w)
    q.write(b"PING\t1\n")
    q.write(b"PING\t2\n")
    assert q.waiting == 14
    q.flush()  # still full: nothing moves, nothing blocks
    assert q.waiting == 14
    drain(r, size)
    q.flush()
    assert q.waiting == 0 and os.read(r, 100) == b"PING\t1\nPING\t2\n"


def test_too_much_waiting_is_a_lost_link(pipe: tuple[int, int]) -> None:
    _, w = pipe
    fill(w)
    q = WriteQueue(w, limit=100)
    q.write(b"x" * 100)
    with pytest.raises(LinkLostError, match="not reading"):
        q.write(b"y")


def test_estop_goes_first_and_cuts_a_half_line_with_the_bell(pipe: tuple[int, int]) -> None:
    r, w = pipe
    size = fill(w)
    q = WriteQueue(w)
    q.write(b"POS\t0 1500\n" * 10)
    q.write_first(b"ESTOP\t1\tCS 1\n")
    drain(r, size)
    q.flush()
    assert os.read(r, 100) == b"\x07ESTOP\t1\tCS 1\n"
    q.write_first(b"ESTOP\t1\tCS 1\n")  # nothing waiting: no bell needed
    assert os.read(r, 100) == b"ESTOP\t1\tCS 1\n"


def test_a_closed_port_raises(pipe: tuple[int, int]) -> None:
    _r, _w = pipe
    reader, writer = os.pipe()
    os.close(reader)
    q = WriteQueue(writer)
    try:
        with pytest.raises(OSError):
            q.write(b"x\n")  # EPIPE: the far end is gone
    finally:
        os.close(writer)
