"""run_console: what the command line gets back when a port cannot be opened."""

from __future__ import annotations

from pathlib import Path

import pytest

from creature_tui.session import Session, SessionOptions
from creature_tui.ui import run_console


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
