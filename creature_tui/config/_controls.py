"""Reading `controls:`: keys held to move motors or pressed for poses, a gamepad's axes, buttons."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from creature_tui.config._fields import Reader, did_you_mean, is_number, show
from creature_tui.config.model import Creature
from creature_tui.config.workshop import AxisControl, ButtonControl, KeyControl, Workshop

ACTIONS = ("pose", "play", "stop", "estop")
# ESTOP, the console's own keys (docs/console.md) and the workshop's (1-9 are poses)
RESERVED_KEYS = ("space", "a", "z", "r", "c", "x", "b", "p", "d", "s", "m", "g", "t", "v",
                 "slash", "tab", "question_mark", "f1", "escape", "enter", "ctrl+q", "ctrl+p",
                 "ctrl+c", "ctrl+r", "ctrl+s", "ctrl+g", "ctrl+o", "ctrl+e", "ctrl+l")  # fmt: skip
MAX_RATE_PCT = 1000.0  # % of travel per second: the whole range in a tenth of a second


def _action(r: Reader, spec: object, poses: tuple[str, ...]) -> tuple[str, str | None] | None:
    """("pose", name) / ("play", name) / ("stop", None) / ("estop", None), or None (reported)."""
    if spec in ("stop", "estop"):
        return str(spec), None
    if isinstance(spec, Mapping) and len(spec) == 1:
        ((kind, target),) = spec.items()
        if kind in ("pose", "play") and isinstance(target, str) and target.strip():
            if kind == "pose" and target not in poses:
                r.problem(f"pose {target!r}: no such pose{did_you_mean(target, poses)}")
                return None
            return str(kind), target.strip()
    r.problem(
        f"must be {{motor: ID, rate: N%}}, {{pose: NAME}}, {{play: ANIMATION}}, stop or estop, "
        f"not {show(spec)}"
    )
    return None


def _rate(r: Reader, value: object) -> float | None:
    text = value.strip().removesuffix("%") if isinstance(value, str) else value
    try:
        pct = float(text) if isinstance(text, str) else float(text) if is_number(text) else None  # type: ignore[arg-type]
    except ValueError:
        pct = None
    if pct is None or not -MAX_RATE_PCT <= pct <= MAX_RATE_PCT or pct == 0:
        r.problem(f"rate must be a percentage of travel per second such as 50% or -50%, "
                  f"non-zero, at most {MAX_RATE_PCT:g}%, not {show(value)}")  # fmt: skip
        return None
    return pct / 100.0


def _key(
    name: str, spec: object, creature: Creature, r: Reader, poses: tuple[str, ...]
) -> KeyControl | None:
    if name in RESERVED_KEYS or (len(name) == 1 and name in "123456789"):
        r.problem("is one of the console's own keys (space is ESTOP, 1-9 the first nine poses)")
        return None
    if isinstance(spec, Mapping) and "motor" in spec:
        kr = Reader(spec, r.where, r.problems)
        kr.reject_unknown(("motor", "rate"))
        motor = kr.text("motor", required=True)
        ids = [m.id for m in creature.motors]
        if motor is not None and motor not in ids:
            kr.problem(f"motor {motor!r}: no such motor{did_you_mean(motor, ids)}")
            motor = None
        rate = _rate(kr, spec.get("rate", "50%"))
        return KeyControl(name, motor=motor, rate=rate) if motor and rate else None
    action = _action(r, spec, poses)
    return KeyControl(name, action=action[0], target=action[1]) if action else None


def _section(r: Reader, key: str, prefix: str) -> list[tuple[str, object, Reader]]:
    table = r.mapping(key)
    out = []
    for name, spec in (table or {}).items():
        sr = Reader({}, f"{r.where}.{key}.{name}", r.problems)
        if prefix and not str(name).startswith(prefix):
            sr.problem(f"is not an evdev code name such as {prefix}X")
            continue
        out.append((str(name), spec, sr))
    return out


def _axis(name: str, spec: object, creature: Creature, r: Reader) -> AxisControl | None:
    data = {"motor": spec} if isinstance(spec, str) else spec
    if not isinstance(data, Mapping):
        r.problem(f"must be a motor id or {{motor: ID, invert: true}}, not {show(spec)}")
        return None
    ar = Reader(data, r.where, r.problems)
    ar.reject_unknown(("motor", "invert"))
    motor = ar.text("motor", required=True)
    ids = [m.id for m in creature.motors]
    if motor is not None and motor not in ids:
        ar.problem(f"motor {motor!r}: no such motor{did_you_mean(motor, ids)}")
        return None
    invert = ar.flag("invert")
    return AxisControl(name, motor, bool(invert)) if motor else None


def parse_controls(
    table: Mapping[str, Any], creature: Creature, workshop: Workshop, top: Reader
) -> Workshop:
    """`controls:` into the workshop; problems go to `top` (file, section, key and field)."""
    r = Reader(table, f"{top.where}: controls", top.problems)
    r.reject_unknown(("keys", "gamepad"))
    poses = workshop.pose_names
    keys = [_key(n, s, creature, sr, poses) for n, s, sr in _section(r, "keys", "")]
    axes: list[AxisControl | None] = []
    buttons: list[ButtonControl | None] = []
    pad = r.mapping("gamepad")
    if pad is not None:
        pr = Reader(pad, f"{r.where}.gamepad", top.problems)
        pr.reject_unknown(("axes", "buttons"))
        axes = [_axis(n, s, creature, sr) for n, s, sr in _section(pr, "axes", "ABS_")]
        for n, s, sr in _section(pr, "buttons", "BTN_"):
            action = _action(sr, s, poses)
            buttons.append(ButtonControl(n, action[0], action[1]) if action else None)
    return dataclasses.replace(
        workshop,
        keys=tuple(k for k in keys if k is not None),
        axes=tuple(a for a in axes if a is not None),
        buttons=tuple(b for b in buttons if b is not None),
    )
