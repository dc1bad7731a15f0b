"""Replay timing, kept apart from reading: where in the recording we are, at which speed."""

from __future__ import annotations

import time
from collections.abc import Callable

Clock = Callable[[], float]


class Timeline:
    """Maps a clock to a position (seconds into the recording) at `speed`, with pause.

    `speed` 1.0 is real time, N is N times faster, 0 means as fast as possible (then the
    position is simply that of the last row played). Not thread-safe: the replay holds
    its own lock around every call.
    """

    def __init__(self, speed: float = 1.0, clock: Clock = time.monotonic) -> None:
        if speed < 0:
            raise ValueError("speed must be 0 (as fast as possible) or positive")
        self._clock = clock
        self.speed = speed
        self.paused = False
        self._anchor_pos = 0.0
        self._anchor_clock = clock()

    def position(self) -> float:
        """Where playback is now, in seconds since the recording started."""
        if self.paused or self.speed == 0:
            return self._anchor_pos
        return self._anchor_pos + (self._clock() - self._anchor_clock) * self.speed

    def delay_until(self, pos: float) -> float | None:
        """Clock seconds until `pos` is due: 0.0 if due now, None while paused."""
        if self.paused:
            return None
        if self.speed == 0:
            return 0.0
        return max(0.0, (pos - self.position()) / self.speed)

    def played(self, pos: float) -> None:
        """A row at `pos` was played; as-fast-as-possible playback takes its position from it."""
        if self.speed == 0 and pos > self._anchor_pos:
            self._anchor_pos = pos

    def jump(self, pos: float) -> None:
        """Continue from `pos` (after a seek)."""
        self._anchor_pos = pos
        self._anchor_clock = self._clock()

    def pause(self) -> None:
        if not self.paused:
            self.jump(self.position())
            self.paused = True

    def resume(self) -> None:
        if self.paused:
            self.paused = False
            self._anchor_clock = self._clock()

    def set_speed(self, speed: float) -> None:
        """Change speed from here on; raises ValueError for a negative speed."""
        if speed < 0:
            raise ValueError("speed must be 0 (as fast as possible) or positive")
        self.jump(self.position())
        self.speed = speed
