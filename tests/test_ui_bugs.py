"""Issue 18's console bugs, one test each (each failed before its fix)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import pytest
from test_ui_support import T0, ScriptedConsole, said, screen_of, script, unstarted_session, until
from textual.command import CommandPalette
from textual.widgets import Input

from creature_tui.protocol import LinkState, LogLevel
from creature_tui.protocol import Log as LogMsg
from creature_tui.session import (
    EstopSent,
    LinkStateChanged,
    MessageReceived,
    Notice,
    SessionError,
)
from creature_tui.session.events import Level
from creature_tui.ui.estop import Banner
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.logview import LogView


def _logs(session: Any, n: int, t: float = T0 + 1, text: str = "line") -> None:
    for i in range(n):
        session.emit(MessageReceived("A", t, LogMsg(i, LogLevel.INFO, f"{text} {i}")))


def _state_text(app: Any) -> str:
    return str(app.query_one("#state-text").render())


async def test_bug1_log_follows_at_80x24_after_the_layout_changes(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run((80, 24), feed=False) as pilot:
        app, session = scripted.app, scripted.session
        log = app.query_one("#log", LogView)
        _logs(session, 40)  # short lines: no horizontal scroll bar yet
        app.refresh_now()
        await until(pilot, lambda: _count(log, "line 39") == 1 and log.max_scroll_y > 0)
        # A line wider than the pane, then a banner: each took a row from the log's view
        # (a scroll bar, the banner), so its end moved away, and follow stopped there.
        _logs(session, 1, T0 + 1.5, "a long line " * 20)
        session.emit(EstopSent(T0 + 1.5, ("A",), "operator (console)"))
        app.refresh_now()
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: log.show_horizontal_scrollbar and banner.region)  # laid out
        _logs(session, 40, T0 + 1.6)
        app.refresh_now()
        await until(pilot, lambda: _count(log, "line 39") == 2, "the second 40 lines")
        await until(pilot, lambda: log.scroll_y == log.max_scroll_y, "the log at its end")
        assert app.query_one(LogPane).follow
        assert log.max_scroll_y > 0


def _count(log: LogView, text: str) -> int:
    return sum(line.endswith(text) for line in log.lines)


async def test_bug3_space_types_in_the_palette_and_ctrl_e_still_stops(
    scripted: ScriptedConsole,
) -> None:
    estops: list[str] = []
    scripted.session.estop = estops.append  # type: ignore[method-assign]
    async with scripted.run(feed=False) as pilot:
        app = scripted.app
        await pilot.press("ctrl+p")
        palette = await screen_of(pilot, CommandPalette)
        await pilot.press(*"save", "space", *"scr")
        await until(pilot, lambda: palette.query_one(Input).value == "save scr")
        assert estops == [] and not app.view.estopped
        await pilot.press("ctrl+e")  # the key that never types: ESTOP, even here
        await until(pilot, lambda: estops == ["operator (console)"] and app.view.estopped)
        assert app.screen.query_one(Input).value == "save scr"


async def test_bug3_space_types_in_the_log_filter_and_stops_once_out_of_it(
    scripted: ScriptedConsole,
) -> None:
    estops: list[str] = []
    scripted.session.estop = estops.append  # type: ignore[method-assign]
    async with scripted.run(feed=False) as pilot:
        app = scripted.app
        app.query_one("#log-filter", Input).focus()
        await pilot.press("a", "space", "b")
        await until(pilot, lambda: app.query_one("#log-filter", Input).value == "a b")
        assert estops == []
        await pilot.press("escape")  # leaves the field
        await until(pilot, lambda: not app.main.typing)
        await pilot.press("space")  # anywhere else, space is ESTOP
        await until(pilot, lambda: estops == ["operator (console)"])


async def test_bug4_a_port_warning_goes_once_the_module_is_ready(scripted: ScriptedConsole) -> None:
    async with scripted.run(feed=False) as pilot:
        app, session = scripted.app, scripted.session
        session.emit(SessionError("A", T0, "module A: no such port /dev/ttyACM0"))
        app.refresh_now()
        assert "no such port" in app.view.problems.get("A", "")
        script(session, t=T0 + 1)
        app.refresh_now()
        await until(pilot, lambda: "no such port" not in _state_text(app))
        assert "A" not in app.view.problems
        assert all("no such port" not in str(s.render()) for s in app.query("#connection *"))


async def test_bug7_an_invalid_filter_is_marked_and_keeps_the_log(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run() as pilot:
        app = scripted.app
        log = app.query_one("#log", LogView)
        await until(pilot, lambda: any("bell" in line for line in log.lines))
        before = list(log.lines)
        field = app.query_one("#log-filter", Input)
        field.value = "bell("
        await until(pilot, lambda: field.has_class("-invalid"))
        assert list(log.lines) == before
        field.value = "bell"
        await until(pilot, lambda: not field.has_class("-invalid") and len(log.lines) == 1)


class _Recorder:
    def __init__(self) -> None:
        self.active = False
        self.path = Path("rec/demo-20261217-080000.jsonl")

    def toggle(self) -> Path:
        self.active = not self.active
        return self.path


async def test_bug8_recording_shows_in_the_state_line_and_the_stop_names_the_file(
    scripted: ScriptedConsole,
) -> None:
    app = scripted.make(recorder=_Recorder())
    async with scripted.run((80, 24), feed=False) as pilot:
        await pilot.press("ctrl+r")
        await until(pilot, lambda: "REC" in _state_text(app))
        await pilot.press("ctrl+r")
        await until(pilot, lambda: "REC" not in _state_text(app))
        note = await until(pilot, lambda: [m for m in said(app) if "stopped" in m])
        assert "demo-20261217-080000.jsonl" in note[-1]


async def test_bug6_a_refused_board_says_what_to_do(scripted: ScriptedConsole) -> None:
    async with scripted.run(feed=False) as pilot:
        app, session = scripted.app, scripted.session
        session.emit(LinkStateChanged("A", T0, LinkState.WAITING_INIT, "port open"))
        text = (
            "module A: this creature needs version 4 hardware (Dynamixel motors), "
            "the board reports version 3; nothing sent"
        )
        session.emit(Notice("A", T0 + 1, Level.ERROR, text, "refused"))
        session.emit(LinkStateChanged("A", T0 + 1, LinkState.WAITING_INIT, text, 3))
        app.refresh_now()
        state = await until(pilot, lambda: "refused" in _state_text(app) and _state_text(app))
        assert "waiting for INIT" not in state
        hint = str(app.query_one("#connection-hint").render())
        assert "version-4 board" in hint and "remove the Dynamixels" in hint


def test_bug2_no_terminal_refuses_at_once_pointing_to_headless(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from creature_tui.ui import run_console

    monkeypatch.setattr("sys.stdin", io.StringIO())  # `creature-tui --demo </dev/null`: no tty
    session = unstarted_session(None)
    status = run_console(session, creature=None, theme=None, settings_dir=tmp_path)
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert "--headless" in err and "\n" not in err
    assert not session.running


async def test_a_focus_message_after_the_console_closed_is_harmless(
    scripted: ScriptedConsole,
) -> None:
    # Found splitting the port-switch test: quitting right after another port was chosen left
    # a focus message that ran on an empty screen stack (IndexError in show_safety).
    async with scripted.run():
        app = scripted.app
        screen = app.main
    assert not app.screen_stack
    screen.on_descendant_focus()  # raised IndexError before the fix
    screen.show_safety()


async def test_a_screenshot_that_cannot_be_written_is_said_and_the_console_runs_on(
    tmp_path: Path, scripted: ScriptedConsole
) -> None:
    app = scripted.make(live=False)
    app.screenshot_dir = tmp_path / "gone"  # started in a folder since removed (or /proc)
    script(scripted.session)
    async with scripted.run((100, 30), feed=False) as pilot:
        await pilot.press("ctrl+s")  # it raised FileNotFoundError: a traceback, status 0
        gone = f"screenshot not saved in {tmp_path / 'gone'}: "
        await until(pilot, lambda: any(m.startswith(gone) for m in said(app)))
        assert app.is_running
        app.screenshot_dir = tmp_path
        await pilot.press("ctrl+s")
        await until(pilot, lambda: list(tmp_path.glob("*.svg")))
