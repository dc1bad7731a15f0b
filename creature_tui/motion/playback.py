"""Playback: a pose or an animation as targets over time, for the engine to sample each frame.

Plain picklable data and pure arithmetic: the engine (a thread or a child process) is handed
a `Playback` and its player (session/player.py) asks it for the targets of each frame. Its
tracks are the animation's `Curve`s, made when the file loaded: a frame costs a bisection
per track, and sending one to the engine copies two flat arrays, whatever the length.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from creature_tui.motion.animation import Animation, Curve, Key, between

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

MotorKey = tuple[str, str]  # (module, wire_pin), as the engine names a motor


@dataclass(frozen=True, slots=True)
class Playback:
    """Targets over time for some motors: a pose's ramp or an animation's tracks.

    `lead`: a track whose first key is after t=0 starts, in the first cycle, from the
    motor's current target (`begin` fills it in), so nothing snaps. A pose is one key per
    motor at `pose_time`. Tracks given as keys are made into curves here.
    """

    name: str
    kind: str  # "pose" | "animation"
    tracks: tuple[tuple[MotorKey, Curve], ...]
    ease: str = "linear"
    loop: bool = False
    lead: tuple[tuple[MotorKey, float], ...] = ()  # the first cycle's value at t=0, by motor

    def __post_init__(self) -> None:
        if any(not isinstance(c, Curve) for _, c in self.tracks):
            tracks = tuple((k, _curve(c)) for k, c in self.tracks)
            object.__setattr__(self, "tracks", tracks)

    @property
    def duration(self) -> float:
        return max((c.time(-1) for _, c in self.tracks if len(c)), default=0.0)

    def begin(self, current: Mapping[MotorKey, float]) -> Playback:
        """This playback starting from `current` targets (a lead-in from t=0 where needed)."""
        lead = tuple(
            (key, float(current[key]))
            for key, c in self.tracks
            if len(c) and c.time(0) > 0 and key in current
        )
        return replace(self, lead=lead)

    def targets_at(self, t: float) -> dict[MotorKey, float] | None:
        """The targets `t` seconds in; None once a playback that does not loop is over."""
        duration = self.duration
        lead = dict(self.lead)
        if t > duration:
            if not self.loop or duration <= 0:
                return None
            t, lead = t % duration, {}
        out = {}
        for key, c in self.tracks:
            if not len(c):
                continue
            if key in lead and t < c.time(0):
                out[key] = between(0.0, lead[key], c.time(0), c.values[0], t, self.ease)
            else:
                out[key] = c.at(t, self.ease)
        return out

    def end_targets(self) -> dict[MotorKey, float]:
        """Where a finished playback leaves its motors: every track's last value."""
        return {key: c.values[-1] for key, c in self.tracks if len(c)}


def _curve(keys: Curve | Sequence[Key]) -> Curve:
    return keys if isinstance(keys, Curve) else Curve.of(keys)


def pose_playback(creature: Creature, name: str) -> Playback:
    """The ramp into pose `name` over the creature's pose_time. Raises KeyError if unknown."""
    pose = creature.workshop.pose(name)
    at = creature.workshop.pose_time
    tracks = tuple(
        (creature.motor_by_id(motor).key, Curve.of(((at, float(value)),)))
        for motor, value in pose.values
    )
    return Playback(name, "pose", tracks)


def animation_playback(
    creature: Creature, animation: Animation, loop: bool | None = None
) -> Playback:
    """An animation for the engine: its tracks' curves by motor key. Raises KeyError for a
    motor the creature does not have (the loader has refused such files already)."""
    tracks = tuple((creature.motor_by_id(tr.motor).key, tr.curve) for tr in animation.tracks)
    looping = animation.loop if loop is None else loop
    return Playback(animation.name, "animation", tracks, animation.ease, looping)
