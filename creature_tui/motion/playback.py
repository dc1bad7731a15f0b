"""Playback: a pose or an animation as targets over time, and the engine-side player that runs it.

Everything here is plain picklable data and pure arithmetic: the engine (a thread or a child
process) is handed a `Playback` and asks its `Player` for the targets of each frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from creature_tui.motion.animation import Animation, Key, curve
from creature_tui.session.events import Level, Notice

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

MotorKey = tuple[str, str]  # (module, wire_pin), as the engine names a motor
PROGRESS_EVERY = 1.0  # seconds between "playing" events while a playback runs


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


@dataclass(frozen=True, slots=True)
class MotionChanged(Notice):
    """A pose or animation started, played on, looped, finished, was stopped or refused.

    `at` is how far in it was at `t` (seconds), `duration` its length; `targets` (on the
    last event of a playback) where it left each motor: (module, pin, value) triples.
    """

    name: str = ""
    what: str = ""  # "pose" | "animation"
    state: str = ""  # "playing" | "looped" | "finished" | "stopped" | "refused"
    at: float = 0.0
    duration: float = 0.0
    loop: bool = False
    targets: tuple[tuple[str, str, int], ...] = field(default=())


class Player:
    """The engine's side: at most one playback at a time, its start time, its events."""

    def __init__(self) -> None:
        self.playback: Playback | None = None
        self._start = 0.0
        self._told = 0.0  # when the last "playing" event went out
        self._cycle = 0
        self._last: dict[MotorKey, float] = {}

    def _event(self, now: float, state: str, at: float, why: str = "") -> MotionChanged:
        pb = self.playback
        assert pb is not None
        # The start, the end and a refusal are news; "where it is" each second is detail.
        level = {"refused": Level.WARNING, "playing": Level.DEBUG if at else Level.INFO}.get(
            state, Level.INFO
        )
        where = f" at {at:.1f} of {pb.duration:.1f} s" if pb.kind == "animation" else ""
        text = f"{pb.kind} {pb.name}: {state}{where}{f' ({why})' if why else ''}"
        last = self._last if state in ("finished", "stopped") else {}
        targets = tuple((m, p, round(v)) for (m, p), v in sorted(last.items()))
        return MotionChanged(None, now, level, text, "motion", pb.name, pb.kind, state, at,
                             pb.duration, pb.loop, targets)  # fmt: skip

    def start(
        self, playback: Playback, now: float, current: Mapping[MotorKey, float], armed: bool
    ) -> list[MotionChanged]:
        """Start `playback` from the `current` targets (stopping what played); refused unarmed."""
        events = self.stop(now, f"{playback.kind} {playback.name} started")
        if not armed:
            self.playback = playback
            events.append(self._event(now, "refused", 0.0, "not armed"))
            self.playback = None
            return events
        self.playback = playback.begin(current)
        self._start = self._told = now
        self._cycle = 0
        self._last = {}
        events.append(self._event(now, "playing", 0.0))
        return events

    def stop(self, now: float, reason: str) -> list[MotionChanged]:
        """Drop the playback (disarm, ESTOP, link loss, the operator): its motors hold."""
        if self.playback is None:
            return []
        event = self._event(now, "stopped", now - self._start, reason)
        self.playback = None
        return [event]

    def tick(self, now: float) -> tuple[dict[MotorKey, float], list[MotionChanged]]:
        """The targets for the frame being built at `now`, and what to tell about it."""
        pb = self.playback
        if pb is None:
            return {}, []
        at = now - self._start
        targets = pb.targets_at(at)
        if targets is None:
            self._last = pb.end_targets()
            event = self._event(now, "finished", pb.duration)
            self.playback = None
            return self._last, [event]
        self._last = targets
        events = []
        cycle = int(at // pb.duration) if pb.loop and pb.duration > 0 else 0
        if cycle != self._cycle:
            self._cycle, self._told = cycle, now
            events.append(self._event(now, "looped", at % pb.duration))
        elif now - self._told >= PROGRESS_EVERY:
            self._told = now
            events.append(self._event(now, "playing", at))
        return targets, events


class MotionTracker:
    """A session listener: the latest MotionChanged, and the targets a playback left behind
    written back into the session's own copy (so a slider moves on from there)."""

    def __init__(self, targets: dict[MotorKey, int]) -> None:
        self.accepts = frozenset({MotionChanged})
        self.latest: MotionChanged | None = None
        self._targets = targets

    def on_event(self, event: object) -> None:
        if isinstance(event, MotionChanged):
            self.latest = event
            for module, pin, value in event.targets:
                if (module, pin) in self._targets:
                    self._targets[(module, pin)] = value
