"""Capture: the session's targets sampled while the operator moves them, kept as keyframes.

What the sliders, keys or a gamepad set goes through `Session.set_target`, so the session's
own copy of the targets (`Session.targets()`) is what to sample: playing the result drives
the same targets, and the frame sender smooths them as it did live. Each motor that moved
becomes a track, simplified to few keys within `tolerance` of its travel, in one pass.

Saving is `save_take`: it runs off the console's loop (an hour of samples is seconds of
work), keeps the file within what the loader reads (an hour, 1 MiB: the tolerance is
loosened until it fits, and the caller is told), and writes through a temporary file that
is renamed into place, so a full disk leaves no partial file beside the creature.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import json
import math
import os
import re
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from creature_tui.config.load import MAX_FILE_BYTES
from creature_tui.motion.animation import Animation, Key, Track
from creature_tui.motion.files import ANIMATION_SUFFIX, MAX_SECONDS

DEFAULT_TOLERANCE = 0.01  # of each motor's travel: 8 µs on an 800 µs jaw
Sample = tuple[float, dict[tuple[str, str], int]]  # (monotonic time, every motor's target)
_BARE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_YAML_WORDS = {"y", "n", "yes", "no", "true", "false", "on", "off", "null"}  # not bare keys


def simplify(keys: list[Key], tolerance: float) -> list[Key]:
    """Few of `keys` whose straight lines stay within `tolerance` of every key, in one pass."""
    return simplify_columns([k[0] for k in keys], [k[1] for k in keys], tolerance)


def simplify_columns(
    times: Sequence[float], values: Sequence[float], tolerance: float
) -> list[Key]:
    """`simplify` on keys given as their times and their values (no tuple a key to build).

    From each kept key, the slopes of a line that passes within `tolerance` of every key
    since narrow to a window; a key is kept where the next one's own slope leaves it.
    """
    n = len(times)
    if n <= 2:
        return list(zip(times, values, strict=True))
    out = [(times[0], values[0])]
    at, av, lo, hi = times[0], values[0], -math.inf, math.inf
    for i in range(1, n):
        t, v = times[i], values[i]
        span = t - at
        if span > 0:
            slope = (v - av) / span
            if lo <= slope <= hi:
                low, high = slope - tolerance / span, slope + tolerance / span
                lo = low if low > lo else lo
                hi = high if high < hi else hi
                continue
            at, av = times[i - 1], values[i - 1]  # the last key a line could reach
        else:
            at, av = t, v
        out.append((at, av))
        span = t - at
        lo, hi = (-math.inf, math.inf) if span <= 0 else (
            (v - tolerance - av) / span, (v + tolerance - av) / span)  # fmt: skip
    if out[-1] != (times[-1], values[-1]):
        out.append((times[-1], values[-1]))
    return out


class Capture:
    """Samples a session's targets while `active`; `take()` ends it and hands them over.

    `attach()` once per session: it samples on the session's dispatch thread, every frame.
    """

    def __init__(self, session: Any, tolerance: float = DEFAULT_TOLERANCE) -> None:
        self.session = session
        self.tolerance = tolerance
        self.active = False
        self._lock = threading.Lock()
        self._samples: list[Sample] = []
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

    def take(self, now: float) -> list[Sample]:
        """Stop sampling; the samples, the last one at `now`. Cheap: no simplifying here."""
        self._sample(now)
        with self._lock:
            self.active = False
            samples, self._samples = self._samples, []
        return samples

    def stop(self, now: float, name: str) -> Animation | None:
        """The captured motion (None if nothing moved), one simplified track per motor."""
        return to_animation(self.session.creature, self.take(now), name, self.tolerance)


def to_animation(
    creature: Any, samples: list[Sample], name: str, tolerance: float
) -> Animation | None:
    """Samples of targets as an animation: motors that never moved are left out."""
    return _simplified(name, _moves(creature, samples), tolerance)


# (motor, its key times from the take's start, its values) for each motor that moved
Moves = list[tuple[Any, list[float], list[float]]]


def _moves(creature: Any, samples: list[Sample]) -> Moves:
    """Each moving motor's keys as two columns of floats: a float is no object the
    collector tracks, a tuple a key is (an hour of nine motors: 1.6 million of them)."""
    if len(samples) < 2:
        return []
    t0 = samples[0][0]
    out = []
    for motor in creature.motors:
        mk = motor.key
        try:  # the session's targets name every motor
            times, values = [t - t0 for t, _ in samples], [float(v[mk]) for _, v in samples]
        except KeyError:  # a sample taken by hand without this one
            times = [t - t0 for t, v in samples if mk in v]
            values = [float(v[mk]) for _, v in samples if mk in v]
        if values and min(values) != max(values):
            out.append((motor, times, values))
    return out


def _simplified(name: str, moves: Moves, tolerance: float) -> Animation | None:
    tracks = tuple(Track(m.id, tuple(simplify_columns(ts, vs, tolerance * (m.max - m.min))))
                   for m, ts, vs in moves)  # fmt: skip
    return Animation(name, tracks) if tracks else None


@dataclass(frozen=True, slots=True)
class Saved:
    """What `save_take` wrote: the file, the animation as saved, and what it gave up to fit."""

    path: Path
    animation: Animation
    tolerance: float  # of each motor's travel, as simplified
    cut: float  # seconds left off the end to keep within MAX_SECONDS (0: none)

    def describe(self) -> str:
        """What to tell the operator beyond the path: a looser fit, a shorter take."""
        said = []
        if self.cut > 0:
            said.append(f"the first {MAX_SECONDS / 60:g} min kept, the most a file holds")
        if self.tolerance > DEFAULT_TOLERANCE * 1.001:
            said.append(f"simplified to {self.tolerance:.0%} of travel to fit in 1 MiB")
        return "; ".join(said)


def save_take(
    samples: list[Sample], creature: Any, name: str, tolerance: float = DEFAULT_TOLERANCE,
    folder: Path | None = None,
) -> Saved | None:  # fmt: skip
    """Simplify `samples`, fit them within what the loader reads and write them beside the
    creature; None if nothing moved. Seconds of work for an hour: call it off the UI's loop.

    Raises OSError when the file cannot be written (nothing is left behind then).
    """
    start = samples[0][0] if samples else 0.0
    kept = [s for s in samples if s[0] - start <= MAX_SECONDS]
    cut = samples[-1][0] - kept[-1][0] if samples else 0.0
    moves = _moves(creature, kept)
    while True:
        animation = _simplified(name, moves, tolerance)
        if animation is None:
            return None
        text = render(animation, tolerance)
        size = len(text.encode("utf-8"))
        if size <= MAX_FILE_BYTES or tolerance >= 1.0:
            break
        # A smooth move needs keys as 1 / sqrt(tolerance): aim at the limit in one more pass.
        tolerance = min(1.0, tolerance * max(1.5, (1.1 * size / MAX_FILE_BYTES) ** 2))
    path = capture_path(creature, folder)
    write_whole(path, text)
    return Saved(path, animation, tolerance, cut)


def save_animation(animation: Animation, creature: Any, folder: Path | None = None) -> Path:
    """Write `animation` as a keyframe file beside the creature file (named after it, so
    the creature finds it); returns its path. Raises OSError when it cannot be written."""
    path = capture_path(creature, folder)
    write_whole(path, render(animation, DEFAULT_TOLERANCE))
    return path


def capture_path(creature: Any, folder: Path | None = None) -> Path:
    """A new capture's file: beside the creature, named after it and the time."""
    base = Path(creature.source).parent if creature.source else Path()
    stem = Path(creature.source).name.rsplit(".", 1)[0] if creature.source else "creature"
    stamp = dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return (folder or base) / f"{stem}.capture-{stamp}{ANIMATION_SUFFIX}"


def render(animation: Animation, tolerance: float) -> str:
    """The animation as our keyframe YAML, one flow mapping a line (written here, not by
    PyYAML's emitter: an hour's keys are a second of its time, and the size must be known)."""
    frames: dict[float, dict[str, int]] = {}
    for tr in animation.tracks:
        for t, v in tr.keys:  # to the millisecond: keys closer than that are one keyframe
            frames.setdefault(round(t, 3), {})[_name(tr.motor)] = round(v)
    lines = [
        f"# Captured by creature-tui: keyframes within {tolerance:.0%} of each motor's travel.",
        f"name: {json.dumps(animation.name)}",
        "loop: false",
        "keyframes:",
    ]
    for t in sorted(frames):
        values = "".join(f", {m}: {v}" for m, v in frames[t].items())
        lines.append(f"  - {{t: {t!r}{values}}}")
    return "\n".join(lines) + "\n"


def _name(motor: str) -> str:
    bare = _BARE.fullmatch(motor) and motor.lower() not in _YAML_WORDS
    return motor if bare else json.dumps(motor)


def write_whole(path: Path, text: str) -> None:
    """Write `text` to `path` whole or not at all: a hidden temporary file beside it (that
    no animation glob matches), synced, then renamed over. Raises OSError."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with tmp.open("x", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
