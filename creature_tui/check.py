"""`creature-tui --config FILE --check`: validate a creature file, its poses, animations and
controls too, and show what would be sent (its motors per module, each exact CONFIG line)."""

from __future__ import annotations

from typing import TextIO

from creature_tui.config.load import load_creature
from creature_tui.config.model import Creature, MotorKind
from creature_tui.errors import ConfigError, LocalProtocolError
from creature_tui.motion.files import read_animations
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


def workshop_lines(creature: Creature, problems: list[str]) -> list[str]:
    """One line per pose, animation and control group; none for a creature without them.

    Reads every animation file: those that do not read are left out, and why goes into
    `problems` (each naming its file), as the console leaves them out.
    """
    ws = creature.workshop
    read = read_animations(creature)
    animations = read.found
    problems += read.problems
    lines = []
    if ws.poses:
        lines.append(f"poses (ramp {ws.pose_time:g} s): " + ", ".join(ws.pose_names))
    for anim in animations:
        motors = ", ".join(tr.motor for tr in anim.tracks)
        how = ", ".join(x for x in (anim.ease, "loops" if anim.loop else "") if x)
        lines.append(f"animation {anim.name}: {anim.duration:g} s, {how}; {motors} ({anim.source})")
    if ws.keys:
        lines.append(f"keys: {', '.join(k.key for k in ws.keys)}")
    if ws.axes or ws.buttons:
        pad = [a.axis for a in ws.axes] + [b.button for b in ws.buttons]
        lines.append(f"gamepad: {', '.join(pad)}")
    return lines


def run_check(path: str, out: TextIO, err: TextIO) -> int:
    """Exit status 0 and a summary on `out` for a good file; 1 and the problems on `err`.

    A bad animation file is listed (status 1), and what does load is summed up as well.
    """
    problems: list[str] = []
    try:
        creature = load_creature(path)
        lines = summary(creature)
        lines += workshop_lines(creature, problems)
    except ConfigError as error:
        for problem in error.problems:
            print(problem, file=err)
        count = len(error.problems)
        print(f"{path}: {count} problem{'s' if count != 1 else ''}, not loaded", file=err)
        return 1
    except LocalProtocolError as error:  # the loader checks every CONFIG; this is a bug
        print(f"{path}: cannot encode a CONFIG line: {error}", file=err)
        return 1
    for line in lines:
        print(line, file=out)
    if problems:
        for problem in problems:
            print(problem, file=err)
        count = len(problems)
        print(f"{path}: {count} problem{'s' if count != 1 else ''} with its animations: "
              "the creature loads without those", file=err)  # fmt: skip
        return 1
    print(f"{path}: OK", file=out)
    return 0
