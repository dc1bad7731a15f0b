"""Host -> board parsing: one line the host sent, checked as the firmware checks it, typed."""

from __future__ import annotations

from creature_tui.errors import LocalProtocolError, RemoteProtocolError
from creature_tui.protocol import limits
from creature_tui.protocol.encoder import body_of, checksum, frame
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

# The fields of each motor type of a CONFIG line; the encoder's checks judge their values.
_MOTORS: dict[str, tuple[type[ServoConfig] | type[DynamixelConfig], tuple[str, ...]]] = {
    "SERVO": (ServoConfig, ("pin", "min_us", "max_us")),
    "DYNAMIXEL": (DynamixelConfig, ("id", "min_pos", "max_pos", "profile_velocity")),
}


def _uint(what: str, text: str) -> int:
    # isdigit() on an ASCII str means 0-9 only; int() alone would take "+5", " 5" and "5_0"
    if not text.isdigit():
        raise RemoteProtocolError(f"{what} {text!r} is not a whole number")
    return int(text)


def _config(data: list[str]) -> Config:
    motors: list[MotorConfig] = []
    for f in data:
        kind, *vals = f.split(" ")
        if kind not in _MOTORS:  # the firmware's own wording
            raise RemoteProtocolError(f"unknown motor type: {kind}")
        cls, names = _MOTORS[kind]
        if len(vals) != len(names):
            raise RemoteProtocolError(f"{kind} needs <{'> <'.join(names)}>, got {f!r}")
        motors.append(cls(*(_uint(f"{kind} {n}", v) for n, v in zip(names, vals, strict=True))))
    return Config(tuple(motors))


def _pos(data: list[str]) -> Pos:
    positions: list[tuple[str, int]] = []
    for f in data:
        pin, sep, value = f.partition(" ")
        if not sep:
            raise RemoteProtocolError(f"POS field {f!r} is not '<pin> <value>'")
        positions.append((pin, _uint(f"POS {pin} value", value)))
    return Pos(tuple(positions))


def _message(kind: str, data: list[str]) -> HostMessage:
    if kind == "POS":
        return _pos(data)
    if kind == "CONFIG":
        return _config(data)
    if kind == "PING":
        if len(data) != 1:
            raise RemoteProtocolError(
                f"PING needs exactly one <epoch seconds> field, got {len(data)}"
            )
        return Ping(_uint("PING epoch seconds", data[0]))
    if kind == "ESTOP":  # the firmware halts on the type alone; its `1` is not checked
        return Estop()
    raise RemoteProtocolError(f"unknown host message type {kind!r}")


def _split_checked(line: bytes) -> list[str]:
    """The fields of a line no longer than the board takes, checksum verified and removed."""
    if len(line) > limits.LINE_MAX_CHARS:
        raise RemoteProtocolError(
            f"line is {len(line)} chars, the board discards lines over {limits.LINE_MAX_CHARS}"
        )
    try:
        text = line.decode("ascii")
    except UnicodeDecodeError:
        raise RemoteProtocolError("bytes that are not ASCII") from None
    fields = [f for f in text.split("\t") if f]  # strtok: runs of tabs are one separator
    if not fields:
        raise RemoteProtocolError("blank line")
    last = fields[-1]
    if len(fields) < 2 or last[:3] != "CS " or not last[3:].isdigit():
        raise RemoteProtocolError(f"no trailing 'CS <n>' checksum field in {fields[0]} line")
    body = text.rstrip("\t").rpartition("\t")[0]
    sent, calculated = int(last[3:]), checksum(body)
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
    try:  # the board's limits, as the encoder checks them: on the fields, then on the values
        frame("\t".join(fields))
        msg = _message(fields[0], fields[1:])
        body_of(msg)
    except LocalProtocolError as err:
        raise RemoteProtocolError(str(err)) from None
    return msg
