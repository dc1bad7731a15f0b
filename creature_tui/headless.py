"""Headless mode: the session with no UI, one JSON object per event on stdout."""

from __future__ import annotations

import enum
import json
import math
import operator
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import fields, is_dataclass
from typing import IO, Any

from creature_tui.motion.playback import MotionChanged
from creature_tui.protocol import LinkState
from creature_tui.session import (
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Session,
)
from creature_tui.session.events import ArmedChanged, all_but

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
    "MotionChanged": "motion",
}


Converter = Callable[[Any], Any]
_CONVERTERS: dict[type, Converter] = {}  # built once per value type, on first sight
_ENCODERS: dict[type, Callable[[Any], dict[str, Any]]] = {}  # built once per event type
# json.dumps would build one per call; our values are trees, so no cycle check either.
_JSON = json.JSONEncoder(separators=(",", ":"), check_circular=False)


def _same(value: Any) -> Any:
    return value


def _plain(value: Any) -> Any:
    """A value as JSON-ready data: enums by name (IntEnum) or value, bytes as latin-1."""
    kind = type(value)
    if kind is str or kind is int or kind is bool or value is None:
        return value
    if kind is float:  # the commonest value in a sensor flood: no call for it
        return value if value - value == 0.0 else None  # inf and nan give nan here
    convert = _CONVERTERS.get(kind)
    if convert is None:
        convert = _CONVERTERS[kind] = _converter_for(kind)
    return convert(value)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _converter_for(kind: type) -> Converter:
    """The conversion for every value of type `kind`, checked in the documented order."""
    if issubclass(kind, enum.IntEnum):
        return operator.attrgetter("name")
    if issubclass(kind, enum.Enum):
        return operator.attrgetter("value")
    if issubclass(kind, bytes):
        return lambda v: v.decode("latin-1")
    if issubclass(kind, float):
        return _finite
    if is_dataclass(kind):
        names = tuple(f.name for f in fields(kind))
        return lambda v: {n: _plain(getattr(v, n)) for n in names}
    if issubclass(kind, Mapping):
        return lambda v: {str(k): _plain(x) for k, x in v.items()}
    if issubclass(kind, list | tuple):
        return lambda v: [_plain(x) for x in v]
    return _same


def _encoder_for(kind: type) -> Callable[[Any], dict[str, Any]]:
    """The JSON shape of one event type: `event`, `t`, then its own fields."""
    name = _NAMES.get(kind.__name__, kind.__name__)
    names = tuple(f.name for f in fields(kind))
    if names == ("module", "t", "message"):  # MessageReceived: the hot path in a flood

        def encode_message(e: Any) -> dict[str, Any]:
            msg = e.message
            return {"event": name, "module": e.module, "t": _plain(e.t),
                    "type": type(msg).__name__, "data": _plain(msg)}  # fmt: skip

        return encode_message

    def encode(e: Any) -> dict[str, Any]:
        out: dict[str, Any] = {"event": name}
        for n in names:
            value = getattr(e, n)
            if n == "message":
                out["type"] = type(value).__name__
                out["data"] = _plain(value)
            else:
                out[n] = _plain(value)
        return out

    return encode


def event_to_json(event: Event) -> dict[str, Any]:
    """The documented JSON shape of an event: `event`, `t`, then its own fields."""
    kind = type(event)
    encode = _ENCODERS.get(kind)
    if encode is None:
        encode = _ENCODERS[kind] = _encoder_for(kind)
    return encode(event)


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
        line = _JSON.encode(event_to_json(event))
        with self._lock:
            self.out.write(line + "\n")
            if not isinstance(event, MessageReceived):
                self.out.flush()


class MotionStarter:
    """`--pose NAME` / `--play FILE`: started once, when the session first arms.

    `done` is set when a played animation ends (finished, or stopped by ESTOP, disarm or
    link loss); a pose holds, so it never sets it.
    """

    def __init__(self, session: Any, pose: str | None = None, animation: Any = None,
                 loop: bool | None = None) -> None:  # fmt: skip
        self.session, self.pose, self.animation, self.loop = session, pose, animation, loop
        self.done = threading.Event()
        self._started = False
        self.accepts: frozenset[type] = frozenset({ArmedChanged, MotionChanged})

    @property
    def ends(self) -> bool:
        """Whether it plays an animation that does not loop (so the run can end with it)."""
        if self.animation is None:
            return False
        return not (self.animation.loop if self.loop is None else self.loop)

    def on_event(self, event: Event) -> None:
        if isinstance(event, ArmedChanged) and event.armed and not self._started:
            self._started = True
            if self.pose is not None:
                self.session.go_pose(self.pose)
            elif self.animation is not None:
                self.session.play(self.animation, self.loop)
        elif isinstance(event, MotionChanged) and event.what == "animation" and event.state in (
            "finished", "stopped", "refused",
        ):  # fmt: skip
            self.done.set()


def run_headless(
    session: Session | Any, *, duration: float | None, out: IO[str] = sys.stdout, arm: bool = True,
    raw_lines: bool = False, motion: MotionStarter | None = None,
) -> int:  # fmt: skip
    """Run until SIGINT, SIGTERM, the end of `duration`, (replay) the end of the file, or
    the end of the animation `motion` plays when there is no `duration` and it does not loop.

    Raises the session's CreatureError when it cannot start.
    """
    stop = threading.Event()
    printer = HeadlessPrinter(session, out, arm=arm, raw_lines=raw_lines)
    session.subscribe(printer)
    if motion is not None:
        session.subscribe(motion)  # after the printer: its events print before it acts
        if duration is None and motion.ends:
            stop = motion.done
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
