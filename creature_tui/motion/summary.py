"""`creature-tui --config FILE --check`: validate a creature file, its poses, animations and
controls too, and show what would be sent."""

from __future__ import annotations

from typing import TextIO

from creature_tui.config.check import summary
from creature_tui.config.load import load_creature
from creature_tui.config.model import Creature
from creature_tui.errors import ConfigError, LocalProtocolError
from creature_tui.motion.files import load_animations


def workshop_lines(creature: Creature) -> list[str]:
    """One line per pose, animation and control group; none for a creature without them.

    Reads every animation file. Raises ConfigError listing the problems of every file.
    """
    ws = creature.workshop
    animations = load_animations(creature)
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
    """Exit status 0 and a summary on `out` for a good file; 1 and the problems on `err`."""
    try:
        creature = load_creature(path)
        lines = summary(creature)
        lines += workshop_lines(creature)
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
    print(f"{path}: OK", file=out)
    return 0
