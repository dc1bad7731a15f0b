"""The key footer, rebuilt only when the keys it shows change."""

from __future__ import annotations

from typing import Any

from textual.screen import Screen
from textual.widgets import Footer


class KeyFooter(Footer):
    """Textual's footer rebuilds every key widget whenever the bindings may have changed: on
    each focus change, as a Tab from slider to slider. That cost ~40 ms of the console's CPU
    here per key press; this one rebuilds only when a key, its text or its state differs."""

    _shown: tuple[Any, ...] | None = None

    def bindings_changed(self, screen: Screen[Any]) -> None:
        shown = tuple(
            (b.key, b.action, b.description, b.show, enabled, tooltip)
            for _, b, enabled, tooltip in screen.active_bindings.values()
        )
        if shown == self._shown:
            return
        if screen.app.app_focus and self.is_attached and screen is self.screen:
            self._shown = shown  # what the rebuild about to be scheduled shows
        super().bindings_changed(screen)
