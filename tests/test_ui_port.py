"""The port dialog's answer is one `set_port` on the console's one session: after it, the
module is READY on the new port, frames go there only, and every listener (capture, recorder,
watchdog, the console's bridge) goes on hearing the same session. Simulated boards on ptys."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import BoardPeer
from test_session_live import Events, pos_of
from test_ui_support import make_app, running, said, screen_of, shown, until
from textual.widgets import Input, Select

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.protocol import LinkState
from creature_tui.record.control import RecordingControl
from creature_tui.safety.handle import install_safety
from creature_tui.session import Notice, Session, SessionOptions
from creature_tui.sim import SimOptions
from creature_tui.ui.connection import PortScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.sliders import SlidersPanel

SIZE = (120, 40)
BOARD = SimOptions(init_delay=0.05, bsense_period=0.1)


def _creature_in(folder: Path) -> Any:
    """The demo creature and its animation files, copied where a capture may be saved."""
    demo = demo_creature_path()
    for path in demo.parent.glob(f"{demo.stem}.*"):
        (folder / path.name).write_text(path.read_text())
    return load_creature(folder / demo.name)


@pytest.mark.usefixtures("no_leaks")
async def test_a_new_port_keeps_the_one_session_and_everyone_on_it(
    tmp_path: Path, board_factory: Callable[..., BoardPeer]
) -> None:
    old, new = board_factory("pty", BOARD), board_factory("pty", BOARD)
    creature = _creature_in(tmp_path)
    session = Session(creature, {"A": old.url}, SessionOptions(mode="process"))
    events = Events()
    session.subscribe(events)
    watchdog = install_safety(session)
    recorder = RecordingControl(session, directory=tmp_path)
    app = make_app(session, tmp_path, watchdog=watchdog, recorder=recorder, clock=time.monotonic)
    try:
        async with running(session, app, SIZE) as pilot:
            await until(pilot, lambda: events.states().count(LinkState.READY) == 1)
            recorder.start(tmp_path / "run.jsonl")
            await pilot.press("m", "m")  # a capture made before the switch (nothing moved)
            await until(pilot, lambda: any(m.startswith("capture stopped") for m in said(app)))
            await pilot.press("ctrl+o")
            dialog = await screen_of(pilot, PortScreen)
            dialog.query_one("#module-choice", Select).value = "A"
            dialog.query_one("#port-url", Input).value = new.url
            assert await pilot.click(await shown(pilot, "#use-port"))
            await until(pilot, lambda: events.states().count(LinkState.READY) == 2, timeout=10)
            moved = next(n for n in events.of(Notice) if n.kind == "port-changed")
            assert app.session is session and app.main.ports() == {"A": new.url}

            # The bridge: the console's log says so, its state follows the new board.
            log = app.query_one(LogPane)
            await until(pilot, lambda: any(new.url in line.text for line in log.lines))
            jaw = app.query_one(SlidersPanel).slider("A", "0")
            await until(pilot, lambda: not jaw.disabled)
            heard = len(old.lines())

            # Capture: moves made after the switch are what it records.
            await pilot.press("a")
            await until(pilot, lambda: session.armed and app.view.armed)
            await pilot.press("m")
            await until(pilot, lambda: sum(m.startswith("capturing") for m in said(app)) == 2)
            jaw.focus()
            await until(pilot, lambda: jaw.has_focus)  # focus comes later: a busy host lags it
            await pilot.press("end")
            await until(pilot, lambda: session.targets()[("A", "0")] == 1900)  # the jaw's max
            await until(pilot, lambda: any(pos_of(p).get("0") == 1900 for p in new.lines(b"POS")))
            await pilot.press("m")
            await until(pilot, lambda: any(m.startswith("captured ") for m in said(app)))
            saved = list(tmp_path.glob("demo-creature.capture-*.anim.yaml"))
            assert len(saved) == 1
            keys = yaml.safe_load(saved[0].read_text())["keyframes"]
            assert keys[-1]["jaw"] == 1900

            # The watchdog: readings from the new board, after the switch.
            def fresh() -> bool:
                return any(r.module == "A" and r.value is not None and r.t > moved.t
                           for r in watchdog.readings())  # fmt: skip

            await until(pilot, fresh)
            # Frames went to the new port only.
            assert len(old.lines()) == heard
            assert not any(pos_of(p).get("0") == 1900 for p in old.lines(b"POS"))
    finally:
        recorder.close()
    # The recorder: the same recording holds the switch and the new board's handshake.
    text = (tmp_path / "run.jsonl").read_text()
    assert text.index("port-changed") < text.rindex("READY")
