"""What the session tells the link engine, and the engine's own reports back: plain, picklable."""

from __future__ import annotations

import contextlib
import os
import pickle
from dataclasses import dataclass
from typing import Any

from creature_tui.errors import TransportError
from creature_tui.session.events import Level

# ------------------------------------------------------------------ session -> engine


@dataclass(frozen=True, slots=True)
class SetTarget:
    """Move one motor toward `value` (its own units; the engine clamps it again)."""

    module: str
    wire_pin: str
    value: float


@dataclass(frozen=True, slots=True)
class Arm:
    """Allow frames (`armed`) or stop them and hold the last positions.

    `estops` is how many ESTOPs the session had sent when it asked: ESTOP has its own
    channel and is read first, so an arm asked just before one can arrive after it, and
    must then not arm (the guards it passed were judged before the stop).
    """

    armed: bool
    reason: str
    estops: int = 0


@dataclass(frozen=True, slots=True)
class Connect:
    """Open the port of `module` (None: every module) and keep it open."""

    module: str | None = None


@dataclass(frozen=True, slots=True)
class Disconnect:
    """Close the port of `module` (None: every module) and leave it closed."""

    module: str | None = None


@dataclass(frozen=True, slots=True)
class SetPort:
    """Move `module` to the port at `url`: close the old one, disarm, open the new one."""

    module: str
    url: str


@dataclass(frozen=True, slots=True)
class Flush:
    """Send the bell: the board drops its partial input line."""

    module: str | None = None


@dataclass(frozen=True, slots=True)
class PowerCycleSimulated:
    """Power-cycle the simulated board behind a `sim://` port (no real board has a way)."""

    module: str | None = None


@dataclass(frozen=True, slots=True)
class PostNotice:
    """A notice to put in the event stream, in its place among the engine's events."""

    module: str | None
    level: Level
    text: str
    kind: str


@dataclass(frozen=True, slots=True)
class Play:
    """Drive targets from `playback` (an object with `targets_at(t)`) until it ends."""

    playback: Any


@dataclass(frozen=True, slots=True)
class PlayFile:
    """A Play too large for the command pipe, pickled into a file of ours that the engine
    reads and removes (`EngineHandle.send` makes it): a read of a whole file never waits
    for the sender, as a pipe read of a message larger than the pipe does."""

    path: str


def read_play_file(path: str) -> Play:
    """The Play that EngineHandle.send wrote to `path` (a file of ours, mode 0600), which
    is removed. Raises OSError, or UnpicklingError for a file that is not whole."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
    cmd = pickle.loads(data)
    if not isinstance(cmd, Play):
        raise pickle.UnpicklingError(f"{path}: not a play")
    return cmd


@dataclass(frozen=True, slots=True)
class StopMotion:
    """Stop whatever playback is running; the targets stay where it left them."""


@dataclass(frozen=True, slots=True)
class Stop:
    """End the engine: stop frames, close every port."""


Command = (
    SetTarget
    | Arm
    | Connect
    | Disconnect
    | SetPort
    | Flush
    | PowerCycleSimulated
    | PostNotice
    | PlayFile
    | Play
    | StopMotion
    | Stop
)

# ------------------------------------------------------------------ engine -> session


@dataclass(frozen=True, slots=True)
class Received:
    """Bytes read from a module's port; the session splits and decodes them."""

    module: str
    t: float
    data: bytes


@dataclass(frozen=True, slots=True)
class Sent:
    """Bytes written (or queued) to a module's port."""

    module: str
    t: float
    data: bytes


@dataclass(frozen=True, slots=True)
class PortOpened:
    """A module's port opened."""

    module: str
    t: float
    url: str


@dataclass(frozen=True, slots=True)
class OpenFailed:
    """A module's port did not open; `error` says why in one line."""

    module: str
    t: float
    error: TransportError
