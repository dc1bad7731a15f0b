"""What the console and headless mode drive: a live Session or a ReplaySession, typed alike."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from creature_tui.session.events import Listener
from creature_tui.session.plan import ModulePlan, MotorPlan
from creature_tui.session.telemetry import TelemetryStore

if TYPE_CHECKING:
    from creature_tui.config.model import Creature


class SessionLike(Protocol):
    """The session seen by its drivers. A replay implements every intent as a no-op: it
    drives no motor and opens no port."""

    telemetry: TelemetryStore
    plans: list[ModulePlan]
    motors: dict[tuple[str, str], MotorPlan]
    creature: Creature | None
    armed: bool
    running: bool

    @property
    def modules(self) -> list[str]: ...

    def subscribe(self, listener: Listener) -> None: ...

    def every(self, period: float, callback: Callable[[float], None]) -> None: ...

    def start(self, wait_open: bool = True) -> None: ...

    def stop(self) -> None: ...

    def estop(self, reason: str = "operator") -> None: ...

    def set_target(self, module: str, wire_pin: str, value: float) -> int: ...

    def set_fraction(self, module: str, wire_pin: str, fraction: float) -> int: ...

    def go_default(self, module: str, wire_pin: str) -> int: ...

    def target(self, module: str, wire_pin: str) -> int: ...

    def arm(self, reason: str = "operator") -> str | None: ...

    def disarm(self, reason: str = "operator") -> None: ...

    def halted(self) -> list[str]: ...

    def rearm(self, module: str | None = None) -> str | None: ...

    def connect(self, module: str | None = None) -> None: ...

    def disconnect(self, module: str | None = None) -> None: ...

    def flush(self, module: str | None = None) -> None: ...

    def power_cycle_simulated(self, module: str | None = None) -> None: ...


@runtime_checkable
class ReplayControls(Protocol):
    """What a replay adds: where it is, how fast it goes, and moving about in it."""

    replay: bool
    finished: bool

    @property
    def position(self) -> float: ...

    @property
    def duration(self) -> float: ...

    @property
    def speed(self) -> float: ...

    @property
    def paused(self) -> bool: ...

    def toggle_pause(self) -> None: ...

    def set_speed(self, speed: float) -> None: ...

    def seek(self, position: float) -> None: ...


def is_replay(session: Any) -> bool:
    """Whether `session` is a replay (it has the replay controls)."""
    return isinstance(session, ReplayControls)
