"""Capture: the session's targets sampled while the operator moves them, kept as keyframes.

What the sliders, keys or a gamepad set goes through `Session.set_target`, so the session's
own copy of the targets is what to sample: playing the result drives the same targets, and
the frame sender smooths them as it did live. Each motor that moved becomes a track,
simplified (Ramer-Douglas-Peucker) to the fewest keys within `tolerance` of its travel.
"""

from __future__ import annotations

import datetime as dt
import threading
from pathlib import Path
from typing import Any

import yaml

from creature_tui.motion.animation import Animation, Key, Track

DEFAULT_TOLERANCE = 0.01  # of each motor's travel: 8 µs on an 800 µs jaw


def simplify(keys: list[Key], tolerance: float) -> list[Key]:
    """The fewest of `keys` whose straight lines stay within `tolerance` of every key."""
    if len(keys) <= 2:
        return list(keys)
    keep = [False] * len(keys)
    keep[0] = keep[-1] = True
    stack = [(0, len(keys) - 1)]
    while stack:
        lo, hi = stack.pop()
        (t0, v0), (t1, v1) = keys[lo], keys[hi]
        worst, at = -1.0, -1
        for i in range(lo + 1, hi):
            t, v = keys[i]
            line = v0 + (v1 - v0) * ((t - t0) / (t1 - t0) if t1 > t0 else 0.0)
            if abs(v - line) > worst:
                worst, at = abs(v - line), i
        if worst > tolerance:
            keep[at] = True
            stack += [(lo, at), (at, hi)]
    return [k for k, kept in zip(keys, keep, strict=True) if kept]


class Capture:
    """Samples a session's targets while `active`; `stop()` gives the animation.

    `attach()` once per session: it samples on the session's dispatch thread, every frame.
    """

    def __init__(self, session: Any, tolerance: float = DEFAULT_TOLERANCE) -> None:
        self.session = session
        self.tolerance = tolerance
        self.active = False
        self._lock = threading.Lock()
        self._samples: list[tuple[float, dict[tuple[str, str], int]]] = []
        self._attached = False

    def attach(self) -> None:
        if not self._attached:
            self._attached = True
            self.session.every(0.02, self._sample)

    def start(self, now: float) -> None:
        self.attach()
        with self._lock:
            self._samples = [(now, self.session.targets())]
            self.active = True

    def _sample(self, now: float) -> None:
        if self.active:
            with self._lock:
                self._samples.append((now, self.session.targets()))

    def record(self, now: float, targets: dict[tuple[str, str], int]) -> None:
        """One sample by hand (tests, or a caller that samples itself)."""
        with self._lock:
            self._samples.append((now, dict(targets)))

    def stop(self, now: float, name: str) -> Animation | None:
        """The captured motion (None if nothing moved), one simplified track per motor."""
        self._sample(now)
        with self._lock:
            self.active = False
            samples, self._samples = self._samples, []
        return to_animation(self.session.creature, samples, name, self.tolerance)


def to_animation(
    creature: Any, samples: list[tuple[float, dict[tuple[str, str], int]]], name: str,
    tolerance: float,
) -> Animation | None:  # fmt: skip
    """Samples of targets as an animation: motors that never moved are left out."""
    if len(samples) < 2:
        return None
    t0 = samples[0][0]
    tracks = []
    for motor in creature.motors:
        keys = [(t - t0, float(v[motor.key])) for t, v in samples if motor.key in v]
        if keys and any(k[1] != keys[0][1] for k in keys):
            tol = tolerance * (motor.max - motor.min)
            tracks.append(Track(motor.id, tuple(simplify(keys, tol))))
    return Animation(name, tuple(tracks)) if tracks else None


def save_animation(animation: Animation, creature: Any, folder: Path | None = None) -> Path:
    """Write `animation` as a keyframe file beside the creature file (named after it, so
    the creature finds it); returns its path. Raises OSError when it cannot be written."""
    base = Path(creature.source).parent if creature.source else Path()
    stem = Path(creature.source).name.rsplit(".", 1)[0] if creature.source else "creature"
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    path = (folder or base) / f"{stem}.capture-{stamp}.anim.yaml"
    frames: dict[float, dict[str, Any]] = {}
    for tr in animation.tracks:
        for t, v in tr.keys:  # to the millisecond: keys closer than that are one keyframe
            frames.setdefault(round(t, 3), {"t": round(t, 3)})[tr.motor] = round(v)
    keyframes = [frames[t] for t in sorted(frames)]
    body = {"name": animation.name, "loop": False, "keyframes": keyframes}
    head = "# Captured by creature-tui: keyframes within the capture tolerance.\n"
    path.write_text(head + yaml.safe_dump(body, sort_keys=False, default_flow_style=None))
    return path
