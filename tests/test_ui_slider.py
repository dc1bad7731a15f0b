"""The motor slider on its own: keys, mouse click, drag, wheel, clamping, disabled."""

from __future__ import annotations

from test_ui_support import until
from textual import events
from textual.app import App, ComposeResult
from textual.pilot import Pilot

from creature_tui.ui.slider import MotorSlider, MotorSpec

SPEC = MotorSpec("A", "0", "Jaw", "A/0", "µs", 1000, 2000, 1200)
INVERTED = MotorSpec("A", "D2", "Tilt", "A/D2", "ticks", 1500, 2600, 2050, inverted=True)


class SliderApp(App[None]):
    CSS = "MotorSlider { width: 80; }"

    def __init__(self, spec: MotorSpec) -> None:
        super().__init__()
        self.spec = spec
        self.changes: list[int] = []

    def compose(self) -> ComposeResult:
        yield MotorSlider(self.spec, id="s")

    def on_motor_slider_changed(self, event: MotorSlider.Changed) -> None:
        self.changes.append(event.value)


async def test_keys_fine_coarse_ends_and_default() -> None:
    app = SliderApp(SPEC)
    async with app.run_test(headless=True, size=(60, 5)) as pilot:
        slider = app.query_one(MotorSlider)
        slider.focus()
        assert slider.value == 1200
        await pilot.press("right", "up", "left")
        await until(pilot, lambda: slider.value == 1210)  # 1 % of a 1000 µs range is 10 µs
        await pilot.press("pageup")
        await until(pilot, lambda: slider.value == 1310)
        await pilot.press("pagedown", "pagedown", "pagedown")
        await until(pilot, lambda: slider.value == 1010)
        await pilot.press("end")
        await until(pilot, lambda: slider.value == 2000)
        await pilot.press("pageup", "home")  # clamped: never past max, then the min
        await until(pilot, lambda: app.changes[-1:] == [1000])
        assert app.changes[-2:] == [2000, 1000], "pageup at max moved nothing"
        await pilot.press("d")
        await until(pilot, lambda: slider.value == 1200)
        await until(pilot, lambda: len(app.changes) == 10, "one Changed per moving key")
        assert app.changes == [1210, 1220, 1210, 1310, 1210, 1110, 1010, 2000, 1000, 1200]


async def test_inverted_motor_right_is_more_percent() -> None:
    app = SliderApp(INVERTED)
    async with app.run_test(headless=True, size=(60, 5)) as pilot:
        slider = app.query_one(MotorSlider)
        slider.focus()
        await pilot.press("right")
        await until(pilot, lambda: slider.value == 2039)  # toward min: "0 %" is the max end
        await pilot.press("home")
        await until(pilot, lambda: slider.value == 2600)
        assert INVERTED.fraction(slider.value) == 0.0
        await pilot.press("end")
        await until(pilot, lambda: slider.value == 1500)


async def _wheel(
    pilot: Pilot[None], slider: MotorSlider, kind: type[events.MouseEvent], to: int
) -> None:
    # Pilot has no wheel: deliver the event the driver would send.
    slider.post_message(kind(slider, 5, 1, 0, 1, 0, False, False, False))
    await until(pilot, lambda: slider.value == to)


async def test_click_drag_and_wheel() -> None:
    app = SliderApp(SPEC)
    async with app.run_test(headless=True, size=(90, 5)) as pilot:
        slider = app.query_one(MotorSlider)
        cols = slider.columns  # the bar sits after name, pin, commanded and sensed
        x0, x1 = cols.bar_x, cols.bar_x + cols.bar - 1
        await pilot.click("#s", offset=(x0, 0))  # left edge of the bar
        await until(pilot, lambda: slider.value == 1000 and slider.has_focus)
        await pilot.click("#s", offset=(x1, 0))  # right edge
        await until(pilot, lambda: slider.value == 2000)
        await pilot.mouse_down("#s", offset=(x0, 0))
        middle = (x0 + x1) // 2
        await pilot.hover("#s", offset=(middle, 0))  # dragging to the middle
        await pilot.mouse_up("#s", offset=(middle, 0))
        dragged = await until(pilot, lambda: 1400 <= slider.value <= 1600 and slider.value)
        await pilot.hover("#s", offset=(x1, 0))  # released: no more dragging
        await _wheel(pilot, slider, events.MouseScrollUp, dragged + 10)  # after the hover
        await _wheel(pilot, slider, events.MouseScrollDown, dragged)
        await _wheel(pilot, slider, events.MouseScrollDown, dragged - 10)


async def test_disabled_slider_ignores_keys_and_mouse_and_set_value_is_silent() -> None:
    app = SliderApp(SPEC)
    async with app.run_test(headless=True, size=(90, 5)) as pilot:
        slider = app.query_one(MotorSlider)
        slider.disabled = True
        await pilot.click("#s", offset=(slider.columns.bar_x + 20, 0))
        slider.action_step(10)
        assert slider.value == 1200
        slider.set_value(1900)  # from the session: shown, and no Changed
        assert slider.value == 1900
        assert slider.spec.fraction(5000) == 1.0  # a target past the range: the knob at its end
        slider.disabled = False
        slider.action_step(-10)  # a Changed after the others: once it came, they would have
        await until(pilot, lambda: app.changes)
        assert app.changes == [1800]  # 10 % down from 1900
