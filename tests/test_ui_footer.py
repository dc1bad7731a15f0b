"""The key footer: rebuilt when the keys it shows change, not on every focus change."""

from __future__ import annotations

from typing import Any

from test_ui_support import wait_until
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.widgets import Button
from textual.widgets._footer import FooterKey

from creature_tui.ui.footer import KeyFooter


class _Footer(KeyFooter):
    rebuilds = 0

    async def recompose(self) -> None:
        self.rebuilds += 1
        await super().recompose()


class _App(App[None]):
    BINDINGS = [Binding("a", "arm", "Arm"), Binding("z", "disarm", "Disarm")]
    armed = False

    def compose(self) -> ComposeResult:
        yield Button("one", id="one")
        yield Button("two", id="two")
        yield _Footer()

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        if action in ("arm", "disarm"):
            return (action == "disarm") == self.armed or None  # None: shown, dimmed
        return True

    def action_arm(self) -> None:
        self.armed = True
        self.refresh_bindings()


def _keys(app: App[Any]) -> dict[str, bool]:
    """Each key the footer shows, and whether it is dimmed."""
    return {k.key: k.has_class("-disabled") for k in app.query(FooterKey) if k.key in "az"}


async def test_a_focus_change_with_the_same_keys_does_not_rebuild_it() -> None:
    app = _App()
    async with app.run_test(size=(60, 6)) as pilot:
        footer = app.query_one(_Footer)
        await wait_until(lambda: footer.rebuilds > 0 and bool(_keys(app)))
        await pilot.pause()
        before = footer.rebuilds
        for target in ("#one", "#two", "#one"):
            app.set_focus(app.query_one(target))
            await pilot.pause()
        assert footer.rebuilds == before
        assert _keys(app) == {"a": False, "z": True}


async def test_a_key_that_changes_state_rebuilds_it() -> None:
    app = _App()
    async with app.run_test(size=(60, 6)) as pilot:
        footer = app.query_one(_Footer)
        await wait_until(lambda: _keys(app) == {"a": False, "z": True})
        before = footer.rebuilds
        await pilot.press("a")
        await wait_until(lambda: _keys(app) == {"a": True, "z": False})
        assert footer.rebuilds > before
