"""The log's lines on screen: a line-API scroll view whose appends cost no screen layout."""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Iterable, Sequence
from math import ceil

from rich.cells import cell_len
from rich.highlighter import Highlighter
from rich.style import Style
from rich.text import Text
from textual.cache import LRUCache
from textual.geometry import Size
from textual.scroll_view import ScrollView
from textual.scrollbar import ScrollBar
from textual.selection import Selection
from textual.strip import Strip

_control = re.compile("[\u0000-\u0014]").sub  # as Textual's Log: control codes show as �
EIGHTHS = 8  # a vertical scroll bar draws its thumb's ends in eighths of a cell
STRIPS_KEPT = 256  # rendered lines kept (a 200x55 log shows about 50)


def _cells(line: str) -> int:
    # rich's cell_len looks each character up for a line it has not seen: most are ASCII.
    return len(line) if line.isascii() else cell_len(line)


def thumb(size: int, virtual: int, window: int, position: float) -> tuple[int, int]:
    """Where a vertical scroll bar of `size` cells draws its thumb, in eighths of a cell.

    The arithmetic of Textual's ScrollBarRender (tests/test_ui_logview.py holds it to
    that): while the log follows, most appended lines move the thumb by less than an
    eighth, so the bar need not be drawn again.
    """
    window = window if window < virtual else 0
    if not (window and size and virtual and size != virtual):
        return (0, 0)
    length = max(1, window / (virtual / size))
    start = int((size - length) * position / (virtual - window) * EIGHTHS)
    return start, start + ceil(length * EIGHTHS)


class LogView(ScrollView, can_focus=True):
    """A bounded list of text lines, newest last, drawn a line at a time.

    Textual's `Log` sets its virtual size on every write, which lays out the whole screen
    (a reflow of every widget) once per batch, and it re-renders each visible line on each
    repaint. Here an append only tells the scroll bars (the view's own size never depends
    on its lines), the scroll bar is drawn again only when its thumb moves, and a line is
    rendered once, then kept.
    """

    ALLOW_SELECT = True
    DEFAULT_CSS = """
    LogView { background: $surface; color: $text; overflow: scroll; }
    LogView:focus { background-tint: $foreground 5%; }
    """

    def __init__(self, max_lines: int, highlighter: Highlighter | None = None,
                 **kwargs: object) -> None:  # fmt: skip
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self._lines: deque[str] = deque(maxlen=max_lines)
        self._gone = 0  # lines pushed off the front: strips are kept by absolute line number
        self._width = 0
        # The rows on screen and a few screens more: each Strip is a dozen objects for the GC.
        self._strips: LRUCache[int, Strip] = LRUCache(STRIPS_KEPT)
        self._style: Style | None = None  # rich_style walks every ancestor: once, not per line
        self._bar_drawn: tuple[int, int, tuple[int, int]] | None = None
        self.highlighter = highlighter
        self.auto_scroll = True

    @property
    def lines(self) -> Sequence[str]:
        """The lines held, oldest first."""
        return self._lines

    @property
    def max_lines(self) -> int:
        return self._lines.maxlen or 0

    def write_lines(self, lines: Iterable[str], follow: bool = False) -> None:
        """Append lines (a line holding newlines becomes several); `follow` scrolls to the end."""
        new = [_control("�", part.expandtabs()) for line in lines for part in line.splitlines()]
        if not new:
            return
        self._gone += max(0, len(self._lines) + len(new) - self.max_lines)
        self._lines.extend(new)
        self._width = max(self._width, max(map(_cells, new)))
        size = Size(self._width, len(self._lines))
        # Set without the reactive's layout (a reflow of the screen): only the bars change.
        self.set_reactive(LogView.virtual_size, size)
        self.horizontal_scrollbar.window_virtual_size = size.width
        if follow:  # before the bar is told: it is drawn once, at its new place
            self.scroll_end(animate=False, immediate=True, x_axis=False)
        self._tell_bar()
        self.refresh()

    def watch_scroll_y(self, old_value: float, new_value: float) -> None:
        self._tell_bar()  # ScrollView's own watcher repaints the bar on every line scrolled
        if round(old_value) != round(new_value):
            self.refresh(self.size.region)

    def _tell_bar(self) -> None:
        bar = self.vertical_scrollbar
        virtual, position = self.virtual_size.height, self.scroll_y
        bar.set_reactive(ScrollBar.window_virtual_size, virtual)
        bar.set_reactive(ScrollBar.position, position)
        height, window = bar.size.height, bar.window_size
        drawn = (height, window, thumb(height, virtual, window, position))
        if drawn != self._bar_drawn:
            self._bar_drawn = drawn
            bar.refresh()

    def clear(self) -> None:
        """Forget every line."""
        self._lines.clear()
        self._gone = self._width = 0
        self._strips.clear()
        self.virtual_size = Size(0, 0)
        self.refresh()

    def render_line(self, y: int) -> Strip:
        scroll_x, scroll_y = self.scroll_offset
        if self._style is None:
            self._style = self.rich_style
        index, width, style = scroll_y + y, self.size.width, self._style
        if index >= len(self._lines):
            return Strip.blank(width, style)
        strip = self._strip(index, style)
        return strip.crop_extend(scroll_x, scroll_x + width, style).apply_offsets(scroll_x, index)

    def _strip(self, index: int, style: Style) -> Strip:
        selection = self.text_selection
        key = self._gone + index
        if selection is None and (kept := self._strips.get(key)) is not None:
            return kept
        line = self._lines[index]
        text = Text(line, no_wrap=True)
        text.stylize(style)
        if self.highlighter is not None:
            text = self.highlighter(text)
        if selection is not None and (span := selection.get_span(index)) is not None:
            start, end = span
            selected = self.screen.get_component_rich_style("screen--selection")
            text.stylize(selected, start, len(text) if end == -1 else end)
        strip = Strip(text.render(self.app.console), cell_len(line))
        if selection is None:
            self._strips[key] = strip
        return strip

    def notify_style_update(self) -> None:
        super().notify_style_update()
        self._strips.clear()  # a theme or focus change restyles every line
        self._style = None

    def get_selection(self, selection: Selection) -> tuple[str, str] | None:
        return selection.extract("\n".join(self._lines)), "\n"

    def selection_updated(self, selection: Selection | None) -> None:
        self._strips.clear()
        self.refresh()
