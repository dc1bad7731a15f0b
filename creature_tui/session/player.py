"""The engine's player: one pose or animation at a time, sampled into each frame's targets."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from creature_tui.protocol.positions import lround
from creature_tui.session.events import Level, MotionChanged

if TYPE_CHECKING:
    from creature_tui.motion.playback import Playback

MotorKey = tuple[str, str]  # (module, wire_pin), as the engine names a motor
PROGRESS_EVERY = 1.0  # seconds between "playing" events while a playback runs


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
        # `at` is time since the start; what is told is where in the animation that is.
        loops = 0
        if pb.loop and pb.duration > 0:
            loops, at = int(at // pb.duration), at % pb.duration
        else:
            at = min(at, pb.duration)
        where = f" at {at:.1f} of {pb.duration:.1f} s" if pb.kind == "animation" else ""
        if loops:
            where += f" after {loops} loop{'s' if loops > 1 else ''}"
        text = f"{pb.kind} {pb.name}: {state}{where}{f' ({why})' if why else ''}"
        last = self._last if state in ("finished", "stopped") else {}
        targets = tuple((m, p, lround(v)) for (m, p), v in sorted(last.items()))
        return MotionChanged(None, now, level, text, "motion", pb.name, pb.kind, state, at,
                             pb.duration, pb.loop, targets, loops)  # fmt: skip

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
            events.append(self._event(now, "looped", at))
        elif now - self._told >= PROGRESS_EVERY:
            self._told = now
            events.append(self._event(now, "playing", at))
        return targets, events


class MotionTracker:
    """A session listener: the latest MotionChanged, and the targets a playback left behind
    written back into the session's own copy (so a slider moves on from there)."""

    def __init__(self, targets: dict[MotorKey, float]) -> None:
        self.accepts = frozenset({MotionChanged})
        self.latest: MotionChanged | None = None
        self._targets = targets

    def on_event(self, event: object) -> None:
        if isinstance(event, MotionChanged):
            self.latest = event
            for module, pin, value in event.targets:
                if (module, pin) in self._targets:
                    self._targets[(module, pin)] = value
