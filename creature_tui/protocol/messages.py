"""One frozen dataclass per wire message, in both directions, plus the bad-line event; the
readings inside a sensor line are tuples."""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

# --------------------------------------------------------------------------- host -> board


@dataclass(frozen=True, slots=True)
class ServoConfig:
    """`SERVO <pin> <min_us> <max_us>`: one PWM servo of a CONFIG line."""

    pin: int
    min_us: int
    max_us: int


@dataclass(frozen=True, slots=True)
class DynamixelConfig:
    """`DYNAMIXEL <id> <min_pos> <max_pos> <profile_velocity>`: one Dynamixel of a CONFIG line."""

    id: int
    min_pos: int
    max_pos: int
    profile_velocity: int


MotorConfig = ServoConfig | DynamixelConfig


@dataclass(frozen=True, slots=True)
class Config:
    """`CONFIG\\t<motor>…`: the motor map of one module, sent in answer to INIT."""

    motors: tuple[MotorConfig, ...]


@dataclass(frozen=True, slots=True)
class Pos:
    """`POS\\t<pin> <value>…`: one frame of positions; pin is `"0"`-`"7"` or `"D<id>"`."""

    positions: tuple[tuple[str, int], ...]


@dataclass(frozen=True, slots=True)
class Ping:
    """`PING\\t<epoch seconds>`: the heartbeat; the board answers PONG."""

    epoch_seconds: int


@dataclass(frozen=True, slots=True)
class Estop:
    """`ESTOP\\t1`: halt every motor; the board then ignores every message until power-cycled."""


@dataclass(frozen=True, slots=True)
class Bell:
    """A lone 0x07 byte: the board drops its partial input line and resets its parser."""


HostMessage = Config | Pos | Ping | Estop | Bell

# --------------------------------------------------------------------------- board -> host


_LETTERS = "VDIWEF"  # the firmware's level letters, in LogLevel order


class LogLevel(enum.IntEnum):
    """The firmware's log levels, ordered so that filters can compare them."""

    VERBOSE = 0
    DEBUG = 1
    INFO = 2
    WARNING = 3
    ERROR = 4
    FATAL = 5

    @property
    def letter(self) -> str:
        return _LETTERS[self.value]

    @classmethod
    def from_letter(cls, letter: str) -> LogLevel:
        """Raises ValueError for a letter that is not one of V D I W E F."""
        index = _LETTERS.find(letter.upper()) if len(letter) == 1 else -1
        if index < 0:
            raise ValueError(f"unknown log level {letter!r}")
        return cls(index)


@dataclass(frozen=True, slots=True)
class Init:
    """`INIT\\t<version>`: the board wants a CONFIG; repeated every second until it gets one."""

    version: int


@dataclass(frozen=True, slots=True)
class Ready:
    """`READY\\t1` (or the protocol page's `READY\\tCS n`): the CONFIG is loaded."""


@dataclass(frozen=True, slots=True)
class Pong:
    """`PONG\\t<board ms>`: answer to PING; the seed form carries no time (None)."""

    board_ms: int | None = None


@dataclass(frozen=True, slots=True)
class Log:
    """`LOG\\t<board ms>\\t[<level>]\\t<message>`; the message keeps any tabs it had."""

    board_ms: int
    level: LogLevel
    message: str


@dataclass(frozen=True, slots=True)
class BadField:
    """One field of a sensor or STATS line that did not parse, as received, and why.

    Its neighbours in the line still count: one bad field must not hide another reading.
    """

    text: str
    reason: str

    @property
    def name(self) -> str:
        """The reading the field was meant to be (`TEMP`, `D1`, `CHKFAIL`): its first word."""
        return self.text.partition(" ")[0]


Rail = tuple[float, float, float]  # volts, amps, watts


@dataclass(frozen=True, slots=True)
class BoardSensors:
    """`BSENSE`: board temperature (°F; None when its field was bad) and every power rail
    the board reported, in order."""

    temperature: float | None
    rails: Mapping[str, Rail]
    bad_fields: tuple[BadField, ...] = ()


MotorReading = tuple[float, float, float, float]  # position (ticks), volts, amps, watts


@dataclass(frozen=True, slots=True)
class MotorSensors:
    """`MSENSE`: per PWM motor (`M0`…`M7`) its sensed position and power."""

    motors: Mapping[str, MotorReading]
    bad_fields: tuple[BadField, ...] = ()


class DynamixelReading(NamedTuple):
    """One servo of a DSENSE line; position and online exist only on newer firmware. A tuple,
    as a rail and a motor reading are: a DSENSE line builds six (figure 1)."""

    temperature_f: float
    load: int
    voltage_mv: int
    position: int | None = None
    online: bool | None = None

    @property
    def is_online(self) -> bool:
        """Old firmware sends no flag: then a servo counts as online."""
        return self.online is not False


@dataclass(frozen=True, slots=True)
class DynamixelSensors:
    """`DSENSE`: per Dynamixel (`D<id>`) temperature, signed load, voltage and more."""

    servos: Mapping[str, DynamixelReading]
    bad_fields: tuple[BadField, ...] = ()


@dataclass(frozen=True, slots=True)
class Stats:
    """`STATS`: the board's counters by name, unknown names kept; TEMP is a float."""

    values: Mapping[str, int | float]
    bad_fields: tuple[BadField, ...] = ()


@dataclass(frozen=True, slots=True)
class Unknown:
    """A well-formed line whose type we do not know: reported, never fatal."""

    name: str
    fields: tuple[str, ...] = ()


BoardMessage = (
    Init | Ready | Pong | Log | BoardSensors | MotorSensors | DynamixelSensors | Stats | Unknown
)


class BadLineReason(enum.Enum):
    """Why a line from the board could not be used."""

    MALFORMED = "malformed"
    CHECKSUM = "checksum"
    TOO_LONG = "too_long"


@dataclass(frozen=True, slots=True)
class BadLine:
    """A line from the board that was not a usable message, exactly as received."""

    raw: bytes
    reason: BadLineReason
    detail: str = ""


Decoded = BoardMessage | BadLine
