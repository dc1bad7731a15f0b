"""Issue 18's console bugs, one test each (each failed before its fix)."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import pytest
from test_ui_support import T0, demo_creature, make_app, script, unstarted_session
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
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.logview import LogView


def _logs(session: Any, n: int, t: float = T0 + 1, text: str = "line") -> None:
    for i in range(n):
        session.emit(MessageReceived("A", t, LogMsg(i, LogLevel.INFO, f"{text} {i}")))


def _state_text(app: Any) -> str:
    return str(app.query_one("#state-text").render())


async def test_bug1_log_follows_at_80x24_after_the_layout_changes(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(80, 24)) as pilot:
        _logs(session, 40)  # short lines: no horizontal scroll bar yet
        app.refresh_now()
        await pilot.pause()
        await app.workers.wait_for_complete()
        # A line wider than the pane, then a banner: each took a row from the log's view
        # (a scroll bar, the banner), so its end moved away, and follow stopped there.
        _logs(session, 1, T0 + 1.5, "a long line " * 20)
        session.emit(EstopSent(T0 + 1.5, ("A",), "operator (console)"))
        app.refresh_now()
        await pilot.pause()
        await app.workers.wait_for_complete()
        await pilot.pause()
        _logs(session, 40, T0 + 1.6)
        app.refresh_now()
        await pilot.pause()
        await app.workers.wait_for_complete()
        await pilot.pause()
        log = app.query_one("#log", LogView)
        assert app.query_one(LogPane).follow
        assert log.max_scroll_y > 0 and log.scroll_y == log.max_scroll_y


async def test_bug3_space_types_in_the_palette_and_ctrl_e_still_stops(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    estops: list[str] = []
    session.estop = estops.append  # type: ignore[method-assign]
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        await pilot.press("ctrl+p")
        await pilot.pause()
        assert isinstance(app.screen, CommandPalette)
        await pilot.press(*"save", "space", *"scr")
        await pilot.pause()
        assert app.screen.query_one(Input).value == "save scr"
        assert estops == [] and not app.view.estopped
        await pilot.press("ctrl+e")  # the key that never types: ESTOP, even here
        assert estops == ["operator (console)"] and app.view.estopped
        assert app.screen.query_one(Input).value == "save scr"


async def test_bug3_space_types_in_the_log_filter_and_stops_once_out_of_it(
    tmp_path: Path,
) -> None:
    session = unstarted_session(demo_creature())
    estops: list[str] = []
    session.estop = estops.append  # type: ignore[method-assign]
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        app.query_one("#log-filter", Input).focus()
        await pilot.press("a", "space", "b")
        assert app.query_one("#log-filter", Input).value == "a b"
        assert estops == []
        await pilot.press("escape")  # leaves the field
        assert not app.typing
        await pilot.press("space")  # anywhere else, space is ESTOP
        assert estops == ["operator (console)"]


async def test_bug4_a_port_warning_goes_once_the_module_is_ready(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        session.emit(SessionError("A", T0, "module A: no such port /dev/ttyACM0"))
        app.refresh_now()
        await pilot.pause()
        assert "no such port" in app.view.problems.get("A", "")
        script(session, t=T0 + 1)
        app.refresh_now()
        await pilot.pause()
        assert "no such port" not in _state_text(app)
        assert "A" not in app.view.problems
        assert all("no such port" not in str(s.render()) for s in app.query("#connection *"))


async def test_bug7_an_invalid_filter_is_marked_and_keeps_the_log(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        script(session)
        app.refresh_now()
        await pilot.pause()
        log = app.query_one("#log", LogView)
        before = list(log.lines)
        field = app.query_one("#log-filter", Input)
        field.value = "bell("
        await pilot.pause()
        assert field.has_class("-invalid")
        assert list(log.lines) == before
        field.value = "bell"
        await pilot.pause()
        assert not field.has_class("-invalid") and len(log.lines) == 1


class _Recorder:
    def __init__(self) -> None:
        self.active = False
        self.path = Path("rec/demo-20261217-080000.jsonl")

    def toggle(self) -> Path:
        self.active = not self.active
        return self.path


async def test_bug8_recording_shows_in_the_state_line_and_the_stop_names_the_file(
    tmp_path: Path,
) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path, recorder=_Recorder())
    notes: list[str] = []
    app.notify = lambda message, **_: notes.append(str(message))  # type: ignore[method-assign]
    async with app.run_test(headless=True, size=(80, 24)) as pilot:
        await pilot.press("ctrl+r")
        await pilot.pause()
        assert "REC" in _state_text(app)
        await pilot.press("ctrl+r")
        await pilot.pause()
        assert "REC" not in _state_text(app)
        assert "stopped" in notes[-1] and "demo-20261217-080000.jsonl" in notes[-1]


async def test_bug6_a_refused_board_says_what_to_do(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        session.emit(LinkStateChanged("A", T0, LinkState.WAITING_INIT, "port open"))
        text = (
            "module A: this creature needs version 4 hardware (Dynamixel motors), "
            "the board reports version 3; nothing sent"
        )
        session.emit(Notice("A", T0 + 1, Level.ERROR, text, "refused"))
        session.emit(LinkStateChanged("A", T0 + 1, LinkState.WAITING_INIT, text, 3))
        app.refresh_now()
        await pilot.pause()
        state = _state_text(app)
        assert "refused" in state and "waiting for INIT" not in state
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


async def test_a_focus_message_after_the_console_closed_is_harmless(tmp_path: Path) -> None:
    # Found splitting the port-switch test: quitting right after another port was chosen left
    # a focus message that ran on an empty screen stack (IndexError in show_safety).
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        script(session)
        await pilot.pause()
    assert not app.screen_stack
    app.on_descendant_focus()  # raised IndexError before the fix
    app.show_safety()


async def test_a_screenshot_that_cannot_be_written_is_said_and_the_console_runs_on(
    tmp_path: Path,
) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path, live=False)
    app.screenshot_dir = tmp_path / "gone"  # started in a folder since removed (or /proc)
    script(session)
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        await pilot.press("ctrl+s")  # it raised FileNotFoundError: a traceback, status 0
        await pilot.pause()
        said = [n.message for n in app._notifications]
        assert any(m.startswith(f"screenshot not saved in {tmp_path / 'gone'}: ") for m in said)
        assert app.is_running
        app.screenshot_dir = tmp_path
        await pilot.press("ctrl+s")
        await pilot.pause()
    assert list(tmp_path.glob("*.svg"))
