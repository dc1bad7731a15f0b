"""The key footer: rebuilt when the keys it shows change, not on every focus change."""

from __future__ import annotations

from typing import Any, TypeVar

from test_ui_support import until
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


_F = TypeVar("_F", bound=_Footer)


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


async def _built(app: App[Any], pilot: Any, kind: type[_F]) -> _F:
    """The app's footer once it has shown its first keys."""
    footer = app.query_one(kind)
    await until(pilot, lambda: footer.rebuilds > 0 and bool(_keys(app)))
    return footer


async def test_a_focus_change_with_the_same_keys_does_not_rebuild_it() -> None:
    app = _App()
    async with app.run_test(size=(60, 6)) as pilot:
        footer = await _built(app, pilot, _Footer)
        before = footer.rebuilds
        for target in ("#one", "#two", "#one"):
            app.set_focus(app.query_one(target))
            await until(pilot, lambda: app.focused is app.query_one(target))  # noqa: B023
        assert footer.rebuilds == before
        assert _keys(app) == {"a": False, "z": True}


async def test_a_key_that_changes_state_rebuilds_it() -> None:
    app = _App()
    async with app.run_test(size=(60, 6)) as pilot:
        footer = app.query_one(_Footer)
        await until(pilot, lambda: _keys(app) == {"a": False, "z": True})
        before = footer.rebuilds
        await pilot.press("a")
        await until(pilot, lambda: _keys(app) == {"a": True, "z": False})
        assert footer.rebuilds > before


class _LateFooter(_Footer):
    """Runs `after_ask` once, right after it was asked to rebuild (before the build runs)."""

    after_ask: Any = None

    def bindings_changed(self, screen: Any) -> None:
        super().bindings_changed(screen)
        hook, self.after_ask = self.after_ask, None
        if hook is not None:
            hook()


class _LateApp(_App):
    def compose(self) -> ComposeResult:
        yield Button("one", id="one")
        yield _LateFooter()


async def test_keys_that_change_between_the_ask_and_the_build_are_rebuilt_later() -> None:
    # The build reads the bindings when it runs. Asked for the armed keys, it may show the
    # disarmed ones (disarmed again in between); a later ask for the armed keys must rebuild.
    app = _LateApp()
    async with app.run_test(size=(60, 6)) as pilot:
        footer = await _built(app, pilot, _LateFooter)
        footer.after_ask = lambda: setattr(app, "armed", False)
        app.armed = True
        app.refresh_bindings()  # the ask sees the armed keys; the build, the disarmed ones
        await until(pilot, lambda: footer.after_ask is None)
        await until(pilot, lambda: _keys(app) == {"a": False, "z": True})
        app.armed = True
        app.refresh_bindings()
        await until(pilot, lambda: _keys(app) == {"a": True, "z": False})
