"""The plot view's entries in the command palette: show or hide each series, pause, export."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import partial
from typing import TYPE_CHECKING

from textual.command import DiscoveryHit, Hit, Hits, Provider

if TYPE_CHECKING:
    from creature_tui.ui.plot import GraphScreen


class PlotCommands(Provider):
    """`Plot: show Neck Pan`, `Plot: hide ...`, pause, span and export, for the screen open."""

    def _commands(self) -> Iterator[tuple[str, str, Callable[[], object]]]:
        screen: GraphScreen = self.screen  # type: ignore[assignment]
        for s in screen.series:
            if s.key in screen.shown:
                yield f"Plot: hide {s.title}", "Take it off the plot", partial(screen.hide, s.key)
            else:
                yield f"Plot: show {s.title}", "Add it to the plot", partial(screen.show, s.key)
        pause = "Plot: resume" if screen.paused else "Plot: pause"
        yield pause, "Freeze the drawing; the data keeps coming (p)", screen.action_pause
        yield "Plot: next span", "10 s, 30 s, 60 s, 5 min (t)", screen.action_span
        for kind, key in (("svg", " (ctrl+s)"), ("png", "")):
            yield (f"Plot: export {kind.upper()}", f"Save the plot as it is shown{key}",
                   partial(screen.run_action, f"export('{kind}')"))  # fmt: skip

    def _when_shown(self, run: Callable[[], object]) -> Callable[[], None]:
        """`run`, if the plot is still the screen shown when the palette gets to it (it runs
        after the palette closes, and the plot may be gone by then)."""
        screen = self.screen

        def command() -> None:
            if screen.is_current:
                run()

        return command

    async def discover(self) -> Hits:
        for title, help_text, run in self._commands():
            yield DiscoveryHit(title, self._when_shown(run), help=help_text)

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for title, help_text, run in self._commands():
            score = matcher.match(title)
            if score > 0:
                yield Hit(score, matcher.highlight(title), self._when_shown(run), help=help_text)
