"""The top level of a creature file: our YAML and the reference host's JSON, to a Creature."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

from creature_tui.config._checks import check_duplicates, check_modules, check_unused_modules
from creature_tui.config._fields import Reader, did_you_mean, show
from creature_tui.config._motor import JSON_KEYS, YAML_KEYS, MotorKeys, parse_motor
from creature_tui.config._safety import BOUNDS, bounded, bounded_hold
from creature_tui.config.model import MODULES, SAFETY_THRESHOLDS, Creature, Motor, Safety, Threshold
from creature_tui.errors import ConfigError
from creature_tui.protocol import limits

_YAML_TOP = ("name", "description", "motors", "ports", "safety", "board_version")
_JSON_USED = ("name", "description", "motors", "servo_frequency", "power_draw_limit_watts",
              "power_draw_warning_watts", "power_draw_response_seconds")  # fmt: skip
# The reference host's files also carry data for its other programs (voice, gaze, DMX
# input, animations). We do not use it, and those files must load unchanged.
_JSON_OTHER = ("id", "version", "type", "channel_offset", "audio_channel", "universe",
               "mouth_slot", "position_min", "position_max", "head_offset_max", "voice",
               "speech_loop_animation_ids", "idle_animation_ids", "gaze", "inputs",
               "use_dmx", "sacn_universe")  # fmt: skip
_SERVO_HZ = 50  # the firmware runs every PWM servo at 50 Hz; it takes no frequency


def _motors(top: Reader, source: str, keys: MotorKeys) -> tuple[tuple[Motor, ...], bool]:
    """The motors that parsed, and whether every entry did (cross-checks need all)."""
    value = top.data.get("motors")
    if "motors" not in top.data:
        top.problem("motors is missing")
        return (), False
    if isinstance(value, list) and not value:
        top.problem("motors is empty: a creature needs at least one motor")
        return (), False
    if not isinstance(value, list):
        top.problem(f"motors must be a list of motors, not {show(value)}")
        return (), False
    parsed: list[tuple[int, Motor]] = []
    for index, entry in enumerate(value):
        motor = parse_motor(entry, index, source, keys, top.problems)
        if motor is not None:
            parsed.append((index, motor))
    check_duplicates(parsed, source, keys, top.problems)
    return tuple(m for _, m in parsed), len(parsed) == len(value)


def _per_module(top: Reader, key: str) -> Mapping[str, object]:
    table = top.mapping(key)
    if table is None:
        return {}
    good: dict[str, object] = {}
    for module, value in table.items():
        if module not in MODULES:
            top.problem(f"{key}: {show(module)} is not a module (modules are A, B, C, D)")
        else:
            good[module] = value
    return good


def _ports(top: Reader) -> dict[str, str]:
    ports: dict[str, str] = {}
    for module, value in _per_module(top, "ports").items():
        if not isinstance(value, str) or not value.strip():
            top.problem(f"ports: {module} must be a port path or URL, not {show(value)}")
        else:
            ports[module] = value.strip()
    return ports


def _board_versions(top: Reader) -> dict[str, int]:
    versions: dict[str, int] = {}
    known = limits.SUPPORTED_BOARD_VERSIONS
    for module, value in _per_module(top, "board_version").items():
        if isinstance(value, bool) or not isinstance(value, int) or value not in known:
            names = " or ".join(str(v) for v in known)
            top.problem(f"board_version: {module} must be {names}, not {show(value)}")
        else:
            versions[module] = value
    return versions


def _threshold(r: Reader, reading: str, keys: tuple[str, str, str]) -> Threshold:
    """warning/limit/hold_s, each optional (falls back to the default), bounded, cross-checked."""
    default: Threshold = getattr(Safety(), reading)
    warn_key, limit_key, hold_key = keys
    bound = BOUNDS[reading]
    reported = len(r.problems)
    warning = bounded(r, warn_key, r.number(warn_key, -math.inf, math.inf), bound)
    limit = bounded(r, limit_key, r.number(limit_key, -math.inf, math.inf), bound)
    hold = bounded_hold(r, hold_key, r.number(hold_key, -math.inf, math.inf))
    t = Threshold(
        default.warning if warning is None else warning,
        default.limit if limit is None else limit,
        default.hold_s if hold is None else hold,
    )
    if len(r.problems) == reported and t.warning >= t.limit:
        which = " (the default)" if limit is None else ""
        r.problem(f"{warn_key} {t.warning:g} is not below {limit_key} {t.limit:g}{which}")
    return t


def _safety(top: Reader) -> Safety:
    table = top.mapping("safety")
    base = Safety()
    if table is None:
        return base
    r = Reader(table, f"{top.where}: safety", top.problems)
    r.reject_unknown((*SAFETY_THRESHOLDS, "dynamixel_full_scale_load"))
    values: dict[str, Threshold] = {}
    for name in SAFETY_THRESHOLDS:
        sub = r.mapping(name)
        if sub is None:
            values[name] = getattr(base, name)
            continue
        sr = Reader(sub, f"{r.where}.{name}", top.problems)
        sr.reject_unknown(("warning", "limit", "hold_s"))
        values[name] = _threshold(sr, name, ("warning", "limit", "hold_s"))
    scale = r.whole("dynamixel_full_scale_load", 1, 1_000_000)
    return Safety(**values, dynamixel_full_scale_load=scale or base.dynamixel_full_scale_load)


def _finish(top: Reader, creature: Creature, all_motors: bool) -> Creature:
    # Module-wide checks only make sense once every motor is known: a motor that
    # failed to parse would make a module look empty or short.
    if all_motors:
        check_unused_modules(creature, top.problems, "ports", "board_version")
        check_modules(creature, top.problems)
    if top.problems:
        raise ConfigError(top.problems)
    return creature


def parse_yaml_creature(data: Mapping[str, object], source: str) -> Creature:
    """Our format. Raises ConfigError with every problem found."""
    top = Reader(data, source, [])
    top.reject_unknown(_YAML_TOP)
    name = top.text("name")
    motors, all_motors = _motors(top, source, YAML_KEYS)
    creature = Creature(
        name=name if name is not None else Path(source).stem,
        description=top.text("description", empty=True) or "",
        motors=motors,
        ports=MappingProxyType(_ports(top)),
        safety=_safety(top),
        board_versions=MappingProxyType(_board_versions(top)),
        source=source,
    )
    return _finish(top, creature, all_motors)


def parse_json_creature(data: Mapping[str, object], source: str) -> Creature:
    """The reference host's shape. Raises ConfigError with every problem found."""
    top = Reader(data, source, [])
    for key in data:
        if str(key) not in _JSON_USED and str(key) not in _JSON_OTHER:
            hint = did_you_mean(str(key), _JSON_USED)
            if hint:  # other unknown keys belong to the reference host's other programs
                top.problem(f"unknown field {str(key)!r}{hint}")
    name = top.text("name", required=True)
    if top.has("servo_frequency"):
        hz = top.number("servo_frequency", 1, 10_000)
        if hz is not None and hz != _SERVO_HZ:
            top.problem(f"servo_frequency {hz:g} is not supported: the board runs servos at 50 Hz")
    power = _threshold(top, "motor_power_w", ("power_draw_warning_watts",
                       "power_draw_limit_watts", "power_draw_response_seconds"))  # fmt: skip
    motors, all_motors = _motors(top, source, JSON_KEYS)
    creature = Creature(
        name=name or Path(source).stem,
        description=top.text("description", empty=True) or "",
        motors=motors,
        safety=Safety(motor_power_w=power),
        source=source,
    )
    return _finish(top, creature, all_motors)
