"""Headless mode: the session with no UI, one JSON object per event on stdout."""

from __future__ import annotations

import enum
import json
import math
import signal
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from typing import IO, Any

from creature_tui.protocol import LinkState
from creature_tui.session import (
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Session,
)

_NAMES = {
    "LinkStateChanged": "link",
    "LineIO": "line",
    "MessageReceived": "message",
    "BadLineReceived": "bad_line",
    "PingMeasured": "ping",
    "ModuleLost": "lost",
    "ArmedChanged": "armed",
    "EstopSent": "estop",
    "Notice": "notice",
    "SafetyAlert": "safety",
    "StaleChanged": "stale",
    "SessionError": "error",
}


def _plain(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.name if isinstance(value, enum.IntEnum) else value.value
    if isinstance(value, bytes):
        return value.decode("latin-1")
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def event_to_json(event: Event) -> dict[str, Any]:
    """The documented JSON shape of an event: `event`, `t`, then its own fields."""
    out: dict[str, Any] = {"event": _NAMES.get(type(event).__name__, type(event).__name__)}
    for f in fields(event):
        value = getattr(event, f.name)
        if f.name == "message":
            out["type"] = type(value).__name__
            out["data"] = _plain(value)
        else:
            out[f.name] = _plain(value)
    return out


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
        self._lock = threading.Lock()

    def on_event(self, event: Event) -> None:
        if isinstance(event, EstopSent):
            self.arm = False  # after an ESTOP nothing moves again by itself in this run
        if isinstance(event, LineIO) and not self.raw_lines:
            return
        if (
            self.arm
            and isinstance(event, LinkStateChanged)
            and event.state is LinkState.READY
            and not self.session.armed
        ):
            self.session.arm("headless: READY")
        line = json.dumps(event_to_json(event), separators=(",", ":"))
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
            stop.wait(0.05)
    finally:
        session.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        out.flush()
    return 0
