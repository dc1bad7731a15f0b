"""Headless mode: the session with no UI, one JSON object per event on stdout."""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from typing import IO, Any

from creature_tui.errors import CreatureError
from creature_tui.protocol import LinkState
from creature_tui.record.codec import HEADLESS, NAMES
from creature_tui.session import (
    EstopSent,
    Event,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
)
from creature_tui.session.api import EventSource, ReplayControls, SessionLike
from creature_tui.session.events import ArmedChanged, MotionChanged, all_but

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
        self.failed: OSError | None = None  # stdout could not be written: the run ends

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
            if self.failed is not None:
                return
            try:
                self.out.write(line + "\n")
                if not isinstance(event, MessageReceived):
                    self.out.flush()
            except OSError as err:  # a reader gone (`| head`), a full disk
                self.failed = err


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
    session: SessionLike | None = None, *, replay: ReplayControls | None = None,
    duration: float | None, out: IO[str] = sys.stdout, arm: bool = True,
    raw_lines: bool = False, motion: MotionStarter | None = None,
    stop: threading.Event | None = None,
) -> int:  # fmt: skip
    """Run a live `session` or a `replay` (one of them) until `stop` is set (SIGINT and
    SIGTERM set it), the end of `duration`, (replay) the end of the file, or the end of the
    animation `motion` plays when there is no `duration` and it does not loop. A replay is
    printed, never armed.

    Raises the session's CreatureError when it cannot start.
    """
    source: EventSource | None = session if session is not None else replay
    if source is None:
        raise TypeError("run_headless needs a session or a replay")
    stop = threading.Event() if stop is None else stop
    printer = HeadlessPrinter(session, out, arm=arm and session is not None, raw_lines=raw_lines)
    source.subscribe(printer)
    ends = None
    if motion is not None:
        source.subscribe(motion)  # after the printer: its events print before it acts
        if duration is None and motion.ends:
            ends = motion.done
    previous = {
        sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        source.start()
        end = None if duration is None else time.monotonic() + duration
        while not stop.is_set():
            if ends is not None and ends.is_set():
                break
            if end is not None and time.monotonic() >= end:
                break
            if replay is not None and replay.finished:
                break
            if not source.running or printer.failed is not None:
                break
            if session is not None and set(session.modules) <= printer.refused:
                print(
                    "creature-tui: every board was refused (see the notices); nothing to drive",
                    file=sys.stderr,
                )
                return 1
            stop.wait(0.05)
    finally:
        source.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if printer.failed is None:
            try:
                out.flush()
            except OSError as err:
                printer.failed = err
    if isinstance(printer.failed, BrokenPipeError):
        raise printer.failed  # the command line ends quietly: nobody reads any more
    if printer.failed is not None:
        raise CreatureError(f"cannot write the events: {printer.failed.strerror or printer.failed}")
    return 0
