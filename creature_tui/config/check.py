"""What `--check` says of a creature file: its motors per module and each exact CONFIG line."""

from __future__ import annotations

from creature_tui.config.model import Creature, MotorKind
from creature_tui.protocol import encode


def visible(line: bytes) -> str:
    """A wire line with tabs, CR and LF spelled as escapes, the newline dropped."""
    text = line.decode("ascii").removesuffix("\n")
    return text.replace("\\", "\\\\").replace("\t", "\\t").replace("\r", "\\r").replace("\n", "\\n")


def _module_summary(creature: Creature, module: str) -> str:
    motors = creature.motors_for(module)
    servos = sum(1 for m in motors if m.kind is MotorKind.SERVO)
    dxl = len(motors) - servos
    parts = [f"{servos} servo{'s' if servos != 1 else ''}"] if servos else []
    if dxl:
        parts.append(f"{dxl} Dynamixel{'s' if dxl != 1 else ''}")
    port = creature.ports.get(module)
    version = creature.board_versions.get(module)
    extra = [f"port {port}"] if port else []
    extra += [f"board version {version}"] if version is not None else []
    needs = " (needs version 4)" if creature.needs_dynamixel(module) else ""
    tail = f"; {', '.join(extra)}" if extra else ""
    return f"  module {module}: {', '.join(parts) or 'no motors'}{needs}{tail}"


def summary(creature: Creature) -> list[str]:
    """Name, motors per module, then each module's exact CONFIG line with visible tabs."""
    lines = [f"{creature.name}: {len(creature.motors)} motors in {creature.source}"]
    if creature.description:
        lines.append(f"  {creature.description}")
    lines += [_module_summary(creature, m) for m in creature.modules()]
    lines.append("CONFIG lines:")
    for module in creature.modules():
        lines.append(f"{module}  {visible(encode(creature.config_for(module)))}")
    return lines
