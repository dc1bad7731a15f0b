"""What `--pose NAME` and `--play FILE` name, checked before anything connects."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from creature_tui.errors import CreatureError
from creature_tui.motion.animation import Animation
from creature_tui.motion.files import load_animation


def resolve_motion(
    creature: Any, session: Any, pose: str | None, play: str | None
) -> tuple[str | None, Animation | None]:
    """(pose name, None) or (None, animation). Raises CreatureError (a ConfigError for a bad
    file) naming what is wrong: no creature, no such pose, no such file or animation."""
    if creature is None:
        raise CreatureError("--pose and --play need a creature file (--config FILE or --demo)")
    if pose is not None:
        names = creature.workshop.pose_names
        if pose not in names:
            known = ", ".join(names) or "none: add poses: to the creature file"
            raise CreatureError(f"--pose {pose!r}: no such pose (poses: {known})")
        return pose, None
    assert play is not None
    if Path(play).is_file():
        return None, load_animation(play, creature)
    animations = session.animations  # the creature's own, by name
    if play not in animations and os.path.lexists(play):  # a directory, a FIFO: said as such
        return None, load_animation(play, creature)
    if play not in animations:
        known = ", ".join(animations) or "none"
        problems = session.animation_problems
        why = f"; not loaded: {'; '.join(problems)}" if problems else ""
        raise CreatureError(
            f"--play {play!r}: no such file or animation (animations: {known}{why})"
        )
    return None, animations[play]
