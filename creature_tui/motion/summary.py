"""What `--check` says about a creature's poses, animations and controls."""

from __future__ import annotations

from creature_tui.config.model import Creature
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
