"""The log view: appends cost no screen layout, lines render once, the bar repaints on a move."""

from __future__ import annotations

import random
from typing import Any

from rich.highlighter import Highlighter
from rich.text import Text
from test_ui_support import until
from textual.app import App, ComposeResult
from textual.scrollbar import ScrollBarRender

from creature_tui.ui.logview import LogView, thumb


class Counting(Highlighter):
    def __init__(self) -> None:
        self.calls = 0

    def highlight(self, text: Text) -> None:
        self.calls += 1


class LogApp(App[None]):
    def __init__(self, max_lines: int = 1000, highlighter: Highlighter | None = None) -> None:
        super().__init__()
        self.max_lines, self.highlighter = max_lines, highlighter

    def compose(self) -> ComposeResult:
        yield LogView(self.max_lines, self.highlighter, id="log")


def _count_calls(obj: Any, name: str) -> list[int]:
    calls = [0]
    original = getattr(obj, name)

    def counted(*args: Any, **kwargs: Any) -> Any:
        calls[0] += 1
        return original(*args, **kwargs)

    setattr(obj, name, counted)
    return calls


def _follow(log: LogView, text: str) -> None:
    log.write_lines([text], follow=True)


class Painted:
    """What the screen paints of a widget from now on (its compositor's render_lines)."""

    def __init__(self, widget: Any) -> None:
        self.times = 0
        self.lines: list[str] = []
        original = widget.render_lines

        def render_lines(crop: Any) -> Any:
            strips = original(crop)
            self.times += 1
            self.lines += [strip.text.strip() for strip in strips]
            return strips

        widget.render_lines = render_lines

    def has(self, text: str) -> bool:
        return text in self.lines


async def test_appended_lines_repaint_the_log_without_a_screen_layout() -> None:
    app = LogApp()
    async with app.run_test(size=(60, 12)) as pilot:
        log = app.query_one(LogView)
        painted = Painted(log)
        await until(pilot, lambda: painted.times, "the first paint")
        layouts = _count_calls(app.screen, "_refresh_layout")
        for i in range(40):
            _follow(log, f"line {i}")
            await until(pilot, lambda: painted.has(f"line {i}"))  # noqa: B023
        assert layouts[0] == 0
        assert log.scroll_y == log.max_scroll_y > 0
        assert "line 39" in [log.render_line(y).text.strip() for y in range(log.size.height)]


async def test_a_line_is_rendered_once_however_often_it_is_drawn() -> None:
    counting = Counting()
    app = LogApp(highlighter=counting)
    async with app.run_test(size=(60, 12)) as pilot:
        log = app.query_one(LogView)
        painted = Painted(log)
        log.write_lines([f"line {i}" for i in range(5)])
        await until(pilot, lambda: painted.has("line 4"))
        for _ in range(3):
            times = painted.times
            log.refresh()
            await until(pilot, lambda: painted.times > times, "a repaint")  # noqa: B023
        assert counting.calls == 5


async def test_the_oldest_lines_go_and_the_rest_draw_as_themselves() -> None:
    app = LogApp(max_lines=10)
    async with app.run_test(size=(60, 12)) as pilot:
        log = app.query_one(LogView)
        painted = Painted(log)
        log.write_lines([f"line {i}" for i in range(8)])
        await until(pilot, lambda: painted.has("line 7"))
        log.write_lines([f"line {i}" for i in range(8, 25)])  # longer than the scrollback
        await until(pilot, lambda: painted.has("line 24"))
        assert list(log.lines) == [f"line {i}" for i in range(15, 25)]
        assert log.render_line(0).text.startswith("line 15")  # not a kept drawing of "line 0"


async def test_the_scroll_bar_repaints_only_when_its_thumb_moves() -> None:
    app = LogApp()
    async with app.run_test(size=(60, 12)) as pilot:
        log = app.query_one(LogView)
        painted = Painted(log)
        log.write_lines([f"line {i}" for i in range(30)])  # no follow: the top shows
        await until(pilot, lambda: painted.has("line 0"))
        bar = log.vertical_scrollbar
        repaints = _count_calls(bar, "refresh")
        thumbs = set()
        for i in range(200):
            _follow(log, f"more {i}")
            height, lines = bar.size.height, log.virtual_size.height
            thumbs.add(thumb(height, lines, bar.window_size, log.scroll_y))
        await until(pilot, lambda: painted.has("more 199"))
        assert repaints[0] <= len(thumbs) < 200
        assert (bar.window_virtual_size, bar.position) == (230, log.max_scroll_y)


def _drawn(size: int, virtual: int, window: int, position: float) -> list[tuple[str, Any]]:
    bar = ScrollBarRender.render_bar(size, virtual, window if window < virtual else 0, position)
    return [(s.text, s.style) for s in bar.segments]


def test_the_thumb_is_where_textual_draws_it() -> None:
    rnd = random.Random(3)
    for size, window in ((25, 25), (10, 9), (40, 40), (7, 7)):
        before: tuple[tuple[int, int], list[tuple[str, Any]]] | None = None
        for virtual in range(1, 600):
            position = virtual - window if rnd.random() < 0.7 else rnd.uniform(0, virtual)
            position = max(0.0, position)
            now = (thumb(size, virtual, window, position), _drawn(size, virtual, window, position))
            if before is not None and before[0] == now[0]:
                assert before[1] == now[1], (size, virtual, window, position)
            before = now
