"""One motor entry of a creature file, in either spelling (our YAML or the reference JSON)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from creature_tui.config._fields import Reader, show
from creature_tui.config.model import MODULES, DefaultPosition, Motor, MotorKind
from creature_tui.protocol import limits

_SERVO, _DXL = MotorKind.SERVO.value, MotorKind.DYNAMIXEL.value


@dataclass(frozen=True, slots=True)
class MotorKeys:
    """How one file format spells each motor field."""

    type: str
    id: str
    name: str
    module: str
    pin: str
    dxl_id: str
    servo_min: str
    servo_max: str
    dxl_min: str
    dxl_max: str
    smoothing: str
    inverted: str
    default: str
    type_required: bool  # our YAML infers type from pin / dxl_id

    def common(self) -> set[str]:
        return {self.type, self.id, self.name, self.module, self.smoothing, self.inverted}

    def allowed(self, kind: MotorKind) -> set[str]:
        if kind is MotorKind.DYNAMIXEL:
            return self.common() | {self.default, self.dxl_id, self.dxl_min, self.dxl_max}
        return self.common() | {self.default, self.pin, self.servo_min, self.servo_max}

    def misplaced(self, kind: MotorKind) -> dict[str, tuple[str, str]]:
        """Keys that belong to the other motor type, with what to write instead."""
        if kind is MotorKind.DYNAMIXEL:
            pairs = {self.pin: self.dxl_id, self.servo_min: self.dxl_min}
            pairs[self.servo_max] = self.dxl_max
            other = "servos"
        else:
            pairs = {self.dxl_id: self.pin, self.dxl_min: self.servo_min}
            pairs[self.dxl_max] = self.servo_max
            other = "Dynamixels"
        return {
            k: (f"is only for {other}; this motor is a {kind.value}, it uses {v}", v)
            for k, v in pairs.items()
            if k != v
        }


YAML_KEYS = MotorKeys(
    "type", "id", "name", "module", "pin", "dxl_id", "min", "max", "min", "max",
    "smoothing", "inverted", "default", type_required=False,
)  # fmt: skip
JSON_KEYS = MotorKeys(
    "type", "id", "name", "output_module", "output_header", "dxl_id", "min_pulse_us",
    "max_pulse_us", "min_position", "max_position", "smoothing_value", "inverted",
    "default_position", type_required=True,
)  # fmt: skip


def motor_label(data: object, index: int) -> str:
    """`motor 'jaw'`, or `motor #3` (1-based) when the entry has no usable id."""
    if isinstance(data, Mapping):
        motor_id = data.get("id")
        if isinstance(motor_id, str) and motor_id.strip():
            return f"motor {motor_id!r}"
    return f"motor #{index + 1}"


def _kind(r: Reader, keys: MotorKeys) -> MotorKind | None:
    if keys.type_required or r.has(keys.type):
        kind = r.choice(keys.type, (_SERVO, _DXL), required=True)
        return None if kind is None else MotorKind(kind)
    # Our YAML: the pin key says what the motor is.
    if r.has(keys.pin) and r.has(keys.dxl_id):
        r.problem(f"has both {keys.pin} and {keys.dxl_id}; a servo uses {keys.pin}, a "
                  f"Dynamixel uses {keys.dxl_id}")  # fmt: skip
        return None
    if r.has(keys.dxl_id):
        return MotorKind.DYNAMIXEL
    if r.has(keys.pin):
        return MotorKind.SERVO
    r.problem(f"{keys.pin} (for a servo) or {keys.dxl_id} (for a Dynamixel) is missing")
    return None


def _range(r: Reader, kind: MotorKind, keys: MotorKeys) -> tuple[int | None, int | None]:
    if kind is MotorKind.DYNAMIXEL:
        lo_key, hi_key = keys.dxl_min, keys.dxl_max
        lo, hi = limits.DYNAMIXEL_POSITIONS.start, limits.DYNAMIXEL_POSITIONS.stop - 1
    else:
        lo_key, hi_key = keys.servo_min, keys.servo_max
        lo, hi = limits.PWM_US_RANGE
    low = r.whole(lo_key, lo, hi, required=True)
    high = r.whole(hi_key, lo, hi, required=True)
    if low is not None and high is not None and low >= high:
        r.problem(f"{lo_key} {low} is not below {hi_key} {high}")
        return None, None
    return low, high


def _pin(r: Reader, kind: MotorKind, keys: MotorKeys) -> int | None:
    if kind is MotorKind.DYNAMIXEL:
        ids = limits.DYNAMIXEL_IDS
        return r.whole(keys.dxl_id, ids.start, ids.stop - 1, required=True)
    pins = limits.PWM_PINS
    return r.whole(keys.pin, pins.start, pins.stop - 1, required=True)


def _module(r: Reader, keys: MotorKeys) -> str | None:
    if not r.has(keys.module):
        if keys.type_required:  # the reference JSON always names the module
            r.problem(f"{keys.module} is missing")
            return None
        return "A"
    value = r.data[keys.module]
    if not isinstance(value, str) or value not in MODULES:
        r.problem(f"{keys.module} must be one of {', '.join(MODULES)}, not {show(value)}")
        return None
    return value


def parse_motor(data: object, index: int, source: str, keys: MotorKeys,
                problems: list[str]) -> Motor | None:  # fmt: skip
    """One Motor, or None after appending one message per problem to `problems`."""
    where = f"{source}: {motor_label(data, index)}"
    if not isinstance(data, Mapping):
        problems.append(f"{where}: must be a mapping of fields, not {show(data)}")
        return None
    before = len(problems)
    r = Reader(data, where, problems)
    kind = _kind(r, keys)
    if kind is not None:
        r.reject_unknown(keys.allowed(kind), keys.misplaced(kind))
    else:
        r.reject_unknown(keys.allowed(MotorKind.SERVO) | keys.allowed(MotorKind.DYNAMIXEL))
    motor_id = r.text(keys.id, required=True)
    name = r.text(keys.name)
    module = _module(r, keys)
    pin = _pin(r, kind, keys) if kind is not None else None
    low, high = _range(r, kind, keys) if kind is not None else (None, None)
    smoothing = r.number(keys.smoothing, 0.0, 1.0)
    inverted = r.flag(keys.inverted)
    default = r.choice(keys.default, tuple(d.value for d in DefaultPosition))
    if len(problems) > before:
        return None
    assert kind is not None and motor_id is not None and module is not None
    assert pin is not None and low is not None and high is not None
    return Motor(
        id=motor_id,
        name=name if name is not None else motor_id,
        kind=kind,
        module=module,
        pin=pin,
        min=low,
        max=high,
        smoothing=0.0 if smoothing is None else smoothing,
        inverted=bool(inverted),
        default_position=DefaultPosition(default or DefaultPosition.CENTER.value),
    )
