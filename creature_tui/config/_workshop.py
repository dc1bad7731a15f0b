"""Reading a creature file's poses, pose_time, animations and controls into a Workshop."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from creature_tui.config._controls import parse_controls
from creature_tui.config._fields import Reader, did_you_mean, is_number, show
from creature_tui.config.model import Creature, Motor
from creature_tui.config.workshop import Pose, Workshop
from creature_tui.errors import ConfigError

WORKSHOP_KEYS = ("poses", "pose_time", "animations", "controls")
NAMED_VALUES = ("min", "max", "center", "default")
_VALUE_HELP = "a number, min, max, center, default or a percentage such as 25%"


def split_workshop(data: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The creature's own fields, and the workshop fields (parsed after the motors)."""
    rest = {k: v for k, v in data.items() if k not in WORKSHOP_KEYS}
    return rest, {k: v for k, v in data.items() if k in WORKSHOP_KEYS}


def motor_value(motor: Motor, value: object) -> int | str:
    """A pose or keyframe value in raw units, or the reason it is refused (a message tail).

    Percentages are of the motor's travel as its slider shows it (`inverted` applied);
    min, max and default are raw, as the motor's own `default:` field reads them.
    """
    if is_number(value):
        if not isinstance(value, int):  # 1500.0 too, as a motor's own fields refuse it
            return f"{show(value)} must be a whole number of {motor.unit}"
        raw = value
        if not motor.min <= raw <= motor.max:
            return f"{show(value)} is outside {motor.id}'s range {motor.min}-{motor.max}"
        return raw
    if isinstance(value, str):
        word = value.strip().lower()
        if word == "min":
            return motor.min
        if word == "max":
            return motor.max
        if word == "center":
            return (motor.min + motor.max) // 2
        if word == "default":
            return motor.default_value
        if word.endswith("%"):
            return _percent(motor, word[:-1], value)
    return f"{show(value)} must be {_VALUE_HELP}"


def _percent(motor: Motor, number: str, value: str) -> int | str:
    try:
        pct = float(number)
    except ValueError:
        return f"{show(value)} must be {_VALUE_HELP}"
    if not 0.0 <= pct <= 100.0:
        return f"{show(value)} is outside 0%-100%"
    return motor.from_fraction(pct / 100.0)


def _motor_map(r: Reader, creature: Creature, entry: Mapping[str, Any]) -> list[tuple[str, int]]:
    """motor id -> value pairs of one mapping (a pose, a keyframe), one problem per bad one."""
    out: list[tuple[str, int]] = []
    ids = [m.id for m in creature.motors]
    for key, value in entry.items():
        name = str(key)
        try:
            motor = creature.motor_by_id(name)
        except KeyError:
            r.problem(f"{name}: no such motor{did_you_mean(name, ids)}")
            continue
        raw = motor_value(motor, value)
        if isinstance(raw, str):
            r.problem(f"{name}: {raw}")
        else:
            out.append((motor.id, raw))
    return out


def parse_pose(name: str, spec: object, creature: Creature, r: Reader) -> Pose | None:
    """One pose: a mapping of motor values, or one value for every motor (`rest: default`)."""
    where = Reader({}, f"{r.where}: poses.{name}", r.problems)
    if isinstance(spec, Mapping):
        if not spec:
            where.problem("a pose needs at least one motor")
            return None
        before = len(r.problems)
        values = _motor_map(where, creature, spec)
        return Pose(name, tuple(values)) if len(r.problems) == before else None
    values = []
    for motor in creature.motors:
        raw = motor_value(motor, spec)
        if isinstance(raw, str):
            where.problem(f"{motor.id}: {raw}")
            return None
        values.append((motor.id, raw))
    return Pose(name, tuple(values))


def _poses(top: Reader, creature: Creature) -> tuple[Pose, ...]:
    table = top.mapping("poses")
    if table is None:
        return ()
    poses = [parse_pose(str(name), spec, creature, top) for name, spec in table.items()]
    return tuple(p for p in poses if p is not None)


def _animations(top: Reader) -> tuple[str, ...]:
    value = top.data.get("animations")
    if value is None:
        return ()
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not all(isinstance(x, str) and x.strip() for x in items):
        top.problem(f"animations must be a list of file paths, not {show(value)}")
        return ()
    return tuple(x.strip() for x in items)


def parse_workshop(extra: Mapping[str, Any], creature: Creature) -> Workshop:
    """The workshop fields of one creature file. Raises ConfigError with every problem."""
    top = Reader(extra, creature.source, [])
    pose_time = top.number("pose_time", 0.0, 60.0)
    poses = _poses(top, creature)
    workshop = Workshop(
        poses=poses,
        pose_time=0.5 if pose_time is None else pose_time,
        animations=_animations(top),
        animations_listed="animations" in extra,
    )
    controls = top.mapping("controls")
    if controls is not None:
        workshop = parse_controls(controls, creature, workshop, top)
    if top.problems:
        raise ConfigError(top.problems)
    return workshop


EXTENDS_KEYS = ("name", "description", "extends")


def build_yaml_creature(
    own: Mapping[str, Any], extra: Mapping[str, Any], source: str,
    parse: Callable[[Mapping[str, Any], str], Creature],
) -> Creature:  # fmt: skip
    """Our YAML creature with its workshop fields; with `extends: FILE.json`, the motors,
    ports and safety of that reference-host file (which loads unchanged) instead of its own.

    Raises ConfigError naming the file and the field.
    """
    if "extends" not in own:
        return with_workshop(parse(own, source), extra)
    top = Reader(own, source, [])
    why = ("comes from the file `extends` names: leave it out", "")
    top.reject_unknown(EXTENDS_KEYS, {k: why for k in ("motors", "ports", "safety")})
    target = top.text("extends")
    if top.problems or target is None:
        raise ConfigError(top.problems)
    from creature_tui.config.load import load_creature  # load.py calls this module

    path = Path(source).parent / target
    base = load_creature(path)
    name = top.text("name") or base.name
    description = top.text("description", empty=True) or base.description
    if top.problems:
        raise ConfigError(top.problems)
    creature = dataclasses.replace(base, name=name, description=description, source=source)
    creature = with_workshop(creature, extra)
    workshop = dataclasses.replace(creature.workshop, extends=str(path))
    return dataclasses.replace(creature, workshop=workshop)


def with_workshop(creature: Creature, extra: Mapping[str, Any]) -> Creature:
    """The creature with its workshop fields parsed (unchanged when it has none).

    Raises ConfigError naming the file, the pose or control and the field.
    """
    if not extra:
        return creature
    return dataclasses.replace(creature, workshop=parse_workshop(extra, creature))
