"""What the console knows between refreshes (link states, ESTOP, alerts, problems, stale
flags), and what its screens read of the app (`Console`)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

from creature_tui.protocol import LinkState
from creature_tui.session.events import (
    ArmedChanged,
    EstopSent,
    Event,
    Level,
    LinkStateChanged,
    Notice,
    SafetyAlert,
    SessionError,
    StaleChanged,
)
from creature_tui.ui.estop import BACK_TEXT, COMING_BACK_TEXT, HALTED_TEXT

if TYPE_CHECKING:
    from creature_tui.config.model import Creature, Safety

READY = LinkState.READY.value
REFUSED_HINT = (
    "use a version-4 board, or remove the Dynamixels from the creature file "
    "(a version-3 board drives PWM servos only)"
)


@dataclass(slots=True)
class ViewState:
    """Folded from the bridge's control events; the widgets are drawn from it."""

    states: dict[str, str] = field(default_factory=dict)
    armed: bool = False
    estopped: bool = False
    estop_reason: str = ""
    halted: set[str] = field(default_factory=set)  # modules the ESTOP reached
    alert: SafetyAlert | None = None
    stale: dict[str, set[str]] = field(default_factory=dict)
    problems: dict[str, str] = field(default_factory=dict)  # module -> its last trouble
    refused: dict[str, str] = field(default_factory=dict)  # module -> why the board got nothing
    lost: dict[str, bool] = field(default_factory=dict)  # from the telemetry snapshots
    last_notice: str = ""
    errors: list[str] = field(default_factory=list)
    replay: bool = False  # a recording plays: nothing the operator does reaches a board

    @property
    def ready(self) -> dict[str, bool]:
        return {m: s == READY for m, s in self.states.items()}

    @property
    def board_back(self) -> bool:
        """Every module the ESTOP halted is READY again (after its power cycle)."""
        return all(self.states.get(m) == READY for m in self.halted)

    def word(self, module: str, lost: bool = False) -> str:
        """The module's state as the state line says it (`lost`: the board went silent)."""
        if module in self.refused:
            return "refused"
        state = self.states.get(module, "disconnected")
        return "lost" if lost and state != "disconnected" else state

    def apply(self, event: Event) -> None:
        if isinstance(event, LinkStateChanged):
            self.states[event.module] = event.state.value
            if event.state is LinkState.ESTOPPED:
                self.estopped = True
                self.halted.add(event.module)
            elif event.state is LinkState.READY:
                self.problems.pop(event.module, None)  # what went wrong before is over
                self.refused.pop(event.module, None)
            elif event.state is LinkState.DISCONNECTED:
                self.refused.pop(event.module, None)
        elif isinstance(event, ArmedChanged):
            self.armed = event.armed
        elif isinstance(event, EstopSent):
            self.estopped, self.estop_reason, self.armed = True, event.reason, False
            self.halted |= set(event.modules)
        elif isinstance(event, SafetyAlert):
            self.alert = None if event.severity == "clear" else event
        elif isinstance(event, StaleChanged):
            kinds = self.stale.setdefault(event.module, set())
            (kinds.add if event.stale else kinds.discard)(event.kind)
        elif isinstance(event, Notice):
            self._notice(event)
        elif isinstance(event, SessionError):
            self.errors = [*self.errors[-49:], event.text]  # the last 50 are plenty
            self.last_notice = event.text
            if event.module is not None:
                self.problems[event.module] = event.text

    def _notice(self, event: Notice) -> None:
        if event.kind == "refused" and event.module is not None:
            self.refused[event.module] = event.text
        elif event.level >= Level.WARNING:
            self.last_notice = event.text
            if event.module is not None and event.kind not in ("arm", "board-reset"):
                self.problems[event.module] = event.text

    def hint(self, module: str) -> str:
        """What the operator should do about this module now, or ""."""
        if module in self.refused:
            why = self.refused[module]
            return f"{why} — {REFUSED_HINT}" if "Dynamixel" in why else why
        return self.problems.get(module, "")

    def estop_advice(self) -> str:
        """What the ESTOP banner tells the operator to do now."""
        if self.board_back:
            return BACK_TEXT
        if any(self.states.get(m) == "ESTOP" for m in self.halted):
            return HALTED_TEXT
        return COMING_BACK_TEXT

    def connection_hint(self, modules: Iterable[str]) -> str:
        """The line under the module table: what to do now, if anything."""
        if self.estopped and not self.board_back:
            return HALTED_TEXT
        return "  ".join(h for h in (self.hint(m) for m in modules) if h)

    def rearmed(self) -> None:
        self.estopped, self.estop_reason = False, ""
        self.halted.clear()


class Console(Protocol):
    """What the screens read of the app (CreatureApp is one): the run's state and its ESTOP."""

    view: ViewState
    creature: Creature | None
    recorder: Any  # a RecordingControl (toggle(), active, path), or None
    watchdog: Any  # a safety.handle.SafetyHandle (tripped, reset()), or None
    safety: Safety
    demo: bool
    clock: Callable[[], float]
    log_level: dict[str, int]

    def tripped(self) -> str | None: ...

    def refresh_now(self) -> None: ...

    def action_estop(self) -> None: ...

    def action_screenshot(self, filename: str | None = None, path: str | None = None) -> None: ...

    async def action_quit(self) -> None: ...
