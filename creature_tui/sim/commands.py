"""The firmware's checks on CONFIG and POS fields, with its error wording."""

from __future__ import annotations

from dataclasses import dataclass

from creature_tui.protocol import limits
from creature_tui.sim.firmware_input import atoi
from creature_tui.sim.physics import DxlMotor, PwmMotor


class CommandError(Exception):
    """The command was refused; the text is the firmware's log line, `level` its level."""

    def __init__(self, message: str, level: str = "E") -> None:
        super().__init__(message)
        self.level = level


def _ints(field: str, count: int) -> list[int]:
    parts = field.split()
    if len(parts) != count:
        raise CommandError(f"invalid motor configuration: {field}")
    return [atoi(p) for p in parts[1:]]


def _servo(field: str) -> PwmMotor:
    pin, lo, hi = _ints(field, 4)
    if pin not in limits.PWM_PINS:
        raise CommandError(f"invalid servo pin in configuration: {pin}")
    if lo <= 0 or hi <= 0 or lo > hi:
        raise CommandError(f"invalid pulse range for servo {pin}: {lo} - {hi}")
    center = (lo + hi) / 2
    return PwmMotor(pin, lo, hi, position=center, target=center)


def _dynamixel(field: str) -> DxlMotor:
    ident, lo, hi, velocity = _ints(field, 5)
    if ident not in limits.DYNAMIXEL_IDS:
        raise CommandError(f"invalid dynamixel id in configuration: {ident}")
    pos = limits.DYNAMIXEL_POSITIONS
    if lo not in pos or hi not in pos or lo > hi:
        raise CommandError(f"invalid position range for dynamixel {ident}: {lo} - {hi}")
    if not 0 <= velocity <= limits.DYNAMIXEL_MAX_PROFILE_VELOCITY:
        raise CommandError(f"invalid profile velocity for dynamixel {ident}: {velocity}")
    center = (lo + hi) / 2
    return DxlMotor(ident, lo, hi, velocity, position=center, target=center)


def parse_config(
    data: tuple[str, ...], board_version: int
) -> tuple[list[PwmMotor], list[DxlMotor]]:
    """The motor map of a CONFIG, or CommandError for its first bad field."""
    pwm: list[PwmMotor] = []
    dxl: list[DxlMotor] = []
    for field in data:
        kind = field.split(" ", 1)[0]
        if kind == "SERVO":
            pwm.append(_servo(field))
        elif kind == "DYNAMIXEL":
            if board_version < limits.DYNAMIXEL_MIN_BOARD_VERSION:
                raise CommandError(
                    f"dynamixel motors are not supported on version {board_version} hardware"
                )
            dxl.append(_dynamixel(field))
        else:
            raise CommandError(f"unknown motor type: {kind}")
    return pwm, dxl


@dataclass(frozen=True, slots=True)
class Move:
    """One accepted position of a frame."""

    motor: PwmMotor | DxlMotor
    value: int


def check_frame(
    data: tuple[str, ...], pwm: dict[int, PwmMotor], dxl: dict[int, DxlMotor]
) -> list[Move]:
    """Every move of a POS frame, or CommandError for the first bad one (whole frame)."""
    if not data:
        raise CommandError("position message has no motors")
    moves = []
    for field in data:
        parts = field.split()
        if len(parts) != 2:
            raise CommandError(f"invalid position field: {field}")
        pin, value = parts[0], atoi(parts[1])
        motor: PwmMotor | DxlMotor | None = None
        if pin.isdigit():
            motor = pwm.get(int(pin))
        elif pin[:1] == "D" and pin[1:].isdigit():
            motor = dxl.get(int(pin[1:]))
        if motor is None:
            raise CommandError(
                f"Invalid position requested for {pin}: {value} (no such motor is configured)"
            )
        lo, hi = (
            (motor.min_us, motor.max_us)
            if isinstance(motor, PwmMotor)
            else (motor.min_pos, motor.max_pos)
        )
        if not lo <= value <= hi:
            raise CommandError(
                f"Invalid position requested for {pin}: {value} (valid is: {lo} - {hi})"
            )
        moves.append(Move(motor, value))
    return moves
