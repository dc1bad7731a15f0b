"""run_console: what the command line gets back when a port cannot be opened."""

from __future__ import annotations

from pathlib import Path

import pytest

from creature_tui.session import Session, SessionOptions
from creature_tui.ui import run_console


@pytest.fixture(autouse=True)
def _a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    # These start the console as a terminal would; with no terminal it refuses at once.
    monkeypatch.setattr("creature_tui.ui.has_terminal", lambda: True)


def test_a_missing_port_is_one_line_on_stderr_and_status_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = str(tmp_path / "ttyACM-nothing-here")
    session = Session(None, {"A": missing}, SessionOptions(mode="thread", open_timeout=3.0))
    status = run_console(session, creature=None, theme=None, settings_dir=tmp_path)
    assert status == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("creature-tui: ") and missing in err and "\n" not in err
    assert not session.running


def test_a_missing_port_with_the_engine_in_a_child_is_one_line_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The console's own mode: the child spawns while Textual imports, the error still wins.
    missing = str(tmp_path / "ttyACM-gone")
    session = Session(None, {"A": missing}, SessionOptions(mode="process", open_timeout=10.0))
    status = run_console(session, creature=None, theme=None, settings_dir=tmp_path)
    assert status == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("creature-tui: ") and missing in err and "\n" not in err
    assert not session.running


def test_the_bridge_wakes_the_console_on_a_link_change_only() -> None:
    # The console redraws READY from this call instead of waiting for its table tick.
    from creature_tui.protocol import LinkState
    from creature_tui.session import LinkStateChanged, Notice
    from creature_tui.session.events import Level
    from creature_tui.ui.bridge import Bridge

    bridge, woken = Bridge(), []
    bridge.on_link = lambda: woken.append(len(bridge.drain().events))
    bridge.on_event(Notice(None, 1.0, Level.DEBUG, "hello"))
    assert woken == []
    bridge.on_event(LinkStateChanged("A", 2.0, LinkState.READY, ""))
    assert woken == [2]  # queued before the call: the drain it triggers sees it


def test_the_console_runs_with_its_collector_thresholds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Full collections under a flood are what a key press (ESTOP) waits for: the console's
    # process collects its middle generation less often (creature_tui.ui.GC_THRESHOLDS).
    import gc

    from creature_tui import ui

    seen: list[tuple[int, int, int]] = []

    class App:
        session = Session(None, {"A": str(tmp_path / "none")}, SessionOptions(mode="thread"))

        def run(self) -> int:
            seen.append(gc.get_threshold())
            return 0

    monkeypatch.setattr(ui, "_make_app", lambda *a, **k: App())
    before = gc.get_threshold()
    try:
        session = App.session
        session.running = True  # as if started: no engine here
        assert run_console(session, creature=None, theme=None, settings_dir=tmp_path) == 0
    finally:
        gc.set_threshold(*before)
    assert seen == [ui.GC_THRESHOLDS]


def test_a_console_that_ends_in_an_error_gives_status_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Textual shows the traceback it caught, returns None from run() and sets return_code 1.
    from creature_tui import ui

    class Crashed:
        session = Session(None, {"A": str(tmp_path / "none")}, SessionOptions(mode="thread"))
        return_code = 1

        def run(self) -> None:
            return None

    monkeypatch.setattr(ui, "_make_app", lambda *a, **k: Crashed())
    Crashed.session.running = True  # as if started: no engine here
    assert run_console(Crashed.session, creature=None, theme=None, settings_dir=tmp_path) == 1
