"""A one-line graph of a series drawn with block characters: cheap to repaint at 4 Hz."""

from __future__ import annotations

from collections.abc import Sequence

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

BLOCKS = "▁▂▃▄▅▆▇█"


def bars(values: Sequence[float], width: int) -> str:
    """The newest values, one bucket per cell (the bucket's largest value), scaled min..max."""
    if width <= 0 or not values:
        return ""
    values = list(values)
    if len(values) > width:
        # Buckets of equal size ending at the newest point; max keeps short spikes visible.
        size = len(values) / width
        values = [max(values[int(i * size) : max(int((i + 1) * size), int(i * size) + 1)])
                  for i in range(width)]  # fmt: skip
    low, high = min(values), max(values)
    span = high - low
    if span <= 0:
        return BLOCKS[0] * len(values)
    top = len(BLOCKS) - 1
    return "".join(BLOCKS[round((v - low) / span * top)] for v in values)


class Graph(Widget):
    """Like Textual's Sparkline, minus per-cell colour blending (which dominated repaints).

    Assign a new list to `data`; the colour comes from the widget's CSS `color`.
    """

    DEFAULT_CSS = "Graph { height: 1; color: $primary; }"

    data: reactive[tuple[float, ...]] = reactive((), layout=False)

    def __init__(self, data: Sequence[float] = (), **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.set_reactive(Graph.data, tuple(data))

    def render(self) -> Text:
        return Text(bars(self.data, self.content_size.width), no_wrap=True)
