"""One-line graphs on a stated scale: block characters, bucketed by time, cheap at a few Hz."""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass
from operator import itemgetter

BLOCKS = "▁▂▃▄▅▆▇█"
DASH = "\u2013"
SPAN_S = 60.0  # the time a row graph covers


@dataclass(frozen=True, slots=True)
class Scale:
    """A graph's fixed value range, its unit, and the creature's warning and limit if any."""

    low: float
    high: float
    unit: str
    warning: float | None = None
    limit: float | None = None

    def label(self) -> str:
        """e.g. `0-30 W` (an en dash): what the bottom and the top of a graph mean."""
        return f"{_num(self.low)}{DASH}{_num(self.high)} {self.unit}".rstrip()

    def level(self, value: float) -> str:
        """ "ok", "warning" or "limit" for one value against this scale's thresholds."""
        if self.limit is not None and value >= self.limit:
            return "limit"
        return "warning" if self.warning is not None and value >= self.warning else "ok"


def _num(v: float) -> str:
    return f"{v:g}" if abs(v) >= 10 or v == int(v) else f"{v:.2g}"


def bars(values: Sequence[float], width: int, low: float | None = None,
         high: float | None = None) -> str:  # fmt: skip
    """The newest values, one bucket per cell (its largest value), on low..high.

    Without a scale it is the values' own min..max (a flat series sits on the floor).
    Values outside the scale are drawn at its edge.
    """
    if width <= 0 or not values:
        return ""
    values = list(values)
    if len(values) > width:
        # Buckets of equal size ending at the newest point; max keeps short spikes visible.
        size = len(values) / width
        values = [max(values[int(i * size) : max(int((i + 1) * size), int(i * size) + 1)])
                  for i in range(width)]  # fmt: skip
    lo = min(values) if low is None else low
    hi = max(values) if high is None else high
    span = hi - lo
    if span <= 0:
        return BLOCKS[0] * len(values)
    top = len(BLOCKS) - 1
    return "".join(BLOCKS[round(min(max((v - lo) / span, 0.0), 1.0) * top)] for v in values)


def by_time(points: Sequence[tuple[float, float]], now: float, width: int,
            span: float = SPAN_S) -> list[float | None]:  # fmt: skip
    """The last `span` seconds as `width` cells: each cell's largest value, None where empty.

    `points` are in time order. Cells sit on fixed boundaries (multiples of span / width),
    so a graph only changes when a cell starts or its largest value grows: steady readings
    cost no repaint. Each cell's points are found by bisection and taken by one max() (a
    loop over every point cost half a millisecond a series, thirteen series a redraw).
    """
    cells: list[float | None] = [None] * max(width, 0)
    if width <= 0 or not points:
        return cells
    cell = span / width
    end = (math.floor(now / cell) + 1) * cell
    start = end - span

    def index(point: tuple[float, float]) -> int:
        return min(width - 1, int((point[0] - start) / span * width))

    pts = list(points)
    lo, hi = bisect_left(pts, start, key=_time), bisect_right(pts, end, key=_time)
    for i in range(width):
        if lo >= hi:
            break
        # The first point of a later cell: found by time, settled by index() (float rounding).
        j = bisect_left(pts, start + (i + 1) * cell, lo, hi, key=_time)
        while j < hi and index(pts[j]) <= i:
            j += 1
        while j > lo and index(pts[j - 1]) > i:
            j -= 1
        if j > lo:
            cells[i] = max(map(_value, pts[lo:j]))
            lo = j
    return cells


_time, _value = itemgetter(0), itemgetter(1)


def cells_text(cells: Sequence[float | None], scale: Scale) -> str:
    """Cells from `by_time` on a fixed scale; an empty cell is a blank."""
    span = scale.high - scale.low
    top = len(BLOCKS) - 1
    out = []
    for v in cells:
        if v is None:
            out.append(" ")
        elif span <= 0:
            out.append(BLOCKS[0])
        else:
            out.append(BLOCKS[round(min(max((v - scale.low) / span, 0.0), 1.0) * top)])
    return "".join(out)
