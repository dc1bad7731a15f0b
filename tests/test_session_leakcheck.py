"""The leak check itself: it sees a thread, a descriptor and a child process left behind."""

from __future__ import annotations

import multiprocessing
import os
import threading
from pathlib import Path

import pytest
from conftest import BoardPeer, _fds, _leaks, wait_until


def test_it_sees_a_thread_until_it_ends() -> None:
    threads, fds = set(threading.enumerate()), _fds()
    stop = threading.Event()
    worker = threading.Thread(target=stop.wait, name="left-behind")
    worker.start()
    assert _leaks(threads, fds) == ["thread 'left-behind' still running"]
    stop.set()
    worker.join()
    assert _leaks(threads, fds) == []


def test_it_sees_a_descriptor_until_it_is_closed() -> None:
    threads, fds = set(threading.enumerate()), _fds()
    read_end, write_end = os.pipe()
    found = _leaks(threads, fds)
    assert len(found) == 2 and all("pipe:" in p for p in found)
    os.close(read_end)
    os.close(write_end)
    assert _leaks(threads, fds) == []


def test_it_sees_a_child_process_until_it_is_joined() -> None:
    threads, fds = set(threading.enumerate()), _fds()
    ctx = multiprocessing.get_context("fork")
    go = ctx.Event()
    child = ctx.Process(target=go.wait, name="kid")
    child.start()
    assert [p for p in _leaks(threads, fds) if p.startswith("child process 'kid'")]
    go.set()
    child.join()
    child.close()
    del go  # its semaphore is released with it
    assert not [p for p in _leaks(threads, fds) if p.startswith("child")]


@pytest.mark.parametrize("kind", ["pty", "tcp"])
def test_a_board_peer_closes_while_its_host_reads_nothing(kind: str, tmp_path: Path) -> None:
    # A host that stops reading (an engine told to stop, a test that looks away) leaves the
    # board's output backed up: the peer's thread must still end when the peer is closed.
    import serial

    peer = BoardPeer(kind, str(tmp_path))
    port = serial.serial_for_url(peer.url, timeout=0.05)
    try:
        peer.send_raw(b"x" * (8 << 20))  # far more than a pty or a socket holds
        wait_until(lambda: port.in_waiting)  # the peer is writing: its buffer fills
        peer.close()
        assert not peer._thread.is_alive(), "the peer's thread is stuck in a write"
    finally:
        port.close()
