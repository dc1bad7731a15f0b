"""The log pane: board logs and the console's own events, by level, filtered, bounded."""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Callable, Iterable
from typing import cast

from rich.highlighter import Highlighter
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.widgets import Input, Select, Static

from creature_tui.ui.bridge import LETTERS, LogLine, Row, render
from creature_tui.ui.logview import LogView

_plain = cast("Callable[[LogLine], Row]", tuple)  # a named tuple's fields, as a plain tuple
WRITE_MAX = 1_000  # lines rendered per batch at most
SCROLLBACK = 20_000  # lines kept for re-filtering; the log view holds as many
LEVELS = [("V verbose", 0), ("D debug", 1), ("I info", 2), ("W warning", 3), ("E error", 4),
          ("F fatal", 5)]  # fmt: skip
_STYLES = {"[V]": "dim", "[D]": "cyan", "[I]": "", "[W]": "yellow", "[E]": "bold red",
           "[F]": "bold white on red"}  # fmt: skip


class LevelHighlighter(Highlighter):
    """Colours a rendered line by its `[L]` level field (the log view stores plain text)."""

    def highlight(self, text: Text) -> None:
        plain = text.plain
        start = plain.find(" [", 5)
        if start < 0:
            return
        style = _STYLES.get(plain[start + 1 : start + 4])
        if style:
            text.stylize(style, start + 1)


def compile_filter(text: str) -> re.Pattern[str] | None:
    """The filter as a case-insensitive regex (None for no filter). Raises re.error."""
    if not text:
        return None
    return re.compile(text, re.IGNORECASE)


class FollowToggle(Static):
    """`follow` or `paused`; a click toggles. (A Switch repaints at frame rate: too dear here.)"""

    DEFAULT_CSS = (
        "FollowToggle { width: 10; padding: 0 1; } FollowToggle.-paused { color: $warning; }"
    )

    def on_mount(self) -> None:
        self.show(True)

    def show(self, follow: bool) -> None:
        self.update("follow ✓" if follow else "paused", layout=False)
        self.set_class(not follow, "-paused")

    def on_click(self) -> None:
        pane = self.query_ancestor(LogPane)
        pane.set_follow(not pane.follow)


# Info and up: the board's debug chatter (a line per PING) is one switch away, in the level
# menu or with --log-level debug; every line is kept whatever is shown.
DEFAULT_LEVEL = 2


class LogPane(Vertical):
    """Keeps its own bounded scrollback so that a filter change is one clear and one write."""

    DEFAULT_CSS = """
    LogPane { border: round $primary; border-title-color: $primary; }
    LogPane > #log-controls { height: 1; }
    LogPane #log-level { width: 16; }
    LogPane #log-filter { width: 1fr; border: none; height: 1; padding: 0 1; }
    LogPane #log-filter.-invalid { background: $error 40%; }
    LogPane Select > SelectCurrent { border: none; height: 1; padding: 0 1; }
    LogPane > LogView { height: 1fr; scrollbar-background: $surface;
                    scrollbar-size-horizontal: 0; }  /* scrolls sideways, no row lost */
    """

    def __init__(
        self, scrollback: int = SCROLLBACK, min_level: int = DEFAULT_LEVEL, **kwargs: object
    ) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        # Plain tuples, not LogLines: Python's collector stops tracking a tuple of numbers
        # and strings, never a named tuple's. Under a flood the scrollback is 20,000 lines
        # that every full collection (the GIL held) would otherwise walk again.
        self._rows: deque[Row] = deque(maxlen=scrollback)
        self.min_level = min_level
        self.pattern: re.Pattern[str] | None = None
        self.dropped = 0
        self.border_title = self._shown_title = "Log"

    def compose(self) -> ComposeResult:
        with Horizontal(id="log-controls"):
            yield Select(LEVELS, value=self.min_level, allow_blank=False, id="log-level",
                         compact=True)  # fmt: skip
            yield Input(placeholder="filter (a regex) /", id="log-filter",
                        compact=True)  # fmt: skip
            yield FollowToggle(id="log-follow")
        yield LogView(self.scrollback, LevelHighlighter(), id="log")

    @property
    def lines(self) -> list[LogLine]:
        """The scrollback, oldest first."""
        return [LogLine._make(row) for row in self._rows]

    @property
    def scrollback(self) -> int:
        """How many lines the scrollback keeps."""
        return self._rows.maxlen or 0

    @property
    def log_widget(self) -> LogView:
        return self.query_one("#log", LogView)

    def shown(self, line: Row) -> bool:
        if line[0] < self.min_level:
            return False
        return self.pattern is None or self.pattern.search(render(line)) is not None

    def add(self, batch: Iterable[LogLine], dropped: int = 0) -> None:
        """Append a batch: one write for all the lines that pass the filter."""
        batch = list(batch)
        self._rows.extend(map(_plain, batch))
        # In a flood only the newest lines can be read anyway: render at most a screenful
        # or two per batch (the rest stay in the scrollback and return on a refilter).
        visible = [render(line) for line in batch[-WRITE_MAX:] if self.shown(line)]
        if dropped:
            self.dropped += dropped
            visible.append(f"- host [W] {dropped} log lines dropped in a flood")
        if visible:
            self.log_widget.write_lines(visible, follow=self._following())
        self._title()

    def _following(self) -> bool:
        log = self.log_widget
        return log.auto_scroll and not log.is_vertical_scrollbar_grabbed

    def _follow_end(self) -> None:
        # Follow scrolls to the end after every batch, not only when the view was at the end:
        # a banner or a resize that shrank the log moves the end away from the view.
        if self._following():
            self.log_widget.scroll_end(animate=False, immediate=True, x_axis=False)

    def on_resize(self) -> None:
        self.call_after_refresh(self._follow_end)

    def clear(self) -> None:
        """Forget every line (a replay's backward seek: what was shown is not history now)."""
        self._rows.clear()
        self.dropped = 0
        self.log_widget.clear()

    def refilter(self) -> None:
        log = self.log_widget
        log.clear()
        log.write_lines([render(row) for row in self._rows if self.shown(row)])
        self._follow_end()

    def set_follow(self, follow: bool) -> None:
        self.log_widget.auto_scroll = follow
        if follow:
            self.log_widget.scroll_end(animate=False, x_axis=False)
        self.query_one(FollowToggle).show(follow)
        self._title()

    @property
    def follow(self) -> bool:
        return self.log_widget.auto_scroll

    def _title(self) -> None:
        level = LETTERS[self.min_level]
        state = "" if self.follow else "  PAUSED"
        title = f"Log  ≥{level}{state}"
        if title != self._shown_title:
            self._shown_title = title
            self.border_title = title

    def on_select_changed(self, event: Select.Changed) -> None:
        if event.select.id == "log-level" and isinstance(event.value, int):
            self.min_level = event.value
            self.refilter()
            self._title()

    def on_input_changed(self, event: Input.Changed) -> None:
        if event.input.id != "log-filter":
            return
        try:
            pattern = compile_filter(event.value)
        except re.error as err:  # keep the log as it was; say the filter is not a regex
            event.input.add_class("-invalid")
            event.input.tooltip = f"not a regex: {err}"
            self.border_title = self._shown_title = f"Log  filter invalid: {err}"
            return
        event.input.remove_class("-invalid")
        event.input.tooltip = None
        self._shown_title = ""
        self.pattern = pattern
        self.refilter()
        self._title()
