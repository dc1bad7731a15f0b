"""Headless mode: the session with no UI, one JSON object per event on stdout."""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from typing import IO, Any

from creature_tui.protocol import LinkState
from creature_tui.record.codec import HEADLESS, NAMES
from creature_tui.session import (
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
    Session,
)
from creature_tui.session.events import all_but

# The event names and field shapes are the recorder's too: one codec (docs/headless.md).
_NAMES = {cls.__name__: name for cls, name in NAMES.items()}
# json.dumps would build one per call; our values are trees, so no cycle check either.
_JSON = json.JSONEncoder(separators=(",", ":"), check_circular=False)


def event_to_json(event: Event) -> dict[str, Any]:
    """The documented JSON shape of an event: `event`, `t`, then its own fields."""
    return HEADLESS.to_json(event)


class HeadlessPrinter:
    """A listener that prints events as JSON Lines; arms on READY unless told not to.

    Arming lets the frame sender put every motor's default position on the wire (the
    targets start there); it stops for good after an ESTOP.
    """

    def __init__(
        self, session: Any, out: IO[str], *, arm: bool = True, raw_lines: bool = False
    ) -> None:
        self.session = session
        self.out = out
        self.arm = arm
        self.raw_lines = raw_lines
        # Without --raw-lines no LineIO reaches it: the session then need not build them.
        self.accepts: frozenset[type] | None = None if raw_lines else all_but(LineIO)
        self._lock = threading.Lock()
        self.refused: set[str] = set()  # modules whose board this creature cannot use

    def on_event(self, event: Event) -> None:
        if isinstance(event, EstopSent):
            self.arm = False  # after an ESTOP nothing moves again by itself in this run
        if isinstance(event, Notice) and event.kind == "refused" and event.module:
            self.refused.add(event.module)
        if isinstance(event, LineIO) and not self.raw_lines:
            return
        if (
            self.arm
            and isinstance(event, LinkStateChanged)
            and event.state is LinkState.READY
            and not self.session.armed
        ):
            self.session.arm("headless: READY")
        line = _JSON.encode(event_to_json(event))
        with self._lock:
            self.out.write(line + "\n")
            if not isinstance(event, MessageReceived):
                self.out.flush()


def run_headless(
    session: Session | Any, *, duration: float | None, out: IO[str] = sys.stdout, arm: bool = True,
    raw_lines: bool = False,
) -> int:  # fmt: skip
    """Run until SIGINT, SIGTERM, the end of `duration`, or (replay) the end of the file.

    Raises the session's CreatureError when it cannot start.
    """
    stop = threading.Event()
    printer = HeadlessPrinter(session, out, arm=arm, raw_lines=raw_lines)
    session.subscribe(printer)
    previous = {
        sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        session.start()
        end = None if duration is None else time.monotonic() + duration
        while not stop.is_set():
            if end is not None and time.monotonic() >= end:
                break
            if getattr(session, "finished", False):
                break
            if not session.running:
                break
            if isinstance(session, Session) and set(session.modules) <= printer.refused:
                print(
                    "creature-tui: every board was refused (see the notices); nothing to drive",
                    file=sys.stderr,
                )
                return 1
            stop.wait(0.05)
    finally:
        session.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        out.flush()
    return 0
