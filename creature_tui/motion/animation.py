"""Keyframe animations and their curves, pure: value at any time, sampled onto 50 Hz frames."""

from __future__ import annotations

import bisect
import math
from array import array
from collections.abc import Sequence
from dataclasses import dataclass, field

FRAME_PERIOD = 0.02  # the frame sender's period: animations are sampled on it
EASES = ("linear", "smooth")

Key = tuple[float, float]  # (t seconds, raw value)


@dataclass(frozen=True, slots=True)
class Curve:
    """A track's keys as flat arrays, made once when the file loads, so that a frame costs
    one bisection (O(log n)) and sending a playback to the engine copies a few bytes a key.

    Values are raw motor units, whole numbers far below 2**24, so a float32 holds each
    exactly (4 bytes, not a tuple's ~100). Keys evenly spaced in time (a creature server's
    frames) keep no times at all: key i is at `start + i * step`, found by a division.
    """

    values: array[float]  # at least one
    times: array[float] | None = None  # sorted; None: evenly spaced
    start: float = 0.0
    step: float = 0.0

    @classmethod
    def of(cls, keys: Sequence[Key]) -> Curve:
        """The curve through `keys` (sorted by t, at least one)."""
        values = array("f", [k[1] for k in keys])
        n = len(keys)
        if n < 2:
            return cls(values, None, keys[0][0] if keys else 0.0, 0.0)
        start, step = keys[0][0], (keys[-1][0] - keys[0][0]) / (n - 1)
        if step > 0 and all(abs(k[0] - (start + i * step)) <= 1e-9 for i, k in enumerate(keys)):
            return cls(values, None, start, step)
        return cls(values, array("d", [k[0] for k in keys]))

    def __len__(self) -> int:
        return len(self.values)

    def time(self, i: int) -> float:
        """Key i's time (negative i from the end)."""
        if self.times is not None:
            return self.times[i]
        return self.start + (i % len(self.values)) * self.step

    def at(self, t: float, ease: str = "linear") -> float:
        """The value at `t`: the first value before the first key, the last after the last,
        between two keys linear or with a cosine ease (`smooth`: zero speed at keys)."""
        values, n = self.values, len(self.values)
        if self.times is not None:
            i = bisect.bisect_right(self.times, t)
        elif self.step > 0:
            i = max(0, min(n, math.floor((t - self.start) / self.step) + 1))
        else:
            i = 0 if t < self.start else n
        if i == 0:
            return values[0]
        if i == n:
            return values[-1]
        return between(self.time(i - 1), values[i - 1], self.time(i), values[i], t, ease)


def between(t0: float, v0: float, t1: float, v1: float, t: float, ease: str) -> float:
    """The value at `t` on the way from key (t0, v0) to key (t1, v1)."""
    u = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
    if ease == "smooth":
        u = (1.0 - math.cos(math.pi * u)) / 2.0
    return v0 + (v1 - v0) * u


def curve(keys: Sequence[Key], t: float, ease: str = "linear") -> float:
    """The value at `t` of a curve through `keys` (sorted by t, at least one), once: O(n).

    For a one-off value; anything sampled again (a frame) keeps a `Curve` (a Track has one).
    """
    return Curve.of(keys).at(t, ease)


@dataclass(frozen=True, slots=True)
class Track:
    """One motor's keys in an animation: (t, raw value) pairs sorted by t, and their
    `curve`, made here once, for sampling."""

    motor: str  # the motor id
    keys: tuple[Key, ...]
    curve: Curve = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "curve", Curve.of(self.keys))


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
        return {tr.motor: tr.curve.at(t, self.ease) for tr in self.tracks if tr.keys}


def sample(animation: Animation, period: float = FRAME_PERIOD) -> list[dict[str, float]]:
    """The animation on frames `period` apart, from t=0 to its duration inclusive."""
    count = math.floor(animation.duration / period + 1e-9) + 1
    frames = [animation.values_at(i * period) for i in range(count)]
    if count * period - period < animation.duration - 1e-9:
        frames.append(animation.values_at(animation.duration))  # the last key, exactly
    return frames
