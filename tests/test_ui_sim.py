"""The whole console against the simulator on a real pty (session in thread mode)."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import wait_until
from test_session_live import Events
from test_ui_support import (
    SIM_URL,
    demo_creature,
    make_app,
    running,
    said,
    screen_of,
    shown,
    sim_session,
    until,
)
from textual.widgets import Input, Select

from creature_tui.record import ReplaySession
from creature_tui.record.control import RecordingControl
from creature_tui.session import Notice, Session, SessionOptions
from creature_tui.ui.board import BoardBlock
from creature_tui.ui.connection import ALL, ConnectionPanel, ModuleTable, PortScreen
from creature_tui.ui.estop import Banner
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import SlidersPanel

SIZE = (120, 40)
# The board's first reading comes a tenth of a second in, not the firmware's second: the
# tests that wait for one do not test that period.
FAST_BSENSE = SIM_URL + "&bsense-period=0.1"


def _state(app, module: str = "A") -> str:  # type: ignore[no-untyped-def]
    return app.session.telemetry.snapshot(module).state


async def _ready_and_armed(app, session, pilot) -> MotorSlider:  # type: ignore[no-untyped-def]
    """Wait for READY, arm with `a`; returns the jaw's slider (enabled)."""
    await until(pilot, lambda: _state(app) == "READY")
    jaw = app.query_one(SlidersPanel).slider("A", "0")
    await until(pilot, lambda: not jaw.disabled)
    await pilot.press("a")
    await until(pilot, lambda: session.armed and app.view.armed)
    return jaw


async def test_arm_move_and_ctrl_e_estops_while_typing(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path, clock=__import__("time").monotonic)
    async with running(session, app, SIZE) as pilot:
        jaw = await _ready_and_armed(app, session, pilot)
        jaw.focus()
        await pilot.press("end")
        await until(pilot, lambda: session.target("A", "0") == 1900)  # the jaw's max
        await pilot.press("pagedown")
        # failed twice in three runs beside two busy processes: say what the console had then
        await until(
            pilot,
            lambda: session.target("A", "0") == 1820,
            lambda: (
                f"the jaw at 1820 after pagedown: target {session.target('A', '0')}, slider "
                f"{jaw.value}, focus {app.focused}, armed {session.armed}, state {_state(app)}"
            ),
        )
        # ESTOP wins while typing in the filter field: ctrl+e (space types there).
        app.query_one("#log-filter", Input).focus()
        await pilot.press("space", "ctrl+e")
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: banner.shown)
        await until(pilot, lambda: app.query_one("#log-filter", Input).value == " ")
        await until(pilot, lambda: _state(app) == "ESTOP" and not session.armed)
        app.refresh_now()
        assert all(s.disabled for s in app.query(MotorSlider))
        assert "power-cycle it" in banner.text
        # after an ESTOP every target is back at its default, and the sliders show it
        await until(pilot, lambda: session.target("A", "0") == 1100)
        app.refresh_now()
        assert jaw.value == 1100
        await pilot.press("ctrl+q")  # quitting from a halted board is a clean exit
        await until(pilot, lambda: not session.running)
    assert app.return_code == 0


async def test_after_estop_arm_and_rearm_are_refused_until_a_power_cycle(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path, clock=__import__("time").monotonic)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: _state(app) == "READY")
        await pilot.press("ctrl+e")
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: _state(app) == "ESTOP" and not session.armed)
        app.refresh_now()
        app.set_focus(None)
        await pilot.press("a", "r")  # both refused: the board is halted
        await until(pilot, lambda: len([m for m in said(app) if "power-cycle" in m]) == 2)
        assert not session.armed and _state(app) == "ESTOP" and banner.shown
        assert await pilot.click(await shown(pilot, "#power-cycle"))  # the demo's banner button
        await until(pilot, lambda: _state(app) == "READY")
        app.refresh_now()
        await until(pilot, lambda: "re-arm" in banner.text)
        assert not session.armed


async def test_after_a_power_cycle_r_rearms_then_a_arms_and_z_disarms(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path, clock=__import__("time").monotonic)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: _state(app) == "READY")
        session.estop("test")
        await until(pilot, lambda: _state(app) == "ESTOP")
        app.main.action_power_cycle()
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: _state(app) == "READY")
        app.refresh_now()
        await until(pilot, lambda: "re-arm" in banner.text)
        jaw = app.query_one(SlidersPanel).slider("A", "0")
        app.set_focus(None)
        await pilot.press("r")
        await until(pilot, lambda: not jaw.disabled)
        await until(pilot, lambda: not banner.shown)
        await pilot.press("a")
        await until(pilot, lambda: session.armed)
        await pilot.press("z")
        await until(pilot, lambda: not session.armed and not app.view.armed)


async def test_flush_disconnect_and_connect_by_button_and_key(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: _state(app) == "READY")
        before = session.telemetry.snapshot("A").lines_out
        await pilot.press("b")
        await until(pilot, lambda: session.telemetry.snapshot("A").lines_out > before)
        await pilot.press("x")
        await until(pilot, lambda: _state(app) == "disconnected")
        app.refresh_now()  # not READY: the panel's buttons are back
        connect = await shown(pilot, "#connect")
        before = session.telemetry.snapshot("A").lines_out
        assert await pilot.click(connect)
        await until(pilot, lambda: _state(app) == "READY")
        await until(pilot, lambda: session.telemetry.snapshot("A").lines_out > before)
        await pilot.press("x")
        await until(pilot, lambda: _state(app) == "disconnected")
        await pilot.press("c")
        await until(pilot, lambda: _state(app) == "READY")


async def test_the_estop_button_then_a_power_cycle_and_the_rearm_button(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: _state(app) == "READY")
        assert await pilot.click(await shown(pilot, "#estop"))
        await until(pilot, lambda: _state(app) == "ESTOP")
        app.main.action_power_cycle()
        await until(pilot, lambda: _state(app) == "READY")
        app.refresh_now()
        assert await pilot.click(await shown(pilot, "#rearm"))
        await until(pilot, lambda: not app.view.estopped)
        assert not session.armed  # re-arm clears the stop; arming is the operator's next step


async def test_the_arm_and_disarm_buttons(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    app = make_app(session, tmp_path)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: _state(app) == "READY")
        assert await pilot.click(await shown(pilot, "#arm"))
        await until(pilot, lambda: session.armed)
        assert await pilot.click(await shown(pilot, "#disarm"))
        await until(pilot, lambda: not session.armed)


async def test_no_creature_and_choosing_another_port(tmp_path: Path) -> None:
    session = sim_session(None, FAST_BSENSE)
    events = Events()
    session.subscribe(events)
    app = make_app(session, tmp_path)
    async with running(session, app, SIZE) as pilot:
        # Without a creature file the board waits for a CONFIG, yet telemetry flows.
        await until(pilot, lambda: app.session.telemetry.snapshot("A").board is not None)
        assert _state(app) == "waiting for INIT"
        other = "sim://?board-version=3&seed=2&bsense-period=0.1"
        await pilot.press("ctrl+o")  # the port dialog
        dialog = await screen_of(pilot, PortScreen)
        dialog.query_one("#port-url", Input).value = other
        assert await pilot.click(await shown(pilot, "#use-port"))
        await until(pilot, lambda: app.main.ports() == {"A": other})
        assert app.session is session
        await until(pilot, lambda: any(n.kind == "port-changed" for n in events.of(Notice)))
        moved = next(n for n in events.of(Notice) if n.kind == "port-changed").t
        # the old port closed with that notice: a reading after it is the new board's
        seen = session.telemetry.snapshot
        await until(pilot, lambda: seen("A").last_seen.get("BoardSensors", 0.0) > moved)
        assert session.running
        app.refresh_now()
        assert app.query_one(ConnectionPanel).ports == {"A": other}


async def test_palette_help_screenshot_and_recording(tmp_path: Path) -> None:
    session = sim_session(demo_creature())
    recorder = RecordingControl(session, directory=tmp_path)
    app = make_app(session, tmp_path, recorder=recorder)
    app.screenshot_dir = tmp_path
    session.start()
    try:
        async with app.run_test(headless=True, size=SIZE) as pilot:
            titles = {c.title for c in app.get_system_commands(app.screen)}
            for title in ("ESTOP", "Arm", "Disarm", "Re-arm after ESTOP", "Connect",
                          "Disconnect", "Flush", "Theme", "Save screenshot",
                          "Toggle recording", "Help"):  # fmt: skip
                assert title in titles, title
            await pilot.press("question_mark")
            await until(pilot, lambda: isinstance(app.screen, HelpScreen))
            app.refresh_now()  # the console still refreshes under the help screen
            await pilot.press("escape")
            await until(pilot, lambda: not isinstance(app.screen, HelpScreen))
            app.action_screenshot()
            assert list(tmp_path.glob("*.svg"))
            await pilot.press("ctrl+r")
            await until(pilot, lambda: recorder.active)
            await until(pilot, lambda: _state(app) == "READY")
            await pilot.press("ctrl+r")
            await until(pilot, lambda: not recorder.active)
            assert list(tmp_path.glob("*.jsonl")) or [p for p in tmp_path.iterdir() if p.is_file()]
    finally:
        session.stop()
        recorder.close()


async def test_recording_without_a_recorder_says_so(tmp_path: Path) -> None:
    session = sim_session(None)
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await pilot.press("ctrl+r")
        await until(pilot, lambda: any("not available" in m for m in said(app)))
    session.stop()


async def test_a_replay_plays_into_the_console_with_the_motors_locked(tmp_path: Path) -> None:
    live = sim_session(demo_creature(), FAST_BSENSE)
    recorder = RecordingControl(live, directory=tmp_path)
    live.start()
    try:
        path = recorder.start(tmp_path / "run.jsonl")
        wait_until(lambda: live.telemetry.snapshot("A").board is not None)  # no app yet
        wait_until(lambda: live.telemetry.snapshot("A").state == "READY")
    finally:
        recorder.stop()
        live.stop()
    replay = ReplaySession(path, speed=0, creature=demo_creature())
    app = make_app(None, tmp_path, replay=replay)
    replay.start()
    try:
        async with app.run_test(headless=True, size=SIZE) as pilot:
            await until(pilot, lambda: replay.telemetry.snapshot("A").board is not None)
            app.refresh_now()
            await until(pilot, lambda: "temp" in app.query_one(BoardBlock).rows["A"])
            assert all(s.disabled for s in app.query(MotorSlider))
            assert "REPLAY" in str(app.query_one("#state-text").render())
            await pilot.press("ctrl+o")  # a replay has no ports: no port dialog
            await pilot.pause()
            assert app.screen is app.main and not app.query("#ports, #connect")
            assert app.session is None
    finally:
        replay.stop()


async def test_two_modules_connect_and_disconnect_one_or_all(tmp_path: Path) -> None:
    ports = {
        "A": "sim://?board-version=4&seed=1&init-delay=0.05",
        "B": "sim://?board-version=3&seed=2&init-delay=0.05",
    }
    session = Session(None, ports, SessionOptions(mode="thread"))
    app = make_app(session, tmp_path)
    async with running(session, app, SIZE) as pilot:
        await until(pilot, lambda: {_state(app, m) for m in "AB"} == {"waiting for INIT"})
        panel = app.query_one(ConnectionPanel)
        assert panel.chosen_module is None  # every module
        panel.chosen_module = "B"
        await pilot.press("x")
        await until(pilot, lambda: _state(app, "B") == "disconnected")
        assert _state(app, "A") == "waiting for INIT"
        await pilot.press("ctrl+o")
        dialog = await screen_of(pilot, PortScreen)
        choice = dialog.query_one("#module-choice", Select)
        assert choice.value == "B"
        choice.value = ALL
        dialog.query_one("#port-url", Input).value = "sim://?seed=5"
        # a port needs one module: refused, with a notice
        assert await pilot.click(await shown(pilot, "#use-port"))
        await until(pilot, lambda: any("choose the module" in m for m in said(app)))
        assert app.session is session
        await pilot.press("escape")
        await pilot.press("c")
        await until(pilot, lambda: _state(app, "B") == "waiting for INIT")
        app.refresh_now()
        table = app.query_one(ModuleTable)
        assert [table.get_row(m)[:2] for m in "AB"] == [(m, "waiting for INIT") for m in "AB"]


def test_the_console_s_tests_are_leak_checked(request: pytest.FixtureRequest) -> None:
    # The console starts boards and engines as the session does: the check covers it too.
    assert "no_leaks" in request.fixturenames
