"""What a creature is made of: motors, modules, ports and safety limits (no I/O)."""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from creature_tui.config.workshop import Workshop
from creature_tui.protocol import limits
from creature_tui.protocol.messages import Config, DynamixelConfig, ServoConfig
from creature_tui.protocol.positions import lround

MODULES = ("A", "B", "C", "D")


class MotorKind(enum.Enum):
    """How a motor is driven: a PWM header on the board, or a Dynamixel on its bus."""

    SERVO = "servo"
    DYNAMIXEL = "dynamixel"


class DefaultPosition(enum.Enum):
    """Where a motor rests when nothing drives it, in raw terms (MIN is `min`, inverted or not)."""

    CENTER = "center"
    MIN = "min"
    MAX = "max"


@dataclass(frozen=True, slots=True)
class Motor:
    """One motor of a creature, named on the wire by (module, wire_pin).

    `min`/`max` are µs for servos and ticks (0-4095) for Dynamixels; `pin` is the PWM
    header (0-7) or the Dynamixel id (1-253). The loader guarantees min < max.
    """

    id: str
    name: str
    kind: MotorKind
    module: str
    pin: int
    min: int
    max: int
    smoothing: float = 0.0
    inverted: bool = False
    default_position: DefaultPosition = DefaultPosition.CENTER

    @property
    def wire_pin(self) -> str:
        """The pin as POS spells it: `"0"`-`"7"` for servos, `"D<id>"` for Dynamixels."""
        return f"D{self.pin}" if self.kind is MotorKind.DYNAMIXEL else str(self.pin)

    @property
    def key(self) -> tuple[str, str]:
        """(module, wire_pin): pins repeat across modules, so this is a motor's identity."""
        return (self.module, self.wire_pin)

    @property
    def unit(self) -> str:
        return "ticks" if self.kind is MotorKind.DYNAMIXEL else "µs"

    @property
    def default_value(self) -> int:
        """The rest position in raw units; CENTER rounds down to a whole unit."""
        if self.default_position is DefaultPosition.MIN:
            return self.min
        if self.default_position is DefaultPosition.MAX:
            return self.max
        return (self.min + self.max) // 2

    @property
    def profile_velocity(self) -> int:
        """What the reference host sends for a Dynamixel: round((1 - smoothing) * 267).

        Defined for servos too (same formula), but only Dynamixels put it on the wire.
        """
        s = min(max(self.smoothing, 0.0), 1.0) if math.isfinite(self.smoothing) else 0.0
        return round((1.0 - s) * limits.DYNAMIXEL_MAX_PROFILE_VELOCITY)

    @property
    def config_field(self) -> ServoConfig | DynamixelConfig:
        """This motor's field of its module's CONFIG line."""
        if self.kind is MotorKind.DYNAMIXEL:
            return DynamixelConfig(self.pin, self.min, self.max, self.profile_velocity)
        return ServoConfig(self.pin, self.min, self.max)

    def from_fraction(self, fraction: float) -> int:
        """The raw value at `fraction` (0..1, clamped) of the range, applying `inverted`.

        Not inverted: 0 -> min, 1 -> max. Inverted: 0 -> max, 1 -> min. NaN gives the
        default value. Always in [min, max] (the fraction is), rounded as frames round.
        """
        if isinstance(fraction, float) and math.isnan(fraction):
            return self.default_value
        f = float(min(max(fraction, 0), 1))
        if self.inverted:
            f = 1.0 - f
        return lround(self.min + f * (self.max - self.min))

    def to_fraction(self, value: float) -> float:
        """The inverse of from_fraction: where `value` sits in the range, 0..1, clamped.

        NaN is read as the default value; a zero-width range gives 0.0.
        """
        span = self.max - self.min
        if span <= 0:
            return 0.0
        if isinstance(value, float) and math.isnan(value):
            value = self.default_value
        # Clamp before dividing: a huge int would overflow the division.
        f = (min(max(value, self.min), self.max) - self.min) / span
        return 1.0 - f if self.inverted else f


@dataclass(frozen=True, slots=True)
class Threshold:
    """A reading that warns at `warning` and trips ESTOP once over `limit` for `hold_s`."""

    warning: float
    limit: float
    hold_s: float


@dataclass(frozen=True, slots=True)
class Safety:
    """The watchdog's limits; the defaults are the reference host's (PROTOCOL.md).

    Dynamixel load is compared as a percentage of `dynamixel_full_scale_load`: the
    X-series report present load in 0.1 % steps, -1000..1000, so 1000 is full scale
    (100 %) and a DSENSE load of -850 is 85 %.
    """

    motor_power_w: Threshold = Threshold(25.0, 30.0, 5.0)
    board_temp_f: Threshold = Threshold(180.0, 200.0, 10.0)
    dynamixel_temp_f: Threshold = Threshold(140.0, 150.0, 10.0)
    dynamixel_load_pct: Threshold = Threshold(80.0, 95.0, 5.0)
    dynamixel_full_scale_load: int = 1000

    def load_pct(self, load: int | float) -> float:
        """A DSENSE load (signed) as a percentage of full scale, sign dropped."""
        return abs(load) * 100.0 / self.dynamixel_full_scale_load


SAFETY_THRESHOLDS = ("motor_power_w", "board_temp_f", "dynamixel_temp_f", "dynamixel_load_pct")


def _frozen_map() -> Mapping[str, str]:
    return MappingProxyType({})


@dataclass(frozen=True, slots=True)
class Creature:
    """A whole creature: its motors in file order, per-module ports, safety limits.

    `ports` maps a module letter to a port path or pyserial URL (may be empty: the user
    then picks ports at run time). `board_versions` maps a module letter to the board
    version the file expects, where it says. `source` is the file it came from.
    """

    name: str
    description: str = ""
    motors: tuple[Motor, ...] = ()
    ports: Mapping[str, str] = field(default_factory=_frozen_map)
    safety: Safety = field(default_factory=Safety)
    board_versions: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))
    source: str = ""
    workshop: Workshop = field(default_factory=Workshop)  # poses, animation files, controls

    def __hash__(self) -> int:
        # The generated hash would fail on the mappings; hash their items instead, so a
        # Creature can be a cache key or a set member like its motors.
        return hash(
            (self.name, self.description, self.motors, tuple(sorted(self.ports.items())),
             self.safety, tuple(sorted(self.board_versions.items())), self.source,
             self.workshop)
        )  # fmt: skip

    def modules(self) -> tuple[str, ...]:
        """Module letters, sorted, that have motors or a port."""
        return tuple(sorted({m.module for m in self.motors} | set(self.ports)))

    def motors_for(self, module: str) -> tuple[Motor, ...]:
        """The motors of one module, in file order."""
        return tuple(m for m in self.motors if m.module == module)

    def config_for(self, module: str) -> Config:
        """The CONFIG message for one module: its motors, in file order."""
        return Config(tuple(m.config_field for m in self.motors_for(module)))

    def needs_dynamixel(self, module: str) -> bool:
        """True when the module drives a Dynamixel, so it needs a version-4 board."""
        return any(m.kind is MotorKind.DYNAMIXEL for m in self.motors_for(module))

    def motor(self, module: str, wire_pin: str) -> Motor:
        """The motor at (module, wire_pin). Raises KeyError when there is none."""
        for m in self.motors:
            if m.key == (module, wire_pin):
                return m
        raise KeyError((module, wire_pin))

    def motor_by_id(self, motor_id: str) -> Motor:
        """The motor with this id. Raises KeyError when there is none."""
        for m in self.motors:
            if m.id == motor_id:
                return m
        raise KeyError(motor_id)
