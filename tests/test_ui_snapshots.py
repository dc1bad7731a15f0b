"""Snapshots of the main screen, from a fixed event script and a fixed clock (no live data)."""

from __future__ import annotations

from pathlib import Path

from test_ui_support import T0, demo_creature, make_app, script, unstarted_session
from textual.pilot import Pilot
from textual.widgets import Input

from creature_tui.protocol import LinkState
from creature_tui.session import EstopSent, LinkStateChanged
from creature_tui.ui.app import CreatureApp


def _scripted(tmp_path: Path, theme: str = "creature-dark", estop: bool = False) -> CreatureApp:
    session = unstarted_session(demo_creature())
    # live=False: no refresh timers; the picture is exactly the script's.
    app = make_app(session, tmp_path, theme=theme, live=False)
    script(session)  # after the app exists: its bridge subscribes when it is built
    if estop:
        session.emit(EstopSent(T0 + 1.5, ("A",), "operator (console)"))
        session.emit(LinkStateChanged("A", T0 + 1.5, LinkState.ESTOPPED, "ESTOP sent"))
    return app


async def _settle(pilot: Pilot[int]) -> None:
    app = pilot.app
    assert isinstance(app, CreatureApp)
    for field in app.query(Input):
        field.cursor_blink = False
    app.refresh_now()
    await pilot.pause()
    app.refresh_now()  # rows mounted by the first refresh get their graphs
    await pilot.pause()
    await app.workers.wait_for_complete()  # the Log measures its lines in a worker
    await pilot.pause()


def test_main_screen_120x40(snap_compare, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    assert snap_compare(_scripted(tmp_path), terminal_size=(120, 40), run_before=_settle)


def test_main_screen_80x24(snap_compare, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    assert snap_compare(_scripted(tmp_path), terminal_size=(80, 24), run_before=_settle)


def test_estop_banner_high_contrast(snap_compare, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    app = _scripted(tmp_path, theme="creature-contrast", estop=True)
    assert snap_compare(app, terminal_size=(120, 40), run_before=_settle)
