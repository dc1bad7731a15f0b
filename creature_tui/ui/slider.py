"""A focusable, keyboard- and mouse-driven slider for one motor (no third-party slider)."""

from __future__ import annotations

from dataclasses import dataclass

from rich.text import Text
from textual import events
from textual.binding import Binding
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget

FINE = 0.01  # arrows move 1 % of the range
COARSE = 0.10  # page up/down move 10 %


@dataclass(frozen=True, slots=True)
class MotorSpec:
    """What a slider shows about its motor: identity, range and which end is "0 %"."""

    module: str
    wire_pin: str
    name: str
    where: str  # "A/0" or "A/D1": module and pin or Dynamixel id
    unit: str
    min: int
    max: int
    default: int
    inverted: bool = False

    @property
    def key(self) -> tuple[str, str]:
        return (self.module, self.wire_pin)

    def fraction(self, value: int) -> float:
        """Where `value` sits, 0..1, with "0 %" at the max end when inverted."""
        span = self.max - self.min
        f = 0.0 if span <= 0 else min(1.0, max(0.0, (value - self.min) / span))
        return 1.0 - f if self.inverted else f

    def value_at(self, fraction: float) -> int:
        f = min(1.0, max(0.0, fraction))
        f = 1.0 - f if self.inverted else f
        return round(self.min + f * (self.max - self.min))


class MotorSlider(Widget, can_focus=True):
    """One motor's target. Left is 0 %, right is 100 % (the max end unless inverted).

    Posts `MotorSlider.Changed` when the operator moves it; `set_value` (from the
    session's targets) moves it without posting.
    """

    DEFAULT_CSS = """
    MotorSlider { height: 2; width: 1fr; padding: 0 1; }
    MotorSlider:focus { background: $boost; }
    MotorSlider:disabled { color: $text-disabled; }
    """
    BINDINGS = [
        Binding("left,down", "step(-1)", "-1 %", show=False),
        Binding("right,up", "step(1)", "+1 %", show=False),
        Binding("pagedown", "step(-10)", "-10 %", show=False),
        Binding("pageup", "step(10)", "+10 %", show=False),
        Binding("home", "to_end(0)", "0 %", show=False),
        Binding("end", "to_end(1)", "100 %", show=False),
        Binding("d", "to_default", "Default", show=False),
    ]

    value: reactive[int] = reactive(0, init=False)
    sensed: reactive[float | None] = reactive(None, init=False)

    class Changed(Message):
        """The operator moved a slider to `value` (in the motor's own units)."""

        def __init__(self, slider: MotorSlider, value: int) -> None:
            super().__init__()
            self.slider = slider
            self.value = value

        @property
        def key(self) -> tuple[str, str]:
            return self.slider.spec.key

    def __init__(self, spec: MotorSpec, value: int | None = None, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.spec = spec
        self.set_reactive(
            MotorSlider.value, self.validate_value(spec.default if value is None else value)
        )
        self._dragging = False

    def validate_value(self, value: float) -> int:
        return max(self.spec.min, min(self.spec.max, round(value)))

    def set_value(self, value: int) -> None:
        """Show a target set elsewhere, without posting Changed."""
        self.value = value

    def _move_to(self, value: int) -> None:
        if self.disabled:
            return
        old = self.value
        self.value = value
        if self.value != old:
            self.post_message(self.Changed(self, self.value))

    def _move_fraction(self, fraction: float) -> None:
        self._move_to(self.spec.value_at(fraction))

    # ------------------------------------------------------------------ keys
    def action_step(self, percent: int) -> None:
        # Step in fraction space so right is always "more %", whatever the motor's sense.
        span = self.spec.max - self.spec.min
        step = max(1, round(abs(percent) / 100 * span))
        sign = 1 if percent > 0 else -1
        if self.spec.inverted:
            sign = -sign
        self._move_to(self.value + sign * step)

    def action_to_end(self, end: int) -> None:
        self._move_fraction(float(end))

    def action_to_default(self) -> None:
        self._move_to(self.spec.default)

    # ------------------------------------------------------------------ mouse
    def _fraction_at(self, x: int) -> float:
        width = max(1, self.content_size.width - 1)
        return min(1.0, max(0.0, x / width))

    def on_mouse_down(self, event: events.MouseDown) -> None:
        if self.disabled:
            return
        self.focus()
        self.capture_mouse()
        self._dragging = True
        self._move_fraction(self._fraction_at(event.x - self.gutter.left))
        event.stop()

    def on_mouse_move(self, event: events.MouseMove) -> None:
        if self._dragging:
            self._move_fraction(self._fraction_at(event.x - self.gutter.left))
            event.stop()

    def on_mouse_up(self, event: events.MouseUp) -> None:
        if self._dragging:
            self._dragging = False
            self.release_mouse()
            event.stop()

    def on_mouse_scroll_up(self, event: events.MouseScrollUp) -> None:
        self.action_step(1)
        event.stop()
        event.prevent_default()  # the wheel moves the slider, not the panel under it

    def on_mouse_scroll_down(self, event: events.MouseScrollDown) -> None:
        self.action_step(-1)
        event.stop()
        event.prevent_default()

    # ------------------------------------------------------------------ drawing
    def render(self) -> Text:
        spec, width = self.spec, max(10, self.content_size.width)
        pct = self.spec.fraction(self.value) * 100
        head = Text.assemble(
            (spec.name, "bold"), f" {spec.where} ",
            (f"{self.value} {spec.unit}", "bold"), f" {pct:5.1f}%",
        )  # fmt: skip
        if self.sensed is not None:
            head.append(f" ≈{self.sensed:.0f}", "dim")  # what the board senses
        head.truncate(width, overflow="ellipsis")
        return Text("\n").join([head, self._bar(width)])

    def _bar(self, width: int) -> Text:
        knob = round(self.spec.fraction(self.value) * (width - 1))
        default = round(self.spec.fraction(self.spec.default) * (width - 1))
        style = "dim" if self.disabled else ("reverse" if self.has_focus else "")
        cells = ["━" if i < knob else "─" for i in range(width)]
        cells[default] = "┼" if default != knob else cells[default]
        bar = Text("".join(cells[:knob]), style="bold" if not self.disabled else "dim")
        bar.append("█", style or "bold")
        bar.append("".join(cells[knob + 1 :]), "dim")
        return bar
