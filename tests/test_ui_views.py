"""The console's views and its ESTOP story: motors key, graphs, STATS, ports, power cycle."""

from __future__ import annotations

from pathlib import Path

from test_ui_support import (
    T0,
    ScriptedConsole,
    demo_creature,
    make_app,
    said,
    screen_of,
    shown,
    unstarted_session,
    until,
)
from textual.widgets import OptionList

from creature_tui.protocol import LinkState
from creature_tui.session import EstopSent, LinkStateChanged
from creature_tui.ui.connection import PortScreen
from creature_tui.ui.estop import BACK_TEXT, HALTED_TEXT, POWER_CYCLE, Banner, StateLine
from creature_tui.ui.plot import GraphScreen
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import MotorsHeader

SIZE = (120, 40)


async def test_bug11_v_goes_to_the_motors_and_tab_starts_there(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE) as pilot:
        app = scripted.app
        first = app.query(MotorSlider).first()
        await until(pilot, lambda: not first.disabled)  # READY drawn: the motors take focus
        await pilot.press("tab")  # from nowhere: the first motor, not a button
        await until(pilot, lambda: app.focused is first)
        await pilot.press("tab")
        await until(pilot, lambda: app.focused is list(app.query(MotorSlider))[1])
        app.set_focus(None)
        await pilot.press("v")
        await until(pilot, lambda: app.focused is first)


async def test_bug12_the_header_explains_the_default_mark(tmp_path: Path) -> None:
    for size in ((80, 24), (200, 55)):
        session = unstarted_session(demo_creature())
        app = make_app(session, tmp_path)
        async with app.run_test(headless=True, size=size) as pilot:
            header = app.query_one(MotorsHeader)
            await until(pilot, lambda: "default" in str(header.render()), f"the header at {size}")  # noqa: B023
            assert "┼" in str(header.render()), size
            assert "60 s" in str(header.render()), size  # the graph's time span


async def test_graph_view_plots_a_chosen_series_on_its_scale(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE) as pilot:
        app = scripted.app
        await pilot.press("g")
        screen = await screen_of(pilot, GraphScreen)
        titles = [s.title for s in screen.series]
        assert titles[0] == "Jaw" and "A board temp" in titles
        assert "Neck Pan load" in titles and "A MP_IN power" in titles
        load = screen.series[titles.index("Neck Pan load")]
        assert (load.scale.low, load.scale.high, load.scale.warning, load.scale.limit) == (
            0, 100, 80, 95)  # fmt: skip
        options = screen.query_one(OptionList)
        assert options.option_count == len(titles)
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, GraphScreen))


async def test_ports_dialog_opens_and_closes(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app = scripted.app
        await pilot.press("ctrl+o")
        await screen_of(pilot, PortScreen)
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, PortScreen))


async def test_after_estop_the_board_must_be_power_cycled_then_re_armed(
    scripted: ScriptedConsole,
) -> None:
    session = scripted.session
    cycles: list[str | None] = []
    session.power_cycle_simulated = lambda module=None: cycles.append(module)  # type: ignore[attr-defined]
    async with scripted.run(SIZE) as pilot:  # sim:// ports: the demo
        app = scripted.app
        assert app.demo
        session.emit(EstopSent(T0 + 1.5, ("A",), "operator (console)"))
        session.emit(LinkStateChanged("A", T0 + 1.5, LinkState.ESTOPPED, "ESTOP sent"))
        app.refresh_now()
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: HALTED_TEXT in banner.text)
        assert "re-arm to reconnect" not in banner.text
        assert HALTED_TEXT in str(app.query_one("#connection-hint").render())
        assert not app.query_one(StateLine).has_class("-rearm")  # re-arm is not offered
        await pilot.press("r")
        await until(pilot, lambda: HALTED_TEXT in said(app))  # refused: the board is halted
        assert app.view.estopped
        titles = {c.title for c in app.get_system_commands(app.screen)}
        assert POWER_CYCLE in titles
        assert await pilot.click(await shown(pilot, "#power-cycle"))
        await until(pilot, lambda: cycles == [None])
        # The board comes back through the handshake: re-arm is offered, nothing armed.
        for state in (LinkState.WAITING_INIT, LinkState.CONFIGURING, LinkState.READY):
            session.emit(LinkStateChanged("A", T0 + 3, state, "power cycle"))
        app.refresh_now()
        await until(pilot, lambda: BACK_TEXT in banner.text)
        assert app.query_one(StateLine).has_class("-rearm")
        assert not app.view.armed
        await pilot.press("r")
        await until(pilot, lambda: not app.view.estopped and not banner.shown)


async def test_no_power_cycle_outside_the_demo(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path, demo=False)
    async with app.run_test(headless=True, size=SIZE):
        titles = {c.title for c in app.get_system_commands(app.screen)}
        assert POWER_CYCLE not in titles
        assert not app.query("#power-cycle")
