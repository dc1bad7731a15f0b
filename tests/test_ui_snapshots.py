"""Snapshots of the main screen at the four designed sizes, from a fixed event script and clock."""

from __future__ import annotations

import pytest
from test_ui_support import T0, ScriptedConsole, script, until
from textual.pilot import Pilot
from textual.widgets import Input

from creature_tui.protocol import LinkState
from creature_tui.session import EstopSent, LinkStateChanged
from creature_tui.ui.app import CreatureApp

SIZES = [(80, 24), (100, 30), (120, 40), (200, 55)]  # a laptop, a projector, two desks


def _scripted(
    scripted: ScriptedConsole, theme: str = "creature-dark", estop: bool = False
) -> CreatureApp:
    session = scripted.session
    # live=False: no refresh timers; the picture is exactly the script's.
    app = scripted.make(theme=theme, live=False)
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
    paints = [0]
    display = app._display

    def counted(*args: object) -> None:
        paints[0] += 1
        display(*args)  # type: ignore[arg-type]

    app._display = counted  # type: ignore[method-assign]

    async def painted() -> None:
        app.screen.refresh()
        before = paints[0]
        await until(pilot, lambda: paints[0] > before, "the screen painted again")

    for _ in range(3):  # rows and graphs get their widths from the first layout
        app.refresh_now()
        await painted()
    await app.workers.wait_for_complete()  # the Log measures its lines in a worker
    await painted()


@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
def test_main_screen_dark(snap_compare, scripted: ScriptedConsole, size: tuple[int, int]) -> None:  # type: ignore[no-untyped-def]
    assert snap_compare(_scripted(scripted), terminal_size=size, run_before=_settle)


def test_estop_banner_high_contrast_100x30(snap_compare, scripted: ScriptedConsole) -> None:  # type: ignore[no-untyped-def]
    app = _scripted(scripted, theme="creature-contrast", estop=True)
    assert snap_compare(app, terminal_size=(100, 30), run_before=_settle)
