"""Reading `controls:`: keys held to move motors or pressed for poses, a gamepad's axes, buttons."""

from __future__ import annotations

import dataclasses
import re
import unicodedata
from collections.abc import Mapping
from typing import Any

from creature_tui.config._fields import Reader, did_you_mean, is_number, show
from creature_tui.config.model import Creature
from creature_tui.config.workshop import AxisControl, ButtonControl, KeyControl, Workshop

ACTIONS = ("pose", "play", "stop", "estop")
# Every key the console binds on a screen where the control keys are bound (a replay binds
# none of them), as Textual names keys: ESTOP, the console's own keys (docs/console.md), the
# workshop's (1-9 are poses), a slider's, a scrolled pane's and a table's, the dialogs' and
# Textual's own. Data, since config/ may not import ui/: tests/test_hostile_files.py holds
# every screen's bindings against it, so that the two cannot drift.
RESERVED_KEYS = ("space", "a", "z", "r", "c", "x", "b", "p", "d", "s", "m", "g", "t", "v", "q",
                 "y", "slash", "tab", "shift+tab", "question_mark", "f1", "escape", "enter",
                 "up", "down", "left", "right", "home", "end", "pageup", "pagedown",
                 "ctrl+home", "ctrl+end", "ctrl+pageup", "ctrl+pagedown", "super+c",
                 "ctrl+q", "ctrl+p", "ctrl+c", "ctrl+r", "ctrl+s", "ctrl+g", "ctrl+o", "ctrl+e",
                 "ctrl+l", *"123456789")  # fmt: skip
# Names Textual takes for one key (textual.keys.KEY_ALIASES): ctrl+i is tab, ctrl+m enter.
KEY_ALIASES = {"ctrl+i": "tab", "ctrl+m": "enter", "ctrl+left_square_brace": "escape",
               "ctrl+space": "ctrl+at", "newline": "ctrl+j"}  # fmt: skip
# A single character goes by its Unicode name, as Textual's binding does (`.` is full_stop),
# with Textual's short names for these.
_CHARACTER_NAMES = {"solidus": "slash", "reverse_solidus": "backslash",
                    "commercial_at": "at", "hyphen_minus": "minus", "plus_sign": "plus",
                    "low_line": "underscore"}  # fmt: skip
_KEY_NAME = re.compile(r"[a-z0-9_]+(\+[a-z0-9_]+)*|[A-Z]")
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


def key_names(name: str) -> list[str]:
    """The keys one binding's name stands for, as Textual reads it: split on commas, each
    stripped, a single character by its name (`?` is question_mark). Empty parts stay ""."""
    keys = []
    for part in (p.strip() for p in name.split(",")):
        if len(part) == 1 and not part.isalnum():
            try:
                part = unicodedata.name(part).lower().replace("-", "_").replace(" ", "_")
            except ValueError:
                part = "tab" if part == "\t" else part
            part = _CHARACTER_NAMES.get(part, part)
        keys.append(part)
    return keys


def _taken(key: str) -> bool:
    return key in RESERVED_KEYS or KEY_ALIASES.get(key) in RESERVED_KEYS


def _keys_of(name: str, r: Reader) -> list[str] | None:
    """The binding's keys, or None when one is not a key or is the console's (reported)."""
    keys = key_names(name)
    bad = [k for k in keys if not _KEY_NAME.fullmatch(k) and not (len(k) == 1 and k.isalnum())]
    if bad:
        what = repr(bad[0]) if bad[0] else "an empty key name"
        r.problem(f"{what} is not a key: name keys as Textual does (j, full_stop, ctrl+x, f5), "
                  "several split by commas")  # fmt: skip
        return None
    taken = [k for k in keys if _taken(k)]
    if taken:
        key = taken[0]
        which = "is" if keys == [name] else f"{key} is"
        if key not in RESERVED_KEYS:
            which = f"{which} {KEY_ALIASES[key]} to Textual,"
        r.problem(f"{which} one of the console's own keys (space is ESTOP, 1-9 the first nine "
                  "poses)")  # fmt: skip
        return None
    return keys


def _key(
    name: str, spec: object, creature: Creature, r: Reader, poses: tuple[str, ...]
) -> KeyControl | None:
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


def _keys(r: Reader, creature: Creature, poses: tuple[str, ...]) -> list[KeyControl | None]:
    """Every key binding; a key that two bindings name is refused in the second (Textual
    would run the first bound, whatever the other does: a motor's key had beaten ESTOP)."""
    bound: dict[str, str] = {}
    controls = []
    for name, spec, sr in _section(r, "keys", ""):
        keys = _keys_of(name, sr)
        if keys is None:
            continue
        twice = [k for k in keys if k in bound or keys.count(k) > 1]
        if twice:
            key = twice[0]
            first = f"controls.keys.{bound[key]}" if key in bound else "this binding"
            sr.problem(f"{key} is also bound by {first}")
            continue
        bound.update(dict.fromkeys(keys, name))
        controls.append(_key(",".join(keys), spec, creature, sr, poses))
    return controls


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
    keys = _keys(r, creature, poses)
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
