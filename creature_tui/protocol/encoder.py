"""Host -> board encoding: `BODY\\tCS <sum>\\n`, refusing every line the board would mangle."""

from __future__ import annotations

from creature_tui.errors import LocalProtocolError
from creature_tui.protocol import limits
from creature_tui.protocol.messages import (
    Bell,
    BoardMessage,
    BoardSensors,
    Config,
    DynamixelConfig,
    DynamixelSensors,
    Estop,
    HostMessage,
    Init,
    Log,
    MotorSensors,
    Ping,
    Pong,
    Pos,
    Ready,
    ServoConfig,
    Stats,
)


def checksum(body: str | bytes) -> int:
    """The firmware's checksum: the byte sum of the body, modulo 65536."""
    data = body.encode("ascii") if isinstance(body, str) else body
    return sum(data) % limits.CHECKSUM_MODULUS


_PULSES = range(limits.PWM_US_RANGE[0], limits.PWM_US_RANGE[1] + 1)
_VELOCITIES = range(limits.DYNAMIXEL_MAX_PROFILE_VELOCITY + 1)
_EPOCH_SECONDS = range(10**12 + 1)
# The board reads a PWM pin from its first character only ("07" would move pin 0), so a POS
# pin must be spelt exactly as the motor's wire pin is.
_PWM_PINS = {str(p) for p in limits.PWM_PINS}
_DYNAMIXEL_PINS = {f"D{i}" for i in limits.DYNAMIXEL_IDS}


def _check_int(name: str, value: int, allowed: range) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise LocalProtocolError(f"{name} must be a whole number, not {value!r}")
    if value not in allowed:
        raise LocalProtocolError(f"{name} {value} is outside {allowed.start}-{allowed.stop - 1}")


def _servo_field(m: ServoConfig) -> str:
    _check_int("servo pin", m.pin, limits.PWM_PINS)
    _check_int(f"servo {m.pin} min_us", m.min_us, _PULSES)
    _check_int(f"servo {m.pin} max_us", m.max_us, _PULSES)
    if m.min_us > m.max_us:  # the board would then refuse every POS for this pin
        raise LocalProtocolError(f"servo {m.pin}: min_us {m.min_us} > max_us {m.max_us}")
    return f"SERVO {m.pin} {m.min_us} {m.max_us}"


def _dynamixel_field(m: DynamixelConfig) -> str:
    _check_int("dynamixel id", m.id, limits.DYNAMIXEL_IDS)
    _check_int(f"dynamixel {m.id} min_pos", m.min_pos, limits.DYNAMIXEL_POSITIONS)
    _check_int(f"dynamixel {m.id} max_pos", m.max_pos, limits.DYNAMIXEL_POSITIONS)
    if m.min_pos > m.max_pos:
        raise LocalProtocolError(f"dynamixel {m.id}: min_pos {m.min_pos} > max_pos {m.max_pos}")
    _check_int(f"dynamixel {m.id} profile_velocity", m.profile_velocity, _VELOCITIES)
    return f"DYNAMIXEL {m.id} {m.min_pos} {m.max_pos} {m.profile_velocity}"


def _pos_field(pin: str, value: int) -> str:
    if pin in _PWM_PINS:
        _check_int(f"POS {pin} pulse", value, _PULSES)
    elif pin in _DYNAMIXEL_PINS:
        _check_int(f"POS {pin} position", value, limits.DYNAMIXEL_POSITIONS)
    else:
        wanted = "a Dynamixel id D1-D253" if pin[:1] == "D" else "a PWM pin 0-7"
        raise LocalProtocolError(f"POS: {pin!r} is not {wanted}")
    return f"{pin} {value}"


def body_of(msg: HostMessage) -> str:
    """The line body (everything before the checksum field). Raises LocalProtocolError."""
    if isinstance(msg, Pos):
        if not msg.positions:
            raise LocalProtocolError("POS needs at least one motor")
        return "POS\t" + "\t".join(_pos_field(pin, value) for pin, value in msg.positions)
    if isinstance(msg, Config):
        if not msg.motors:
            raise LocalProtocolError("CONFIG needs at least one motor")
        fields = [
            _servo_field(m) if isinstance(m, ServoConfig) else _dynamixel_field(m)
            for m in msg.motors
        ]
        return "CONFIG\t" + "\t".join(fields)
    if isinstance(msg, Ping):
        _check_int("PING epoch seconds", msg.epoch_seconds, _EPOCH_SECONDS)
        return f"PING\t{msg.epoch_seconds}"
    if isinstance(msg, Estop):
        return "ESTOP\t1"
    raise LocalProtocolError(f"{type(msg).__name__} has no line body")


def frame(body: str) -> bytes:
    """`body` + `\\tCS <sum>\\n`, after checking every board limit. Raises LocalProtocolError."""
    fields = body.split("\t")
    kind = fields[0]
    if not kind or len(kind) > limits.TYPE_MAX_CHARS:
        raise LocalProtocolError(f"message type {kind!r} must be 1-{limits.TYPE_MAX_CHARS} chars")
    if len(fields) - 1 > limits.MAX_DATA_FIELDS:
        raise LocalProtocolError(
            f"{kind}: {len(fields) - 1} data fields, the board reads at most "
            f"{limits.MAX_DATA_FIELDS}"
        )
    for f in fields:
        if len(f) > limits.FIELD_MAX_CHARS:
            raise LocalProtocolError(
                f"{kind}: field {f!r} is {len(f)} chars, the board cuts fields at "
                f"{limits.FIELD_MAX_CHARS}"
            )
        if not f:
            raise LocalProtocolError(f"{kind}: empty field (the board would merge the tabs)")
    try:
        raw = body.encode("ascii")
    except UnicodeEncodeError as err:
        raise LocalProtocolError(f"{kind}: line is not ASCII") from err
    if any(b < 0x20 or b == 0x7F for b in raw.replace(b"\t", b"")):
        # newline/CR end the line early, bell resets the parser, NUL ends the C string
        raise LocalProtocolError(f"{kind}: control character inside the line")
    line = raw + b"\tCS " + str(checksum(raw)).encode("ascii")
    if len(line) > limits.LINE_MAX_CHARS:
        raise LocalProtocolError(
            f"{kind}: line is {len(line)} chars, the board discards lines over "
            f"{limits.LINE_MAX_CHARS}"
        )
    return line + b"\n"


def encode(msg: HostMessage) -> bytes:
    """Wire bytes for one host message, exactly as the firmware expects them.

    Raises LocalProtocolError, naming the limit, for anything the board would mangle.
    """
    if isinstance(msg, Bell):
        return limits.BELL
    return frame(body_of(msg))


def encode_board(msg: BoardMessage) -> bytes:
    """Wire bytes for a board message, as the current firmware sends it (no checksum)."""
    if isinstance(msg, Init):
        return f"INIT\t{msg.version}\n".encode("ascii")
    if isinstance(msg, Ready):
        return b"READY\t1\n"
    if isinstance(msg, Pong):
        return b"PONG\n" if msg.board_ms is None else f"PONG\t{msg.board_ms}\n".encode("ascii")
    if isinstance(msg, Log):
        return f"LOG\t{msg.board_ms}\t[{msg.level.letter}]\t{msg.message}\n".encode("ascii")
    if isinstance(msg, BoardSensors):
        parts = [] if msg.temperature is None else [f"TEMP {msg.temperature}"]
        parts += [f"{name} {' '.join(map(str, vals))}" for name, vals in msg.rails.items()]
        return ("BSENSE\t" + "\t".join(parts) + "\n").encode("ascii")
    if isinstance(msg, MotorSensors):
        parts = [f"{name} {' '.join(map(str, vals))}" for name, vals in msg.motors.items()]
        return ("MSENSE\t" + "\t".join(parts) + "\n").encode("ascii")
    if isinstance(msg, DynamixelSensors):
        parts = []
        for name, r in msg.servos.items():
            if r.online is not None and r.position is None:
                raise LocalProtocolError(f"DSENSE {name}: an online flag needs a position")
            extra = [v for v in (r.position, r.online) if v is not None]
            vals = [r.temperature_f, r.load, r.voltage_mv, *map(int, extra)]
            parts.append(" ".join([name, *map(str, vals)]))
        return ("DSENSE\t" + "\t".join(parts) + "\n").encode("ascii")
    if isinstance(msg, Stats):
        parts = [f"{name} {v}" for name, v in msg.values.items()]
        return ("STATS\t" + "\t".join(parts) + "\n").encode("ascii")
    return ("\t".join((msg.name, *msg.fields)) + "\n").encode("ascii")
