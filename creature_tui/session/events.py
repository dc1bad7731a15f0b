"""The events every consumer of a session subscribes to (console, recorder, headless printer)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol, get_args

from creature_tui.protocol import BadLine, BoardMessage, LinkState


class Direction(enum.Enum):
    """Which way a line went."""

    IN = "in"  # board -> host
    OUT = "out"  # host -> board


@dataclass(frozen=True, slots=True)
class LinkStateChanged:
    """A module's link moved to `state`; `detail` says why in words a user understands."""

    module: str
    t: float
    state: LinkState
    detail: str = ""
    version: int | None = None


@dataclass(frozen=True, slots=True)
class LineIO:
    """One raw line in either direction, exactly as it crossed the wire (newline stripped)."""

    module: str
    t: float
    direction: Direction
    raw: bytes


@dataclass(frozen=True, slots=True)
class MessageReceived:
    """A decoded board message."""

    module: str
    t: float
    message: BoardMessage


@dataclass(frozen=True, slots=True)
class BadLineReceived:
    """A line from the board that could not be used; counted and shown, never fatal."""

    module: str
    t: float
    bad: BadLine


@dataclass(frozen=True, slots=True)
class PingMeasured:
    """A PONG came back: `rtt` seconds after its PING."""

    module: str
    t: float
    rtt: float


@dataclass(frozen=True, slots=True)
class ModuleLost:
    """A READY module answered no PING for `silent_for` seconds (lost=True), or spoke again."""

    module: str
    t: float
    lost: bool
    silent_for: float = 0.0


@dataclass(frozen=True, slots=True)
class ArmedChanged:
    """Motion was armed or disarmed (frames flow only while armed and READY)."""

    t: float
    armed: bool
    reason: str = ""


@dataclass(frozen=True, slots=True)
class EstopSent:
    """ESTOP went out to these modules; `reason` says who or what pressed it."""

    t: float
    modules: tuple[str, ...]
    reason: str


@dataclass(frozen=True, slots=True)
class TargetsReset:
    """A module's targets went back to their defaults (after an ESTOP or a board reset)."""

    module: str
    t: float
    targets: tuple[tuple[str, int], ...]  # (wire pin, value)


class Level(enum.IntEnum):
    """Severity of the console's own notices (same order as the board's log levels)."""

    DEBUG = 1
    INFO = 2
    WARNING = 3
    ERROR = 4
    FATAL = 5


@dataclass(frozen=True, slots=True)
class Notice:
    """Something the host itself wants the user to know (CONFIG resent, version refused, …)."""

    module: str | None
    t: float
    level: Level
    text: str
    kind: str = "info"  # a short machine-readable tag, e.g. "config-resent", "refused"


@dataclass(frozen=True, slots=True)
class MotionChanged:
    """A pose or animation started, played on, looped, finished, was stopped or refused.

    `at` is where in it it was at `t` (seconds, 0 to `duration`, its length; a loop starts
    again at 0) and `loops` how many times it had looped; `targets` (on the last event of a
    playback) where it left each motor: (module, pin, value) triples.
    """

    module: str | None
    t: float
    level: Level
    text: str
    kind: str = "motion"
    name: str = ""
    what: str = ""  # "pose" | "animation"
    state: str = ""  # "playing" | "looped" | "finished" | "stopped" | "refused"
    at: float = 0.0
    duration: float = 0.0
    loop: bool = False
    targets: tuple[tuple[str, str, int], ...] = field(default=())
    loops: int = 0


@dataclass(frozen=True, slots=True)
class SafetyAlert:
    """A watchdog reading crossed its warning level or held its limit (then ESTOP follows)."""

    t: float
    reading: str
    value: float
    threshold: float
    severity: str  # "warning" | "limit" | "clear"
    text: str
    module: str | None = None


@dataclass(frozen=True, slots=True)
class StaleChanged:
    """A periodic message type went overdue (stale=True) or arrived again."""

    module: str
    t: float
    kind: str
    stale: bool
    age: float = 0.0


@dataclass(frozen=True, slots=True)
class SessionError:
    """An exception inside the core; it reaches subscribers, it is never swallowed."""

    module: str | None
    t: float
    text: str
    exception: str = field(default="")


Event = (
    LinkStateChanged
    | LineIO
    | MessageReceived
    | BadLineReceived
    | PingMeasured
    | ModuleLost
    | ArmedChanged
    | EstopSent
    | TargetsReset
    | Notice
    | MotionChanged
    | SafetyAlert
    | StaleChanged
    | SessionError
)


EVENT_TYPES: frozenset[type] = frozenset(get_args(Event))


def all_but(*kinds: type) -> frozenset[type]:
    """Every event type except `kinds`: an `accepts` for a listener that ignores a few."""
    return EVENT_TYPES.difference(kinds)


class Listener(Protocol):
    """A consumer of session events. Called on the session's dispatch thread: keep it cheap.

    Optionally, `accepts: frozenset[type] | None` names the event types it takes (None, or
    no such attribute: all); the Dispatcher then hands it only those (see dispatch.py).
    """

    def on_event(self, event: Event) -> None: ...
