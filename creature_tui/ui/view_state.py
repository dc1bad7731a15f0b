"""What the console knows between refreshes: link states, ESTOP, alerts, stale flags."""

from __future__ import annotations

from dataclasses import dataclass, field

from creature_tui.protocol import LinkState
from creature_tui.session.events import (
    ArmedChanged,
    EstopSent,
    Event,
    LinkStateChanged,
    Notice,
    SafetyAlert,
    SessionError,
    StaleChanged,
)


@dataclass(slots=True)
class ViewState:
    """Folded from the bridge's control events; the widgets are drawn from it."""

    states: dict[str, str] = field(default_factory=dict)
    armed: bool = False
    estopped: bool = False
    estop_reason: str = ""
    alert: SafetyAlert | None = None
    stale: dict[str, set[str]] = field(default_factory=dict)
    last_notice: str = ""
    errors: list[str] = field(default_factory=list)
    replay: bool = False  # a recording plays: nothing the operator does reaches a board

    @property
    def ready(self) -> dict[str, bool]:
        return {m: s == LinkState.READY.value for m, s in self.states.items()}

    def apply(self, event: Event) -> None:
        if isinstance(event, LinkStateChanged):
            self.states[event.module] = event.state.value
            if event.state is LinkState.ESTOPPED:
                self.estopped = True
        elif isinstance(event, ArmedChanged):
            self.armed = event.armed
        elif isinstance(event, EstopSent):
            self.estopped, self.estop_reason, self.armed = True, event.reason, False
        elif isinstance(event, SafetyAlert):
            self.alert = None if event.severity == "clear" else event
        elif isinstance(event, StaleChanged):
            kinds = self.stale.setdefault(event.module, set())
            (kinds.add if event.stale else kinds.discard)(event.kind)
        elif isinstance(event, Notice) and event.level >= 3:
            self.last_notice = event.text
        elif isinstance(event, SessionError):
            self.errors = [*self.errors[-49:], event.text]  # the last 50 are plenty
            self.last_notice = event.text

    def rearmed(self) -> None:
        self.estopped, self.estop_reason = False, ""
