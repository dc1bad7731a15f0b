"""Stale data: each periodic message type against its expected period, per module."""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field

from creature_tui.protocol import BoardSensors, DynamixelSensors, LinkState, Pong, Stats, limits
from creature_tui.session.events import (
    Event,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    StaleChanged,
)

DEFAULT_PERIODS: Mapping[str, float] = {
    "BSENSE": limits.BSENSE_PERIOD_S,
    "DSENSE": limits.DSENSE_PERIOD_S,
    "STATS": limits.STATS_PERIOD_S,
}
OVERDUE_PERIODS = 3.0  # a type is stale once more than this many periods overdue
PONG = "PONG"  # judged by the link's own lost detection (ModuleLost), not by a period here
_KINDS: dict[type, str] = {
    BoardSensors: "BSENSE",
    DynamixelSensors: "DSENSE",
    Stats: "STATS",
    Pong: PONG,
}


@dataclass(slots=True)
class _Module:
    judged: bool = False  # only a READY module's silence means something
    since: float = 0.0  # READY time: the age of a type not seen since
    dynamixel: bool = False  # DSENSE expected (the creature has Dynamixels here, or we saw one)
    last: dict[str, float] = field(default_factory=dict)
    stale: set[str] = field(default_factory=set)


class StaleTracker:
    """A listener that says when a periodic message type goes overdue and when it returns.

    Judging starts when a module becomes READY (ages count from then) and ends when it
    leaves READY: then every stale flag is lowered (StaleChanged(stale=False)), since the
    link state now says more than the data's age. DSENSE is expected only from modules in
    `dynamixel_modules` or once one arrived since READY. PONG is stale while the link reports
    the module lost (no answer to PING for `lost_after`, three ping periods by default).
    """

    accepts: frozenset[type] = frozenset({MessageReceived, LinkStateChanged, ModuleLost})
    MESSAGES: frozenset[type] = frozenset(_KINDS)  # the messages it reads

    def __init__(
        self,
        emit: Callable[[Event], None],
        periods: Mapping[str, float] | None = None,
        dynamixel_modules: Collection[str] = (),
        overdue_periods: float = OVERDUE_PERIODS,
    ) -> None:
        self._emit = emit
        self.periods = dict(DEFAULT_PERIODS if periods is None else periods)
        self.overdue_periods = overdue_periods
        self._dynamixel = frozenset(dynamixel_modules)
        self._modules: dict[str, _Module] = {}

    def _mod(self, module: str) -> _Module:
        m = self._modules.get(module)
        if m is None:
            m = self._modules[module] = _Module(dynamixel=module in self._dynamixel)
        return m

    def on_event(self, event: Event) -> None:
        if isinstance(event, MessageReceived):
            kind = _KINDS.get(type(event.message))
            if kind is not None:
                self._arrived(event.module, kind, event.t)
        elif isinstance(event, LinkStateChanged):
            self._link(event.module, event.state, event.t)
        elif isinstance(event, ModuleLost):
            m = self._mod(event.module)
            if event.lost and m.judged and PONG not in m.stale:
                m.stale.add(PONG)
                self._emit(StaleChanged(event.module, event.t, PONG, True, event.silent_for))
            elif not event.lost and PONG in m.stale:
                m.stale.discard(PONG)
                age = event.t - m.last.get(PONG, m.since)
                self._emit(StaleChanged(event.module, event.t, PONG, False, age))

    def _arrived(self, module: str, kind: str, t: float) -> None:
        m = self._mod(module)
        previous = m.last.get(kind, m.since)
        m.last[kind] = t
        if kind == "DSENSE":
            m.dynamixel = True
        if kind in m.stale and kind != PONG:  # PONG returns with ModuleLost(lost=False)
            m.stale.discard(kind)
            self._emit(StaleChanged(module, t, kind, False, t - previous))

    def _link(self, module: str, state: LinkState, t: float) -> None:
        m = self._mod(module)
        if state is LinkState.READY and not m.judged:
            m.judged, m.since = True, t
            m.last.clear()
            m.dynamixel = module in self._dynamixel
        elif state is not LinkState.READY and m.judged:
            m.judged = False
            for kind in sorted(m.stale):
                age = t - m.last.get(kind, m.since)
                self._emit(StaleChanged(module, t, kind, False, age))
            m.stale.clear()

    def _expected(self, m: _Module) -> list[str]:
        return [k for k in self.periods if k != "DSENSE" or m.dynamixel]

    def check(self, now: float) -> None:
        """Mark every type overdue by more than `overdue_periods` periods at `now` stale."""
        for module, m in sorted(self._modules.items()):
            if not m.judged:
                continue
            for kind in self._expected(m):
                age = now - m.last.get(kind, m.since)
                if kind not in m.stale and age > self.overdue_periods * self.periods[kind]:
                    m.stale.add(kind)
                    self._emit(StaleChanged(module, now, kind, True, age))

    def ages(self, module: str, now: float) -> dict[str, float]:
        """Seconds since each judged type last arrived (since READY if it never did)."""
        m = self._modules.get(module)
        if m is None or not m.judged:
            return {}
        kinds = [*self._expected(m), PONG]
        return {k: now - m.last.get(k, m.since) for k in kinds}

    def stale(self, module: str, now: float) -> dict[str, float]:
        """The module's stale types and their ages; empty when everything is fresh."""
        m = self._modules.get(module)
        if m is None or not m.judged:
            return {}
        ages = self.ages(module, now)
        return {k: ages[k] for k in sorted(m.stale)}
