"""The engine's best-effort real-time scheduling: asked for, never an error, said in one line."""

from __future__ import annotations

import os
import threading

import pytest

from creature_tui.session.realtime import raise_priority


def test_disabled_asks_for_nothing() -> None:
    assert raise_priority(False) == "link engine: normal scheduling (--no-realtime)"


@pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="no POSIX scheduling calls")
def test_asked_in_a_thread_it_is_that_threads_alone() -> None:
    got: list[str] = []
    thread = threading.Thread(target=lambda: got.append(raise_priority(True)))
    thread.start()
    thread.join()
    assert got[0].startswith("link engine: ")
    assert ("SCHED_FIFO" in got[0]) or ("refused" in got[0])
    assert os.sched_getscheduler(0) == os.SCHED_OTHER, "the calling thread is left as it was"


def test_the_help_says_what_is_asked_for_and_no_more() -> None:
    # realtime.py asks for SCHED_FIFO and nothing else: no nice value is ever set
    from creature_tui.cli import _parser

    text = " ".join(_parser().format_help().split())
    assert "SCHED_FIFO" in text and "else it runs as it is" in text
    assert "negative nice" not in text
