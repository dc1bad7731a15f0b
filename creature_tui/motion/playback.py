"""Playback: a pose or an animation as targets over time, for the engine to sample each frame.

Plain picklable data and pure arithmetic: the engine (a thread or a child process) is handed
a `Playback` and its player (session/player.py) asks it for the targets of each frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from creature_tui.motion.animation import Animation, Key, curve

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

MotorKey = tuple[str, str]  # (module, wire_pin), as the engine names a motor


@dataclass(frozen=True, slots=True)
class Playback:
    """Targets over time for some motors: a pose's ramp or an animation's tracks.

    `lead_in`: a track whose first key is after t=0 starts from the motor's current target
    (`begin` fills it in), so nothing snaps. A pose is one key per motor at `pose_time`.
    """

    name: str
    kind: str  # "pose" | "animation"
    tracks: tuple[tuple[MotorKey, tuple[Key, ...]], ...]
    ease: str = "linear"
    loop: bool = False
    first: tuple[tuple[MotorKey, tuple[Key, ...]], ...] = ()  # tracks of the first cycle

    @property
    def duration(self) -> float:
        return max((keys[-1][0] for _, keys in self.tracks if keys), default=0.0)

    def begin(self, current: Mapping[MotorKey, float]) -> Playback:
        """This playback starting from `current` targets (a lead-in key at t=0 where needed)."""
        first = []
        for key, keys in self.tracks:
            if keys and keys[0][0] > 0 and key in current:
                keys = ((0.0, float(current[key])), *keys)
            first.append((key, keys))
        return replace(self, first=tuple(first))

    def targets_at(self, t: float) -> dict[MotorKey, float] | None:
        """The targets `t` seconds in; None once a playback that does not loop is over."""
        duration = self.duration
        tracks = self.first or self.tracks
        if t > duration:
            if not self.loop or duration <= 0:
                return None
            t, tracks = t % duration, self.tracks
        return {key: curve(keys, t, self.ease) for key, keys in tracks if keys}

    def end_targets(self) -> dict[MotorKey, float]:
        """Where a finished playback leaves its motors: every track's last value."""
        return {key: keys[-1][1] for key, keys in self.tracks if keys}


def pose_playback(creature: Creature, name: str) -> Playback:
    """The ramp into pose `name` over the creature's pose_time. Raises KeyError if unknown."""
    pose = creature.workshop.pose(name)
    at = creature.workshop.pose_time
    tracks = tuple(
        (creature.motor_by_id(motor).key, ((at, float(value)),)) for motor, value in pose.values
    )
    return Playback(name, "pose", tracks)


def animation_playback(
    creature: Creature, animation: Animation, loop: bool | None = None
) -> Playback:
    """An animation for the engine: its tracks by motor key. Raises KeyError for a motor the
    creature does not have (the loader has refused such files already)."""
    tracks = tuple((creature.motor_by_id(tr.motor).key, tr.keys) for tr in animation.tracks)
    looping = animation.loop if loop is None else loop
    return Playback(animation.name, "animation", tracks, animation.ease, looping)
