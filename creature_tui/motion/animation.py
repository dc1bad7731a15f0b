"""Keyframe animations and their curves, pure: value at any time, sampled onto 50 Hz frames."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

FRAME_PERIOD = 0.02  # the frame sender's period: animations are sampled on it
EASES = ("linear", "smooth")

Key = tuple[float, float]  # (t seconds, raw value)


def curve(keys: tuple[Key, ...], t: float, ease: str = "linear") -> float:
    """The value at `t` of a curve through `keys` (sorted by t, at least one).

    Before the first key it holds the first value, after the last the last. Between two
    keys it interpolates linearly, or with a cosine ease (`smooth`: zero speed at keys).
    """
    times = [k[0] for k in keys]
    i = bisect.bisect_right(times, t)
    if i == 0:
        return keys[0][1]
    if i == len(keys):
        return keys[-1][1]
    (t0, v0), (t1, v1) = keys[i - 1], keys[i]
    u = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
    if ease == "smooth":
        u = (1.0 - math.cos(math.pi * u)) / 2.0
    return v0 + (v1 - v0) * u


@dataclass(frozen=True, slots=True)
class Track:
    """One motor's keys in an animation: (t, raw value) pairs sorted by t."""

    motor: str  # the motor id
    keys: tuple[Key, ...]


@dataclass(frozen=True, slots=True)
class Animation:
    """A named set of tracks; its duration is its last key's time."""

    name: str
    tracks: tuple[Track, ...]
    ease: str = "linear"
    loop: bool = False
    source: str = ""

    @property
    def duration(self) -> float:
        return max((tr.keys[-1][0] for tr in self.tracks if tr.keys), default=0.0)

    def values_at(self, t: float) -> dict[str, float]:
        """Every track's value at `t` seconds (not wrapped: see `sample` for loops)."""
        return {tr.motor: curve(tr.keys, t, self.ease) for tr in self.tracks if tr.keys}


def sample(animation: Animation, period: float = FRAME_PERIOD) -> list[dict[str, float]]:
    """The animation on frames `period` apart, from t=0 to its duration inclusive."""
    count = math.floor(animation.duration / period + 1e-9) + 1
    frames = [animation.values_at(i * period) for i in range(count)]
    if count * period - period < animation.duration - 1e-9:
        frames.append(animation.values_at(animation.duration))  # the last key, exactly
    return frames
