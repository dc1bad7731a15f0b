"""Screens own their keys: a key a screen does not have is not bound there, and ESTOP (the
app's) works on every screen and over every dialog (Pilot)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from test_ui_replay import _recording
from test_ui_support import ScriptedConsole, said, screen_of, shown, until
from textual.command import CommandPalette
from textual.screen import Screen

from creature_tui.record import ReplaySession
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.connection import PortScreen
from creature_tui.ui.console import ConsoleScreen
from creature_tui.ui.estop import ESTOP_BINDINGS, ESTOP_KEY, ESTOP_KEY_ALT
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.replay_screen import ReplayScreen
from creature_tui.ui.show import LEAVE_KEY, LeaveShow, ShowScreen
from creature_tui.ui.sliders import SlidersPanel
from creature_tui.ui.stats import StatsScreen

SIZE = (120, 40)
LIVE_ONLY = {"arm", "disarm", "connect", "disconnect", "flush", "ports", "toggle_recording",
             "power_cycle", "workshop_pose", "workshop_stop", "workshop_key", "workshop_capture",
             "workshop_show"}  # fmt: skip
Calls = list[tuple[str, tuple[Any, ...]]]


def _actions(app: CreatureApp) -> set[str]:
    return {b.binding.action.split("(")[0] for b in app.screen.active_bindings.values()}


def _live(scripted: ScriptedConsole) -> tuple[CreatureApp, Calls]:
    """The console on the demo creature, armed; every intent is recorded, none is sent."""
    session = scripted.session
    calls: Calls = []
    for name in ("estop", "arm", "disarm", "rearm", "connect", "disconnect", "flush",
                 "go_pose", "play", "stop_motion"):  # fmt: skip
        setattr(session, name, lambda *a, _n=name: calls.append((_n, a)))
    session.armed = True
    return scripted.make(live=False), calls


def _replay_app(tmp_path: Path) -> tuple[CreatureApp, ReplaySession]:
    replay = ReplaySession(_recording(tmp_path / "r.jsonl"), speed=0, creature=None)
    return CreatureApp(replay=replay, settings_dir=tmp_path / "settings", live=False), replay


def test_the_estop_keys_are_the_apps_priority_bindings_and_no_screen_binds_them() -> None:
    # Priority bindings are checked from the app down before any screen's or widget's: no
    # screen, and no creature key bound on one, can take space or ctrl+e from ESTOP.
    assert {b.key for b in ESTOP_BINDINGS} == {ESTOP_KEY, ESTOP_KEY_ALT}
    assert all(b.priority for b in ESTOP_BINDINGS)
    assert CreatureApp.BINDINGS == ESTOP_BINDINGS
    for screen in (ConsoleScreen, ShowScreen, ReplayScreen, LeaveShow, HelpScreen, PortScreen):
        keys = {k for b in screen.BINDINGS if not isinstance(b, tuple) for k in b.key.split(",")}
        assert not keys & {ESTOP_KEY, ESTOP_KEY_ALT}, screen


async def test_estop_on_the_console_over_every_dialog_and_in_show_mode(
    scripted: ScriptedConsole,
) -> None:
    app, calls = _live(scripted)

    def estops() -> int:
        return sum(1 for name, _ in calls if name == "estop")

    steps: list[tuple[tuple[str, ...], type[Screen[Any]]]] = [
        ((), ConsoleScreen), (("question_mark",), HelpScreen), (("escape", "t"), StatsScreen),
        (("escape", "ctrl+o"), PortScreen), (("escape", "ctrl+p"), CommandPalette),
        (("escape", "ctrl+g"), ShowScreen), ((LEAVE_KEY,), LeaveShow),
    ]  # fmt: skip
    async with scripted.run((100, 30)) as pilot:
        for keys, kind in steps:
            for key in keys:
                await pilot.press(key)
                await pilot.pause()
            await screen_of(pilot, kind)
            before = estops()
            await pilot.press(ESTOP_KEY_ALT)
            await until(pilot, lambda b=before: estops() == b + 1, f"ctrl+e on {kind.__name__}")
            if kind not in (PortScreen, CommandPalette):  # a text field there: space types
                await pilot.press(ESTOP_KEY)
                await until(pilot, lambda b=before: estops() == b + 2, f"space on {kind.__name__}")
            assert isinstance(app.screen, kind), f"ESTOP left {kind.__name__}"


async def test_the_show_screen_binds_only_arming_poses_controls_and_leaving(
    scripted: ScriptedConsole,
) -> None:
    app, calls = _live(scripted)
    async with scripted.run((100, 30)) as pilot:
        await pilot.press("ctrl+g")
        await screen_of(pilot, ShowScreen)
        ignored = {"app.focus_next", "app.focus_previous", "screen.copy_text", "press"}  # Tab
        assert _actions(app) - ignored == {
            "estop", "estop_key", "arm", "disarm", "workshop_pose", "workshop_stop",
            "workshop_key", "leave_show"}  # fmt: skip
        calls.clear()
        for key in ("r", "c", "x", "b", "ctrl+o", "ctrl+r", "m", "ctrl+q", "ctrl+p", "t"):
            await pilot.press(key)
        await pilot.press("2")  # a key it has, after all of them: once it is taken, look
        await until(pilot, lambda: calls == [("go_pose", ("mouth_open",))], "only the pose")
        assert isinstance(app.screen, ShowScreen) and app.is_running


async def test_the_replay_screen_has_none_of_the_live_keys_and_no_live_buttons(
    tmp_path: Path,
) -> None:
    app, replay = _replay_app(tmp_path)
    try:
        async with app.run_test(headless=True, size=SIZE) as pilot:
            await screen_of(pilot, ReplayScreen)
            assert app.session is None
            assert not _actions(app) & LIVE_ONLY, _actions(app) & LIVE_ONLY
            assert not app.query("#arm, #disarm, #ports, #connect, #disconnect, #flush")
            titles = {c.title for c in app.get_system_commands(app.screen)}
            assert not titles & {"Arm", "Disarm", "Ports", "Connect", "Toggle recording"}
            for key in ("a", "z", "c", "x", "b", "ctrl+o", "ctrl+r", "m", "ctrl+g", "2", "s"):
                await pilot.press(key)
            await pilot.press("k")  # a key it has, after all of them: once it is taken, look
            await until(pilot, lambda: replay.paused, "the replay paused by k")
            assert app.screen is app.main, f"a key opened {app.screen}"
            assert not replay.armed and not app.view.armed  # `a` armed nothing
            assert not said(app), said(app)
    finally:
        replay.stop()


@pytest.mark.parametrize("key", ["a", "ctrl+o", "c"])
async def test_a_key_the_replay_lacks_is_not_bound_there_yet_works_live(
    scripted: ScriptedConsole, tmp_path: Path, key: str
) -> None:
    # The same key, two screens: bound on the console, absent from a replay's.
    app, calls = _live(scripted)
    scripted.session.armed = False
    async with scripted.run(SIZE) as pilot:
        assert key in app.screen.active_bindings
        await pilot.press(key)
        if key == "ctrl+o":  # the port dialog, composed (closing it half built raised)
            await screen_of(pilot, PortScreen)
            await shown(pilot, "#use-port")
            await pilot.press("escape")
            await until(pilot, lambda: app.screen is app.main, "the dialog closed")
        else:
            await until(pilot, lambda: calls, f"the session asked by {key}")
    played, replay = _replay_app(tmp_path)
    try:
        async with played.run_test(headless=True, size=SIZE) as pilot:
            await screen_of(pilot, ReplayScreen)
            assert key not in played.screen.active_bindings
    finally:
        replay.stop()


async def test_a_redraw_between_a_slider_move_and_its_target_does_not_undo_the_move(
    scripted: ScriptedConsole,
) -> None:
    # A telemetry redraw shows the session's targets on the sliders. One that ran after a
    # key moved the slider but before the console had its Changed put the slider back to the
    # old target, and the next key moved it from there (seen as a lost `pagedown` under load).
    session = scripted.session
    targets: dict[tuple[str, str], float] = {("A", "0"): 1100}
    session.set_target = lambda m, p, v: targets.__setitem__((m, p), v)  # type: ignore[method-assign]
    session.target = lambda m, p: targets.get((m, p), 1500)  # type: ignore[method-assign]
    app = scripted.make(live=False)
    async with scripted.run(SIZE) as pilot:
        panel = app.query_one(SlidersPanel)
        jaw = panel.slider("A", "0")
        jaw.disabled = False
        jaw._move_to(1900)  # as `end` does: the value, then Changed on its way up
        app.main.sync_sliders(panel)  # a redraw before the screen has it: still 1100
        assert jaw.value == 1100
        await until(pilot, lambda: targets[("A", "0")] == 1900, "the move reached the session")
        await until(pilot, lambda: jaw.value == 1900, "the slider shows the move again")
