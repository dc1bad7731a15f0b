"""The motor model: fractions, clamping, inversion, defaults, CONFIG fields, module queries."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from creature_tui.config import Creature, DefaultPosition, Motor, MotorKind, Safety
from creature_tui.protocol import Config, DynamixelConfig, ServoConfig


def servo(**kw: object) -> Motor:
    fields: dict[str, object] = dict(
        id="jaw", name="Jaw", kind=MotorKind.SERVO, module="A", pin=0, min=1100, max=1900
    )
    fields.update(kw)
    return Motor(**fields)  # type: ignore[arg-type]


def dxl(**kw: object) -> Motor:
    fields: dict[str, object] = dict(
        id="neck", name="Neck", kind=MotorKind.DYNAMIXEL, module="A", pin=5, min=1024, max=3072
    )
    fields.update(kw)
    return Motor(**fields)  # type: ignore[arg-type]


def test_wire_pin_key_unit() -> None:
    assert (servo().wire_pin, servo().key, servo().unit) == ("0", ("A", "0"), "µs")
    assert (dxl().wire_pin, dxl(module="B").key, dxl().unit) == ("D5", ("B", "D5"), "ticks")


@pytest.mark.parametrize(
    ("default", "expected"),
    [(DefaultPosition.CENTER, 1500), (DefaultPosition.MIN, 1100), (DefaultPosition.MAX, 1900)],
)
def test_default_value_is_raw_and_ignores_inverted(default: DefaultPosition, expected: int) -> None:
    assert servo(default_position=default).default_value == expected
    assert servo(default_position=default, inverted=True).default_value == expected


def test_center_of_an_odd_range_rounds_down() -> None:
    assert servo(min=1000, max=1001).default_value == 1000


def test_from_fraction_and_inverted() -> None:
    m, inv = servo(), servo(inverted=True)
    assert [m.from_fraction(f) for f in (0, 0.5, 1, -3, 7)] == [1100, 1500, 1900, 1100, 1900]
    assert [inv.from_fraction(f) for f in (0, 0.25, 1)] == [1900, 1700, 1100]
    assert m.from_fraction(math.nan) == m.default_value


def test_to_fraction_is_the_inverse() -> None:
    m, inv = servo(), servo(inverted=True)
    assert [m.to_fraction(v) for v in (1100, 1500, 1900, 0, 9999)] == [0, 0.5, 1, 0, 1]
    assert [inv.to_fraction(v) for v in (1100, 1700, 1900)] == [1, 0.25, 0]
    assert m.to_fraction(math.nan) == 0.5
    assert servo(min=1500, max=1500).to_fraction(1500) == 0.0


def test_profile_velocity_and_config_field() -> None:
    assert [dxl(smoothing=s).profile_velocity for s in (0, 0.4, 0.9, 1)] == [267, 160, 27, 0]
    assert dxl(smoothing=0.4).config_field == DynamixelConfig(5, 1024, 3072, 160)
    assert servo().config_field == ServoConfig(0, 1100, 1900)


def test_safety_load_percentage() -> None:
    assert Safety().load_pct(-850) == 85.0
    assert Safety(dynamixel_full_scale_load=500).load_pct(250) == 50.0


def test_creature_module_queries() -> None:
    c = Creature(
        name="t",
        motors=(servo(module="B"), dxl(), servo(id="eye", pin=1)),
        ports={"C": "loop://"},
    )
    assert c.modules() == ("A", "B", "C")
    assert [m.id for m in c.motors_for("A")] == ["neck", "eye"]
    assert c.config_for("A") == Config(
        (DynamixelConfig(5, 1024, 3072, 267), ServoConfig(1, 1100, 1900))
    )
    assert (c.needs_dynamixel("A"), c.needs_dynamixel("B")) == (True, False)
    assert c.motor("B", "0").id == "jaw"
    assert c.motor_by_id("eye").pin == 1
    with pytest.raises(KeyError):
        c.motor("A", "0")
    with pytest.raises(KeyError):
        c.motor_by_id("tail")


ranges = st.tuples(st.integers(1, 20000), st.integers(1, 20000)).map(sorted)
any_float = st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(10**400), 10**400)


@given(ranges, any_float, st.booleans(), st.sampled_from(DefaultPosition))
def test_from_fraction_always_lands_in_range(
    bounds: list[int], fraction: float, inverted: bool, default: DefaultPosition
) -> None:
    m = servo(min=bounds[0], max=bounds[1], inverted=inverted, default_position=default)
    out = m.from_fraction(fraction)
    assert isinstance(out, int) and m.min <= out <= m.max
    assert 0.0 <= m.to_fraction(out) <= 1.0


@given(st.integers(0, 4094), st.integers(1, 4095), st.floats(0, 1), st.booleans())
def test_fraction_round_trip_within_one_unit(lo: int, width: int, f: float, inv: bool) -> None:
    m = dxl(min=lo, max=min(lo + width, 4095), inverted=inv)
    value = m.from_fraction(f)
    assert abs(m.from_fraction(m.to_fraction(value)) - value) <= 1
