"""Checks across motors and modules: duplicates, what one board can carry, versions, ports."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from creature_tui.config._motor import MotorKeys
from creature_tui.config.model import Creature, Motor, MotorKind
from creature_tui.errors import LocalProtocolError
from creature_tui.protocol import encode, limits


def check_duplicates(parsed: Sequence[tuple[int, Motor]], source: str, keys: MotorKeys,
                     problems: list[str]) -> None:  # fmt: skip
    """One message per motor that reuses an earlier motor's id or (module, pin)."""
    ids: dict[str, int] = {}
    pins: dict[tuple[str, str], Motor] = {}
    for index, motor in parsed:
        if motor.id in ids:
            problems.append(
                f"{source}: motor #{index + 1}: id {motor.id!r} is already used by "
                f"motor #{ids[motor.id] + 1}"
            )
        else:
            ids[motor.id] = index
        if motor.key in pins:
            field = keys.dxl_id if motor.kind is MotorKind.DYNAMIXEL else keys.pin
            problems.append(
                f"{source}: motor {motor.id!r}: module {motor.module} {field} {motor.pin} "
                f"is already used by motor {pins[motor.key].id!r}"
            )
        else:
            pins[motor.key] = motor


def check_modules(creature: Creature, problems: list[str]) -> None:
    """What each board can take: POS width, CONFIG length, hardware version."""
    src = creature.source
    for module in sorted({m.module for m in creature.motors}):
        motors = creature.motors_for(module)
        if len(motors) > limits.MAX_DATA_FIELDS:
            problems.append(
                f"{src}: module {module}: {len(motors)} motors, but a POS line carries at "
                f"most {limits.MAX_DATA_FIELDS}; move some to another module"
            )
            continue
        try:
            encode(creature.config_for(module))
        except LocalProtocolError as err:
            problems.append(
                f"{src}: module {module}: the board would refuse its CONFIG line ({err}); "
                "move some motors to another module"
            )
        version = creature.board_versions.get(module)
        dxl = next((m for m in motors if m.kind is MotorKind.DYNAMIXEL), None)
        if dxl is not None and version is not None and version < limits.DYNAMIXEL_MIN_BOARD_VERSION:
            problems.append(
                f"{src}: motor {dxl.id!r}: type dynamixel needs version "
                f"{limits.DYNAMIXEL_MIN_BOARD_VERSION} hardware, but board_version for "
                f"module {module} is {version}"
            )


def check_unused_modules(creature: Creature, problems: list[str], ports_key: str,
                         version_key: str) -> None:  # fmt: skip
    """A port or a board version for a module without motors is almost surely a slip."""
    used = {m.module for m in creature.motors}
    for key, table in ((ports_key, creature.ports), (version_key, creature.board_versions)):
        for module in _sorted_keys(table):
            if module not in used:
                problems.append(
                    f"{creature.source}: {key}: module {module} has no motors (a board "
                    "needs at least one motor in its CONFIG)"
                )


def _sorted_keys(table: Mapping[str, object]) -> list[str]:
    return sorted(table)
