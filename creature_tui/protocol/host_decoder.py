"""Host -> board parsing: one line the host sent, checked as the firmware checks it, typed."""

from __future__ import annotations

from creature_tui.errors import RemoteProtocolError
from creature_tui.protocol import limits
from creature_tui.protocol.messages import (
    Bell,
    Config,
    DynamixelConfig,
    Estop,
    HostMessage,
    MotorConfig,
    Ping,
    Pos,
    ServoConfig,
)

_PIN_MAX = limits.PWM_PINS.stop - 1
_ID_MIN, _ID_MAX = limits.DYNAMIXEL_IDS.start, limits.DYNAMIXEL_IDS.stop - 1
_POS_MAX = limits.DYNAMIXEL_POSITIONS.stop - 1
_US_MIN, _US_MAX = limits.PWM_US_RANGE
_PING_MAX = 10**12  # the encoder's bound on PING epoch seconds


def _uint(what: str, text: str, lo: int, hi: int) -> int:
    # isdigit() on an ASCII str means 0-9 only; int() alone would take "+5", " 5" and "5_0"
    if not text.isdigit():
        raise RemoteProtocolError(f"{what} {text!r} is not a whole number")
    value = int(text)
    if not lo <= value <= hi:
        raise RemoteProtocolError(f"{what} {value} is outside {lo}-{hi}")
    return value


def _servo(vals: list[str]) -> ServoConfig:
    if len(vals) != 4:
        raise RemoteProtocolError(f"SERVO needs <pin> <min_us> <max_us>, got {' '.join(vals)!r}")
    pin = _uint("servo pin", vals[1], 0, _PIN_MAX)
    lo = _uint(f"servo {pin} min_us", vals[2], _US_MIN, _US_MAX)
    hi = _uint(f"servo {pin} max_us", vals[3], _US_MIN, _US_MAX)
    if lo > hi:
        raise RemoteProtocolError(f"servo {pin}: min_us {lo} > max_us {hi}")
    return ServoConfig(pin, lo, hi)


def _dynamixel(vals: list[str]) -> DynamixelConfig:
    if len(vals) != 5:
        raise RemoteProtocolError(
            f"DYNAMIXEL needs <id> <min_pos> <max_pos> <profile_velocity>, got {' '.join(vals)!r}"
        )
    ident = _uint("dynamixel id", vals[1], _ID_MIN, _ID_MAX)
    lo = _uint(f"dynamixel {ident} min_pos", vals[2], 0, _POS_MAX)
    hi = _uint(f"dynamixel {ident} max_pos", vals[3], 0, _POS_MAX)
    if lo > hi:
        raise RemoteProtocolError(f"dynamixel {ident}: min_pos {lo} > max_pos {hi}")
    vel = _uint(
        f"dynamixel {ident} profile_velocity", vals[4], 0, limits.DYNAMIXEL_MAX_PROFILE_VELOCITY
    )
    return DynamixelConfig(ident, lo, hi, vel)


def _config(data: list[str]) -> Config:
    if not data:
        raise RemoteProtocolError("CONFIG without any motor")
    motors: list[MotorConfig] = []
    for f in data:
        vals = f.split(" ")
        if vals[0] == "SERVO":
            motors.append(_servo(vals))
        elif vals[0] == "DYNAMIXEL":
            motors.append(_dynamixel(vals))
        else:  # the firmware's own wording
            raise RemoteProtocolError(f"unknown motor type: {vals[0]}")
    return Config(tuple(motors))


def _pos(data: list[str]) -> Pos:
    if not data:
        raise RemoteProtocolError("POS without any motor")
    positions: list[tuple[str, int]] = []
    for f in data:
        pin, sep, value = f.partition(" ")
        if not sep:
            raise RemoteProtocolError(f"POS field {f!r} is not '<pin> <value>'")
        if pin[:1] == "D":
            ident = _uint("POS dynamixel id", pin[1:], _ID_MIN, _ID_MAX)
            positions.append((f"D{ident}", _uint(f"POS D{ident} position", value, 0, _POS_MAX)))
        else:
            n = _uint("POS pin", pin, 0, _PIN_MAX)
            positions.append((str(n), _uint(f"POS {n} pulse", value, _US_MIN, _US_MAX)))
    return Pos(tuple(positions))


def _ping(data: list[str]) -> Ping:
    if len(data) != 1:
        raise RemoteProtocolError(f"PING needs exactly one <epoch seconds> field, got {len(data)}")
    return Ping(_uint("PING epoch seconds", data[0], 0, _PING_MAX))


def _split_checked(line: bytes) -> list[str]:
    """The fields of a line, checksum verified and removed, after the board's own limits."""
    if len(line) > limits.LINE_MAX_CHARS:
        raise RemoteProtocolError(
            f"line is {len(line)} chars, the board discards lines over {limits.LINE_MAX_CHARS}"
        )
    try:
        text = line.decode("ascii")
    except UnicodeDecodeError:
        raise RemoteProtocolError("bytes that are not ASCII") from None
    if not text.isprintable() and any(c < " " and c != "\t" for c in text):
        raise RemoteProtocolError("control character inside the line")
    fields = [f for f in text.split("\t") if f]  # strtok: runs of tabs are one separator
    if not fields:
        raise RemoteProtocolError("blank line")
    if len(fields) > limits.MAX_FIELDS:
        raise RemoteProtocolError(
            f"{len(fields)} fields, the board finds the checksum only within {limits.MAX_FIELDS}"
        )
    for f in fields:
        if len(f) > limits.FIELD_MAX_CHARS:
            raise RemoteProtocolError(
                f"field {f[:20]!r}... is {len(f)} chars, the board cuts at {limits.FIELD_MAX_CHARS}"
            )
    last = fields[-1]
    if len(fields) < 2 or last[:3] != "CS " or not last[3:].isdigit():
        raise RemoteProtocolError(f"no trailing 'CS <n>' checksum field in {fields[0]} line")
    body = text.rstrip("\t").rpartition("\t")[0]
    sent, calculated = int(last[3:]), sum(body.encode("ascii")) % limits.CHECKSUM_MODULUS
    if sent != calculated:  # the firmware's own wording
        raise RemoteProtocolError(f"checksum mismatch: {sent} != {calculated}")
    return fields[:-1]


def parse_host_line(line: bytes) -> HostMessage:
    """Parse one host -> board line (without its `\\n`; a trailing `\\r` is tolerated).

    A lone 0x07 is a Bell. Everything else must be a CONFIG, POS, PING or ESTOP line
    with a correct trailing `CS <n>` field, within the board's limits. Raises
    RemoteProtocolError, naming the reason, for anything else.
    """
    if line == limits.BELL:
        return Bell()
    if line[-1:] == b"\r":
        line = line[:-1]
    fields = _split_checked(line)
    kind, data = fields[0], fields[1:]
    if len(kind) > limits.TYPE_MAX_CHARS:
        raise RemoteProtocolError(f"message type {kind[:20]!r} is over {limits.TYPE_MAX_CHARS}")
    if kind == "POS":
        return _pos(data)
    if kind == "CONFIG":
        return _config(data)
    if kind == "PING":
        return _ping(data)
    if kind == "ESTOP":  # the firmware halts on the type alone; its `1` is not checked
        return Estop()
    raise RemoteProtocolError(f"unknown host message type {kind!r}")
