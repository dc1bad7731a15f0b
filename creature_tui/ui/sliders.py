"""The motor panel: one slider per motor of the creature, locked unless its module is READY."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from textual.app import ComposeResult
from textual.containers import VerticalScroll
from textual.widgets import Static

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.ui.slider import MotorSlider, MotorSpec

if TYPE_CHECKING:
    from creature_tui.config.model import Creature

NO_CREATURE = (
    "No creature file: telemetry and logs work, but the motors need one.\n"
    "Start with --config CREATURE.yaml (see --demo for a worked example)."
)


def motor_specs(creature: Creature | None) -> list[MotorSpec]:
    """A slider spec per motor, in file order."""
    if creature is None:
        return []
    specs = []
    for m in creature.motors:
        where = f"{m.module}/{m.wire_pin}"
        specs.append(
            MotorSpec(m.module, m.wire_pin, m.name, where, m.unit, m.min, m.max,
                      m.default_value, m.inverted)
        )  # fmt: skip
    return specs


class SlidersPanel(VerticalScroll):
    """Sliders for every motor; `update_locks` enables them per module state."""

    DEFAULT_CSS = """
    SlidersPanel { border: round $primary; border-title-color: $primary; }
    SlidersPanel > .motors-note { color: $text-muted; padding: 0 1; }
    """

    def __init__(self, specs: Iterable[MotorSpec], **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.specs = list(specs)
        self.border_title = "Motors"

    def compose(self) -> ComposeResult:
        if not self.specs:
            yield Static(NO_CREATURE, classes="motors-note", id="no-creature")
            return
        lock = Static("", classes="motors-note", id="motors-lock")
        lock.display = False
        yield lock
        for spec in self.specs:
            yield MotorSlider(spec, disabled=True, id=_slider_id(spec))

    def slider(self, module: str, wire_pin: str) -> MotorSlider:
        return self.query_one(f"#{_slider_id_for(module, wire_pin)}", MotorSlider)

    def sliders(self) -> list[MotorSlider]:
        return list(self.query(MotorSlider))

    def show_sensed(self, snap: ModuleTelemetry) -> None:
        """The board's sensed positions next to the targets (MSENSE M<pin>, DSENSE D<id>)."""
        sensed: dict[str, float] = {}
        if snap.motors is not None:
            sensed |= {name[1:]: r[0] for name, r in snap.motors.motors.items()}
        if snap.dynamixels is not None:
            sensed |= {n: float(r.position) for n, r in snap.dynamixels.servos.items()
                       if r.position is not None and r.is_online}  # fmt: skip
        for s in self.sliders():
            if s.spec.module == snap.module and s.spec.wire_pin in sensed:
                s.sensed = sensed[s.spec.wire_pin]

    def update_locks(self, ready: dict[str, bool], estopped: bool, replay: bool = False) -> None:
        """Enable the sliders of READY modules; lock them all after ESTOP and in a replay."""
        if not self.specs:
            return
        for s in self.sliders():
            s.disabled = replay or estopped or not ready.get(s.spec.module, False)
        if replay:
            note = "Replay: the motors are as recorded."
        elif estopped:
            note = "Locked: ESTOP. Re-arm (r) to reconnect."
        elif not any(ready.values()):
            note = "Locked until a module is READY."
        else:
            note = ""
        lock = self.query_one("#motors-lock", Static)
        if str(lock.content) != note:  # only on a change: each update reflows the panel
            lock.update(note)
            lock.display = bool(note)


def _slider_id(spec: MotorSpec) -> str:
    return _slider_id_for(spec.module, spec.wire_pin)


def _slider_id_for(module: str, wire_pin: str) -> str:
    return f"slider-{module}-{wire_pin}"
