"""The key footer, rebuilt only when the keys it shows change."""

from __future__ import annotations

from typing import Any

from textual.app import ComposeResult
from textual.screen import Screen
from textual.widgets import Footer


def _keys(screen: Screen[Any]) -> tuple[Any, ...]:
    return tuple(
        (b.key, b.action, b.description, b.show, enabled, tooltip)
        for _, b, enabled, tooltip in screen.active_bindings.values()
    )


class KeyFooter(Footer):
    """Textual's footer rebuilds every key widget whenever the bindings may have changed: on
    each focus change, as a Tab from slider to slider. That cost ~40 ms of the console's CPU
    here per key press; this one rebuilds only when a key, its text or its state differs
    from what its last build showed (read by that build: the bindings may change between
    the ask and the build)."""

    _shown: tuple[Any, ...] | None = None

    def compose(self) -> ComposeResult:
        if self._bindings_ready:
            self._shown = _keys(self.screen)
        yield from super().compose()

    def bindings_changed(self, screen: Screen[Any]) -> None:
        if screen is self.screen and self._shown is not None and _keys(screen) == self._shown:
            return
        super().bindings_changed(screen)
