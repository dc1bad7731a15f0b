"""Every vector in tests/vectors.json, driven as one table: encode, decode, and the limits."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from creature_tui.protocol import (
    BadLine,
    BadLineReason,
    BoardSensors,
    Config,
    Decoder,
    DynamixelConfig,
    DynamixelSensors,
    Estop,
    HostMessage,
    Init,
    Log,
    MotorConfig,
    MotorSensors,
    Ping,
    Pong,
    Pos,
    Ready,
    ServoConfig,
    Stats,
    Unknown,
    body_of,
    checksum,
    decode_line,
    encode,
    limits,
    parse_host_line,
)

HERE = Path(__file__).parent
# The protocol's shared folder sits beside the repository (CI's clone has it; a lone clone
# does not): found from here, never by one machine's path.
SHARED = HERE.parent.parent / "shared" / "protocol" / "vectors.json"
VECTORS: dict[str, Any] = json.loads((HERE / "vectors.json").read_text(encoding="utf-8"))


def wire(text: str) -> bytes:
    """JSON strings carry raw bytes as \\u00XX characters: latin-1 turns them back."""
    return text.encode("latin-1")


def _motor(spec: dict[str, Any]) -> MotorConfig:
    # the vectors name Dynamixel fields like the protocol page does (pin/min_us/max_us)
    if spec["kind"] == "SERVO":
        return ServoConfig(spec["pin"], spec["min_us"], spec["max_us"])
    return DynamixelConfig(spec["pin"], spec["min_us"], spec["max_us"], spec["profile_velocity"])


def host_message(command: dict[str, Any]) -> HostMessage:
    kind = command["type"]
    if kind == "PING":
        return Ping(command["epoch_seconds"])
    if kind == "ESTOP":
        return Estop()
    if kind == "POS":
        return Pos(tuple((pin, value) for pin, value in command["positions"]))
    assert kind == "CONFIG", kind
    return Config(tuple(_motor(m) for m in command["motors"]))


@pytest.mark.skipif(
    not SHARED.exists(), reason=f"no shared vectors beside the repository ({SHARED})"
)
def test_vectors_are_the_shared_copy() -> None:
    assert (HERE / "vectors.json").read_bytes() == SHARED.read_bytes()


@pytest.mark.parametrize("vec", VECTORS["encode"], ids=lambda v: v["name"])
def test_encode_vector(vec: dict[str, Any]) -> None:
    msg = host_message(vec["command"])
    assert body_of(msg) == vec["body"]
    assert checksum(vec["body"]) == vec["checksum"]
    assert checksum(wire(vec["body"])) == vec["checksum"]
    assert encode(msg) == wire(vec["line"])
    assert parse_host_line(wire(vec["line"]).rstrip(b"\n")) == msg


def _close(actual: object, expected: object) -> bool:
    if isinstance(expected, list | tuple):
        assert isinstance(actual, list | tuple), actual
        return len(actual) == len(expected) and all(map(_close, actual, expected))
    if isinstance(expected, float) or isinstance(actual, float):
        assert isinstance(actual, int | float) and isinstance(expected, int | float)
        return math.isclose(actual, expected, rel_tol=1e-12)
    return actual == expected


def check_fields(msg: object, expect: dict[str, Any]) -> None:
    """Compare each expected field; nested dicts are per-name mappings of values."""
    for key, want in expect.items():
        got = getattr(msg, key)
        if key == "level":
            assert got.name == want
        elif isinstance(want, dict):
            assert list(got) == list(want), f"{key}: names or their order differ"
            for name, sub in want.items():
                if isinstance(sub, dict):
                    check_fields(got[name], sub)
                else:
                    assert _close(got[name], sub), (key, name, got[name], sub)
        else:
            assert _close(got, want), (key, got, want)


TYPES: dict[str, type] = {
    "INIT": Init,
    "READY": Ready,
    "PONG": Pong,
    "LOG": Log,
    "BSENSE": BoardSensors,
    "MSENSE": MotorSensors,
    "DSENSE": DynamixelSensors,
    "STATS": Stats,
    "UNKNOWN": Unknown,
}


def check_decoded(out: list[Any], expect: dict[str, Any]) -> None:
    if expect.get("ignored"):
        assert out == []
        return
    assert len(out) == 1, out
    msg = out[0]
    if expect.get("error") == "malformed" and getattr(msg, "bad_fields", ()):
        # issue 16: a sensor line keeps the fields that parse; the bad one is named, with why
        assert all(bad.reason for bad in msg.bad_fields)
        return
    if "error" in expect:
        assert isinstance(msg, BadLine), msg
        assert msg.reason is BadLineReason(expect["error"])
        assert msg.detail, "a bad line says why"
        return
    fields = dict(expect)
    assert type(msg) is TYPES[fields.pop("type")], msg
    check_fields(msg, fields)


@pytest.mark.parametrize("vec", VECTORS["decode"], ids=lambda v: v["name"])
def test_decode_vector(vec: dict[str, Any]) -> None:
    line = wire(vec["line"])
    check_decoded(Decoder().feed(line), vec["expect"])
    single = decode_line(line.rstrip(b"\n"))
    check_decoded([] if single is None else [single], vec["expect"])


def test_limits_match() -> None:
    want = VECTORS["limits"]
    assert want["board_line_max_chars"] == limits.LINE_MAX_CHARS
    assert want["board_max_tokens_per_line"] == limits.MAX_FIELDS
    assert limits.MAX_DATA_FIELDS == limits.MAX_FIELDS - 2
    assert want["board_max_token_chars"] == limits.FIELD_MAX_CHARS
    assert want["board_max_message_type_chars"] == limits.TYPE_MAX_CHARS
    assert want["checksum_modulus"] == limits.CHECKSUM_MODULUS
    assert want["pwm_pins"] == [str(p) for p in limits.PWM_PINS]
    assert want["dynamixel_ids"] == [limits.DYNAMIXEL_IDS[0], limits.DYNAMIXEL_IDS[-1]]
    positions = limits.DYNAMIXEL_POSITIONS
    assert want["dynamixel_position_range"] == [positions[0], positions[-1]]
    assert want["dynamixel_max_profile_velocity"] == limits.DYNAMIXEL_MAX_PROFILE_VELOCITY
    assert want["supported_board_versions"] == list(limits.SUPPORTED_BOARD_VERSIONS)
    assert want["dynamixel_min_board_version"] == limits.DYNAMIXEL_MIN_BOARD_VERSION
    assert want["init_resend_ms"] == round(limits.INIT_RESEND_S * 1000)
    assert want["frame_hz"] == limits.FRAME_HZ
    assert want["bsense_period_ms"] == round(limits.BSENSE_PERIOD_S * 1000)
    assert want["dsense_period_ms"] == round(limits.DSENSE_PERIOD_S * 1000)
    assert want["stats_period_ms"] == round(limits.STATS_PERIOD_S * 1000)
    assert want["flush_byte"] == limits.FLUSH_BYTE == limits.BELL[0]


def test_every_limit_is_checked() -> None:
    checked = {k for k in VECTORS["limits"] if not k.endswith("_note")}
    assert len(checked) == 17, "a new limit in vectors.json: add it to test_limits_match"
