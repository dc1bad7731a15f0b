"""Captures to save: every motor of a creature sweeping, as the session's targets give them
(plain Python, no Textual: a subprocess imports it too)."""

from __future__ import annotations

import math
import random
from typing import Any

Sample = tuple[float, dict[tuple[str, str], int]]


def take(creature: Any, seconds: float, every: float = 0.02, noise: float = 0.0) -> list[Sample]:
    """Every motor sweeping at its own pace for `seconds`, sampled `every` seconds, with
    `noise` (of travel) on each sample: what a busy operator gives."""
    rnd = random.Random(7)
    samples = []
    for i in range(int(seconds / every) + 1):
        t = i * every
        targets = {}
        for j, m in enumerate(creature.motors):
            f = 0.5 + 0.4 * math.sin(t * (1 + j) / 3) + rnd.uniform(-noise, noise)
            targets[m.key] = round(m.min + (m.max - m.min) * min(1.0, max(0.0, f)))
        samples.append((1000.0 + t, targets))
    return samples
