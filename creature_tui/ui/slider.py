"""One motor as one row: name, pin, commanded and sensed value, a slider, its graph, its health."""

from __future__ import annotations

from dataclasses import dataclass

from rich.text import Text
from textual import events
from textual.binding import Binding
from textual.message import Message
from textual.reactive import reactive
from textual.strip import Strip
from textual.widget import Widget

from creature_tui.protocol.positions import lround

FINE = 0.01  # arrows move 1 % of the range
COARSE = 0.10  # page up/down move 10 %
EXTRA_W = 10  # "140°F  95%": a Dynamixel's temperature and load


@dataclass(frozen=True, slots=True)
class MotorSpec:
    """What a row shows about its motor: identity, range and which end is "0 %"."""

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

    @property
    def dynamixel(self) -> bool:
        return self.wire_pin.startswith("D")

    def fraction(self, value: float) -> float:
        """Where `value` sits, 0..1, with "0 %" at the max end when inverted."""
        span = self.max - self.min
        f = 0.0 if span <= 0 else min(1.0, max(0.0, (value - self.min) / span))
        return 1.0 - f if self.inverted else f

    def value_at(self, fraction: float) -> int:
        """The whole unit at `fraction` (held to 0..1) of the bar, rounded as frames round."""
        f = min(1.0, max(0.0, fraction))
        f = 1.0 - f if self.inverted else f
        return lround(self.min + f * (self.max - self.min))

    def value_text(self, value: float) -> str:
        return f"{value:.0f}" + ("µs" if self.unit == "µs" else "")


@dataclass(frozen=True, slots=True)
class Columns:
    """Where each part of a motor row sits, from the row's width (the header uses the same)."""

    name: int
    where: int = 5
    cmd: int = 7
    sensed: int = 7
    bar: int = 10
    graph: int = 8
    extra: int = EXTRA_W

    @property
    def bar_x(self) -> int:
        return self.name + self.where + self.cmd + self.sensed + 4

    @classmethod
    def fit(cls, width: int, name: int) -> Columns:
        fixed = name + 5 + 7 + 7 + EXTRA_W + 6
        rest = max(12, width - fixed)
        bar = max(8, round(rest * 0.55))
        return cls(name, bar=bar, graph=max(0, rest - bar - 1))


class MotorSlider(Widget, can_focus=True):
    """One motor's row; its slider sets the target. Left is 0 %, right is 100 %.

    Posts `MotorSlider.Changed` when the operator moves it; `set_value` (from the
    session's targets) moves it without posting. The panel fills `sensed`, `graph`
    and `extra` from telemetry. Every move is a place on the bar (`value_at`), so it is in
    the motor's range without a clamp here: the engine's is the only one.
    """

    DEFAULT_CSS = """
    MotorSlider { height: 1; width: 1fr; }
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

    value: reactive[float] = reactive(0, init=False)
    sensed: reactive[float | None] = reactive(None, init=False)

    class Changed(Message):
        """The operator moved a slider to `value` (in the motor's own units)."""

        def __init__(self, slider: MotorSlider, value: float) -> None:
            super().__init__()
            self.slider = slider
            self.value = value

        @property
        def key(self) -> tuple[str, str]:
            return self.slider.spec.key

    def __init__(self, spec: MotorSpec, value: float | None = None, name_width: int = 10,
                 **kwargs: object) -> None:  # fmt: skip
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.spec = spec
        self.name_width = name_width
        self.set_reactive(MotorSlider.value, spec.default if value is None else value)
        self._dragging = False
        self.graph = ""  # the position over the last minute, on the motor's range
        self.extra: tuple[str, str] = ("", "")  # (text, style): temperature and load

    def set_value(self, value: float) -> None:
        """Show a target set elsewhere, without posting Changed."""
        self.value = value

    def show_health(self, graph: str, extra: tuple[str, str]) -> None:
        if (graph, extra) != (self.graph, self.extra):
            self.graph, self.extra = graph, extra
            self.refresh()

    @property
    def columns(self) -> Columns:
        return Columns.fit(self.content_size.width, self.name_width)

    def _move_to(self, value: float) -> None:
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
        # through the bar's fraction, which ends at its ends: a step never leaves the range
        self._move_fraction(self.spec.fraction(self.value + sign * step))

    def action_to_end(self, end: int) -> None:
        self._move_fraction(float(end))

    def action_to_default(self) -> None:
        self._move_to(self.spec.default)

    # ------------------------------------------------------------------ mouse
    def _fraction_at(self, x: int) -> float:
        cols = self.columns
        return min(1.0, max(0.0, (x - cols.bar_x) / max(1, cols.bar - 1)))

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
    def render_line(self, y: int) -> Strip:
        # The row as rich segments: Textual's own pipeline (Text to Content to strips) took
        # over a millisecond a row, nine rows at every telemetry redraw.
        width, base = self.size.width, self.visual_style.rich_style
        if y:
            return Strip.blank(width, base)
        text = self.render()
        text.style = base
        return Strip(text.render(self.app.console), text.cell_len).crop_extend(0, width, base)

    def render(self) -> Text:
        spec, cols = self.spec, self.columns
        sensed = "—" if self.sensed is None else f"≈{spec.value_text(self.sensed)}"
        name_style = "bold reverse" if self.has_focus else "bold"
        out = Text(no_wrap=True, overflow="crop")
        out.append(_cell(spec.name, cols.name), name_style)
        out.append(" " + _cell(spec.where, cols.where), "dim")
        out.append(" " + _cell(spec.value_text(self.value), cols.cmd, right=True), "bold")
        out.append(" " + _cell(sensed, cols.sensed, right=True), "dim")
        out.append(" ")
        out.append_text(self._bar(cols.bar))
        if cols.graph:
            out.append(" " + _cell(self.graph, cols.graph))
        out.append(" ")
        out.append(_cell(self.extra[0], cols.extra, right=True), self.extra[1])
        return out

    def _bar(self, width: int) -> Text:
        knob = round(self.spec.fraction(self.value) * (width - 1))
        default = round(self.spec.fraction(self.spec.default) * (width - 1))
        cells = ["━" if i < knob else "─" for i in range(width)]
        if default != knob:
            cells[default] = "┼"  # the motor's default position
        bar = Text("".join(cells[:knob]), style="dim" if self.disabled else "bold")
        bar.append("█", "dim" if self.disabled else "bold")  # focus shows on the name
        bar.append("".join(cells[knob + 1 :]), "dim")
        return bar


def _cell(text: str, width: int, right: bool = False) -> str:
    if len(text) > width:
        return text[: max(0, width - 1)] + "…" if width else ""
    return text.rjust(width) if right else text.ljust(width)
