"""The firmware's CONFIG and POS handlers: what they accept, refuse and log, field by field."""

from __future__ import annotations

from creature_tui.protocol import limits
from creature_tui.sim.firmware_input import Say, to_u16
from creature_tui.sim.physics import Body, DxlMotor, PwmMotor

MAX_DYNAMIXELS = 16
DXL_MAX_ID = 253
DXL_POSITION_MAX = 4095
PWM_MOTORS = 8


def pwm_index(motor_id: str, say: Say) -> int | None:
    """getMotorMapIndex: the motor is its first character, '0'-'7'; anything else warns."""
    number = ord(motor_id[0]) - ord("0") if motor_id else -1
    if not 0 <= number < PWM_MOTORS:
        say("W", f"Invalid motor ID: {motor_id}")
        return None
    return number


def words_of(field: str) -> list[str]:
    """strtok on single spaces: runs of spaces are one separator; nothing else splits."""
    return [w for w in field.split(" ") if w]


def _servo(words: list[str], body: Body, say: Say) -> bool:
    if len(words) < 2:
        say("E", "no output position specified for SERVO")
        return False
    pin = words[1]
    pulse: list[int] = []
    for n, name in enumerate(("min_us", "max_us")):
        if len(words) < 3 + n:
            say("E", f"no {name} specified for SERVO {pin}")
            return False
        pulse.append(to_u16(words[2 + n], say))
        if pulse[-1] == 0:
            say("E", f"{name} can't be parsed to u16: {words[2 + n]}")
            return False
    index = pwm_index(pin, say)
    if index is None:
        say("W", f"Invalid motor ID while configuring: {pin}")
        say("E", f"unable to configure servo: {pin}")
        return False
    lo, hi = pulse
    center = (lo + hi) / 2  # min > max is kept as given: the host must check it
    body.pwm[index] = PwmMotor(index, lo, hi, position=center, target=center)
    say("I", f"updated the motor map to allow motor {pin} to move between {lo} and {hi} "
             "microseconds")  # fmt: skip
    return True


def _dynamixel(words: list[str], body: Body, say: Say) -> bool:
    # handleConfigMessage's order: each value is read and checked before the next is read.
    if len(words) < 2:
        say("E", "no dxl_id specified for DYNAMIXEL")
        return False
    raw_id = to_u16(words[1], say)
    if not 1 <= raw_id <= DXL_MAX_ID:  # checked before the id is cut to a u8: 261 is refused
        say("E", f"DYNAMIXEL id {raw_id} out of range [1-{DXL_MAX_ID}]")
        return False
    ident = raw_id
    values: list[int] = []
    for n, name in enumerate(("min_position", "max_position", "profile_velocity")):
        if len(words) < 3 + n:
            say("E", f"no {name} specified for DYNAMIXEL {ident}")
            return False
        values.append(to_u16(words[2 + n], say))
        if n < 2 and values[-1] > DXL_POSITION_MAX:
            say("E", f"DYNAMIXEL {ident} {name} {values[-1]} out of range "
                     f"[0-{DXL_POSITION_MAX}]")  # fmt: skip
            return False
        if n == 1 and values[0] > values[1]:
            say("E", f"DYNAMIXEL {ident} min_position {values[0]} greater than max_position "
                     f"{values[1]}")  # fmt: skip
            return False
    lo, hi, velocity = values
    if velocity > limits.DYNAMIXEL_MAX_PROFILE_VELOCITY:
        say("W", f"Profile Velocity {velocity} for Dynamixel {ident} exceeds the maximum of "
                 f"{limits.DYNAMIXEL_MAX_PROFILE_VELOCITY}, clamping")  # fmt: skip
        velocity = limits.DYNAMIXEL_MAX_PROFILE_VELOCITY
    if len(body.dxl) >= MAX_DYNAMIXELS:
        return _dxl_refused(ident, f"Dynamixel motor map full ({MAX_DYNAMIXELS} max)", say)
    if ident in body.dxl:
        return _dxl_refused(ident, f"Dynamixel ID {ident} already configured", say)
    center = (lo + hi) // 2
    body.add_dxl(DxlMotor(ident, lo, hi, velocity, position=center, target=center))
    say("I", f"configured Dynamixel servo {ident}: pos range [{lo}-{hi}], profile velocity "
             f"{velocity} (confirmed)")  # fmt: skip
    return True


def _dxl_refused(ident: int, reason: str, say: Say) -> bool:
    say("E", reason)
    say("E", f"unable to configure Dynamixel servo: {ident}")
    return False


def configure(data: tuple[str, ...], board_version: int, body: Body, say: Say) -> bool:
    """Apply a CONFIG's fields in order to a motor map the caller has just reset.

    Stops at the first bad field (False); the motors before it stay configured.
    """
    for field in data:
        words = words_of(field)
        kind = words[0] if words else "(null)"
        if kind == "SERVO":
            ok = _servo(words, body, say)
        elif kind == "DYNAMIXEL" and board_version >= limits.DYNAMIXEL_MIN_BOARD_VERSION:
            ok = _dynamixel(words, body, say)
        else:
            say("E", f"unknown motor type: {kind}")
            ok = False
        if not ok:
            return False
    return True


def _pwm_move(pin: str, value_text: str, body: Body, say: Say) -> bool:
    value = to_u16(value_text, say)
    index = pwm_index(pin, say)
    if index is None:
        say("W", f"Invalid motor ID: {pin}")  # requestServoPosition says it again
    else:
        motor = body.pwm.get(index)
        lo, hi = (motor.min_us, motor.max_us) if motor else (0, 0)
        if lo <= value <= hi:
            if motor is not None:
                motor.target = value
            return True
        say("E", f"Invalid position requested for {pin}: {value} (valid is: {lo} - {hi})")
    say("W", f"rejecting POS frame: requestServoPosition({pin}, {value_text}) failed")
    return False


def _dxl_move(i: int, pin: str, value_text: str, body: Body, say: Say) -> bool:
    if len(pin) == 1:
        say("W", f"rejecting POS frame: Dynamixel token {i} has no ID after 'D'")
        return False
    ident = to_u16(pin[1:], say)
    if not 1 <= ident <= DXL_MAX_ID:
        say("W", f"rejecting POS frame: Dynamixel ID {ident} out of range [1-{DXL_MAX_ID}]")
        return False
    value = to_u16(value_text, say)
    if value > DXL_POSITION_MAX:
        say("W", f"rejecting POS frame: Dynamixel {ident} position {value} out of range "
                 f"[0-{DXL_POSITION_MAX}]")  # fmt: skip
        return False
    motor = body.dxl.get(ident)
    if motor is not None and motor.min_pos <= value <= motor.max_pos:
        motor.target = value
        return True
    if motor is None:
        say("W", f"Dynamixel ID {ident} not found in motor map")
    else:
        say("E", f"Dynamixel {ident} position {value} out of range "
                 f"[{motor.min_pos}-{motor.max_pos}]")  # fmt: skip
    say("W", f"rejecting POS frame: requestDynamixelPosition({ident}, {value}) failed")
    return False


def apply_frame(data: tuple[str, ...], board_version: int, body: Body, say: Say) -> bool:
    """Walk a POS frame's fields in order, moving each motor at once (not atomic).

    Stops at the first bad field (False): the motors before it have already moved.
    """
    for i, field in enumerate(data):
        words = words_of(field)
        if not words:
            say("W", f"rejecting POS frame: token {i} has no motor identifier")
            return False
        if len(words) < 2:
            say("W", f"rejecting POS frame: token {i} ({words[0]}) has no value")
            return False
        pin, value = words[0], words[1]
        dxl = board_version >= limits.DYNAMIXEL_MIN_BOARD_VERSION and pin[0] == "D"
        ok = _dxl_move(i, pin, value, body, say) if dxl else _pwm_move(pin, value, body, say)
        if not ok:
            return False
    return True
