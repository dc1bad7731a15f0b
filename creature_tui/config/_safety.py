"""How far each safety threshold may go: a limit its sensor never reports turns the check off."""

from __future__ import annotations

from dataclasses import dataclass

from creature_tui.config._fields import Reader, show


@dataclass(frozen=True, slots=True)
class Bound:
    """The plausible warning/limit range of one reading, and why nothing outside it is."""

    lo: float
    hi: float
    unit: str
    top: str  # why a threshold above `hi` is refused
    bottom: str  # why one below `lo` is refused


# The tops are what each sensor can report: a limit above them could never trip.
BOUNDS: dict[str, Bound] = {
    "motor_power_w": Bound(0.5, 500.0, "W",
                           "far beyond what a creature board's motor supply carries",
                           "the motors draw that much standing still"),
    "board_temp_f": Bound(32.0, 257.0, "°F",
                          "the most the board's temperature sensor reports (MCP9808: 125 °C)",
                          "a board in any room a creature works in is warmer"),
    "dynamixel_temp_f": Bound(32.0, 212.0, "°F",
                              "a Dynamixel shuts itself down at its temperature limit, "
                              "at most 100 °C",
                              "a servo in any room a creature works in is warmer"),
    "dynamixel_load_pct": Bound(1.0, 100.0, "%",
                                "100 % is a Dynamixel's full-scale load",
                                "a servo holding still reports that much"),
}  # fmt: skip
HOLD_MAX_S = 60.0  # the reference host holds 5-10 s; a minute over a limit is damage done


def bounded(r: Reader, key: str, value: float | None, bound: Bound) -> float | None:
    """`value` if it lies within `bound`, else None and a message saying why not."""
    if value is None:
        return None
    given = show(r.data[key])
    if value > bound.hi:
        r.problem(f"{key} {given} is above {bound.hi:g} {bound.unit}, {bound.top}: "
                  "a check with that level could never trip")  # fmt: skip
        return None
    if value < bound.lo:
        r.problem(f"{key} {given} is below {bound.lo:g} {bound.unit}: "
                  f"{bound.bottom}, so the check would trip at once")  # fmt: skip
        return None
    return value


def bounded_hold(r: Reader, key: str, value: float | None) -> float | None:
    """A hold time within 0..HOLD_MAX_S, else None and a message saying why not."""
    if value is None:
        return None
    if value < 0:
        r.problem(f"{key} {show(r.data[key])} must not be negative")
        return None
    if value > HOLD_MAX_S:
        r.problem(f"{key} {show(r.data[key])} is over {HOLD_MAX_S:g} s: a reading over its "
                  "limit for that long has done its damage before ESTOP")  # fmt: skip
        return None
    return value
