"""The session's intent methods for a replay: accepted and ignored, since a replay sends nothing."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from creature_tui.motion.animation import Animation

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.record.commanded import Commanded


class InertIntents:
    """Same names and signatures as Session's intents; none opens a port or sends a byte.

    `target()` answers from what the recording commanded (`commanded`, kept by the replay).
    """

    commanded: Commanded
    creature: Creature | None

    def estop(self, reason: str = "operator") -> None:
        """Nothing to stop: a replay drives no motor."""

    def set_target(self, module: str, wire_pin: str, value: float) -> int:
        return round(value)

    def set_fraction(self, module: str, wire_pin: str, fraction: float) -> int:
        return 0

    def go_default(self, module: str, wire_pin: str) -> int:
        return 0

    def target(self, module: str, wire_pin: str) -> int:
        """The position the recording last commanded this pin, as far as playback has reached
        (a slider shows it); before its first POS, the motor's default, else 0."""
        value = self.commanded.get(module, wire_pin)
        if value is not None:
            return value
        motors = self.creature.motors if self.creature is not None else ()
        return next((m.default_value for m in motors if m.key == (module, wire_pin)), 0)

    def targets(self) -> dict[tuple[str, str], int]:
        """Every motor's `target()`, by (module, wire pin)."""
        motors = self.creature.motors if self.creature is not None else ()
        return {m.key: self.target(*m.key) for m in motors}

    def arm(self, reason: str = "operator") -> str | None:
        """Arming state in a replay follows the recording, never the user."""
        return None

    def disarm(self, reason: str = "operator") -> None:
        """See arm()."""

    def rearm(self, module: str | None = None) -> str | None:
        """A replay has no board to wait for."""
        return None

    def halted(self) -> list[str]:
        """A replay halts no board."""
        return []

    def power_cycle_simulated(self, module: str | None = None) -> None:
        """A replay has no board to power-cycle."""

    motion = None  # a replay plays no pose or animation of its own

    @property
    def animations(self) -> dict[str, Animation]:
        return {}

    @property
    def animation_problems(self) -> list[str]:
        return []

    def go_pose(self, name: str) -> None:
        """A replay moves no motor."""

    def play(self, animation: Animation | str, loop: bool | None = None) -> None:
        """A replay moves no motor."""

    def stop_motion(self) -> None:
        """Nothing plays."""

    def connect(self, module: str | None = None) -> None:
        """A replay never opens a port."""

    def disconnect(self, module: str | None = None) -> None:
        """A replay never opens a port."""

    def set_port(self, module: str, url: str) -> None:
        """A replay never opens a port."""

    def flush(self, module: str | None = None) -> None:
        """A replay sends no bell."""
