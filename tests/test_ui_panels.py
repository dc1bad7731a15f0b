"""Pilot tests of each panel, fed a fixed event script through the session's own listeners."""

from __future__ import annotations

import gc

import pytest
from test_ui_support import T0, ScriptedConsole, demo_creature, dsense, screen_of, script, until
from textual.command import CommandPalette
from textual.widgets import Input, Select

from creature_tui.protocol import (
    BoardSensors,
    DynamixelReading,
    DynamixelSensors,
    LinkState,
    LogLevel,
    Stats,
)
from creature_tui.protocol import Log as LogMsg
from creature_tui.safety.handle import install_safety
from creature_tui.session import (
    ArmedChanged,
    EstopSent,
    LinkStateChanged,
    MessageReceived,
    ModuleLost,
    SafetyAlert,
    StaleChanged,
)
from creature_tui.ui.board import BoardBlock
from creature_tui.ui.connection import ModuleTable
from creature_tui.ui.estop import Banner
from creature_tui.ui.graph import bars
from creature_tui.ui.health import HealthStrip
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.logview import LogView
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import NO_CREATURE, SlidersPanel
from creature_tui.ui.stats import StatsScreen, StatsTable

SIZE = (120, 40)


def _level(app, module: str, key: str) -> str:  # type: ignore[no-untyped-def]
    return app.query_one(BoardBlock).level(module, key)


def _extra(app, wire_pin: str) -> tuple[str, str]:  # type: ignore[no-untyped-def]
    return app.query_one(SlidersPanel).slider("A", wire_pin).extra


async def test_one_scripted_second_fills_connection_dashboard_and_stats(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run(SIZE) as pilot:
        app, session = scripted.app, scripted.session
        # Connection: state, version, PING round trip, line counts.
        table = app.query_one(ModuleTable)
        row = list(table.get_row("A"))
        assert row[:3] == ["A", "READY", "4"]
        assert row[3].startswith("4 ")  # last PING round trip, ms
        # Board: the temperature and every rail, each graph on its stated scale.
        board = app.query_one(BoardBlock)
        for key in ("temp", "rail-VBUS", "rail-MP_IN", "rail-3V3"):
            assert _level(app, "A", key) == "ok", key
        assert list(board.rows["A"]) == ["temp", "rail-VBUS", "rail-MP_IN", "rail-3V3"]
        mp_in = board.rows["A"]["rail-MP_IN"]
        assert "3.6W" in mp_in.text and mp_in.scale.label() == "0\u201330 W"
        assert board.rows["A"]["rail-VBUS"].scale.label() == "4.5\u20135.5 V"  # nominal ± 10 %
        assert max(v for v in board.cells["A"]["rail-MP_IN"] if v is not None) == 3.6
        # Motors: named as the creature names them; sensed only where the board reports it.
        jaw, neck = (
            app.query_one(SlidersPanel).slider("A", "0"),
            app.query_one(SlidersPanel).slider("A", "D1"),
        )
        assert jaw.sensed == 1100.0 and neck.sensed == 2048.0
        assert app.query_one(SlidersPanel).slider("A", "2").sensed is None  # no M2 in MSENSE
        assert neck.extra[0] == " 95°F  11%"  # the last DSENSE: 95 °F, load 110 of 1000
        assert neck.graph.strip()  # its sensed position over the last minute
        # STATS, one key away: every counter, unknown names too, the change, the trouble mark.
        await pilot.press("t")
        stats = (await screen_of(pilot, StatsScreen)).query_one(StatsTable)
        await until(
            pilot, lambda: _cells(stats).keys() == {"HEAP_FREE", "CHKFAIL", "TEMP", "NEW_ONE"}
        )
        cells = _cells(stats)
        assert cells["HEAP_FREE"][2:] == ["990", "-10", ""]
        assert cells["CHKFAIL"][2:] == ["2", "+2", "⚠ moved"]
        assert cells["NEW_ONE"][2:4] == ["7", ""]  # no earlier report: no change to show
        assert stats.trouble() == ["A:CHKFAIL"]
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, StatsScreen))
        session.emit(ModuleLost("A", T0 + 3, True, 3.0))
        app.refresh_now()
        assert table.get_row("A")[1] == "lost"


def _cells(stats: StatsTable) -> dict[str, list[str]]:
    """The STATS table by counter name: each row's cells as text."""
    return {str(stats.get_row(k)[1]): [str(c) for c in stats.get_row(k)] for k in stats.rows}


async def test_stats_after_a_board_reset_say_reset_not_a_negative_change(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app, session = scripted.app, scripted.session
        session.emit(MessageReceived("A", T0, Stats({"USB_CRECV": 20125, "CHKFAIL": 3})))
        session.emit(MessageReceived("A", T0 + 20, Stats({"USB_CRECV": 100, "CHKFAIL": 0})))
        app.refresh_now()
        await pilot.press("t")
        stats = (await screen_of(pilot, StatsScreen)).query_one(StatsTable)
        await until(pilot, lambda: {"USB_CRECV", "CHKFAIL"} <= _cells(stats).keys())
        cells = _cells(stats)
        assert cells["USB_CRECV"][2:4] == ["100", "reset"], "not -20025"
        assert cells["CHKFAIL"][3] == "reset"


async def test_the_strip_and_the_stats_screen_mark_the_same_trouble(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app, session = scripted.app, scripted.session
        for t, crc in ((T0, 1), (T0 + 20, 4)):  # two STATS: DXL_CRC moved by 3
            session.emit(MessageReceived("A", t, Stats({"DXL_CRC": crc, "DXL_TO": 0})))
        app.refresh_now()
        strip = app.query_one(HealthStrip)
        assert strip.values["DXL_CRC"] == ("4", True)  # a Dynamixel bus CRC error is trouble
        assert strip.values["DXL_TO"] == ("0", False)
        await pilot.press("t")
        stats = (await screen_of(pilot, StatsScreen)).query_one(StatsTable)
        await until(pilot, lambda: "DXL_CRC" in _cells(stats))
        assert stats.trouble() == ["A:DXL_CRC"]


async def test_thresholds_colour_and_offline_servos(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE):
        app, session = scripted.app, scripted.session
        hot = BoardSensors(185.0, {"MP_IN": (7.4, 4.1, 31.0)})
        session.emit(MessageReceived("A", T0 + 1.9, hot))
        session.emit(MessageReceived("A", T0 + 1.9, dsense(145.0, 960)))
        app.refresh_now()  # drawn at once: the levels and cells below are set by it
        assert _level(app, "A", "temp") == "warning"  # 185 °F: over 180, under 200
        assert _level(app, "A", "rail-MP_IN") == "limit"  # 31 W: over the 30 W limit
        assert "red" in _extra(app, "D1")[1]  # load 96 %: over 95 %
        # An offline servo shows as offline, not as zeros.
        session.emit(MessageReceived("A", T0 + 1.9, dsense(online=False)))
        app.refresh_now()
        assert _extra(app, "D2")[0] == "OFFLINE"
        assert app.query_one(SlidersPanel).slider("A", "D2").sensed is None
        only_d1 = DynamixelSensors({"D1": DynamixelReading(90.0, 10, 7400, 2048, True)})
        session.emit(MessageReceived("A", T0 + 1.95, only_d1))
        app.refresh_now()
        assert _extra(app, "D3")[0] == "no report"  # left out: not frozen
        assert _extra(app, "D1")[0] == " 90°F   1%"


async def test_stale_reading_shows_stale_by_age_and_by_event(scripted: ScriptedConsole) -> None:
    now = [T0 + 2.0]
    async with scripted.run(SIZE, clock=lambda: now[0]) as pilot:
        app, session = scripted.app, scripted.session
        assert _extra(app, "D1")[0] != "stale"
        now[0] = T0 + 10.0  # DSENSE and BSENSE last came ~9 s ago
        app.refresh_now()
        assert _extra(app, "D1")[0] == "stale"
        assert _level(app, "A", "temp") == "stale"
        assert "A.BSENSE" in app.query_one("#health").values["stale"][0]
        now[0] = T0 + 2.0
        session.emit(StaleChanged("A", T0 + 2, "BSENSE", True, 4.0))  # the session's word
        app.refresh_now()
        assert _level(app, "A", "rail-VBUS") == "stale"
        assert _extra(app, "D1")[0] != "stale"
        session.emit(StaleChanged("A", T0 + 2, "STATS", True, 61.0))
        app.refresh_now()
        await pilot.press("t")
        stats = (await screen_of(pilot, StatsScreen)).query_one(StatsTable)  # drawn at mount
        assert "stale" in str(stats.border_title)
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, StatsScreen))
        session.emit(StaleChanged("A", T0 + 2, "BSENSE", False, 0.1))
        session.emit(StaleChanged("A", T0 + 2, "STATS", False, 0.1))
        app.refresh_now()
        assert _level(app, "A", "rail-VBUS") != "stale"
        await pilot.press("t")
        stats = (await screen_of(pilot, StatsScreen)).query_one(StatsTable)  # drawn at mount
        assert "stale" not in str(stats.border_title)


@pytest.mark.parametrize("log_level", [None, 1])
async def test_debug_lines_are_kept_and_shown_from_info_by_default(
    scripted: ScriptedConsole, log_level: int | None
) -> None:
    # The demo board logs a DEBUG line per PING: at rest the log stays still by default,
    # and `--log-level debug` (or the level menu, history included) shows it.
    async with scripted.run(SIZE, feed=False, log_level=log_level) as pilot:
        app, session = scripted.app, scripted.session
        session.emit(MessageReceived("A", T0 + 0.1, LogMsg(100, LogLevel.DEBUG, "received ping")))
        session.emit(
            MessageReceived("A", T0 + 0.2, LogMsg(200, LogLevel.INFO, "We heard the bell!"))
        )
        app.refresh_now()
        log = app.query_one("#log", LogView)
        await until(pilot, lambda: any("bell" in line for line in log.lines))
        shown = any("received ping" in line for line in log.lines)  # before the bell, if at all
        assert shown is (log_level == 1)
        if log_level is None:
            assert "≥I" in str(app.query_one(LogPane).border_title)
            app.query_one("#log-level", Select).value = 1
            await until(pilot, lambda: any("received ping" in line for line in log.lines),
                        "the debug line, kept and shown on demand")  # fmt: skip


async def test_log_pane_levels(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE) as pilot:
        app = scripted.app
        log = app.query_one("#log", LogView)
        await until(pilot, lambda: "[W] voltage sagging" in "\n".join(log.lines))
        text = "\n".join(log.lines)
        assert "[I] We heard the bell!" in text
        assert "tick" not in text  # verbose is below the default minimum (D)
        app.query_one("#log-level", Select).value = 3  # W and up
        await until(pilot, lambda: [line for line in log.lines if "[I]" in line] == [])
        assert any("voltage sagging" in line for line in log.lines)
        app.query_one("#log-level", Select).value = 0
        await until(pilot, lambda: any("tick" in line for line in log.lines))


async def test_log_pane_text_filter_and_follow(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE) as pilot:
        app = scripted.app
        app.query_one("#log-level", Select).value = 0  # every level: the filter alone picks
        log = app.query_one("#log", LogView)
        await until(pilot, lambda: any("tick" in line for line in log.lines))
        await pilot.press("slash")
        await until(pilot, lambda: isinstance(app.focused, Input))
        await pilot.press(*"bell")
        await until(pilot, lambda: len(log.lines) == 1 and "bell" in log.lines[0])
        app.query_one(Input).value = r"heard\sthe"
        await until(pilot, lambda: len(log.lines) == 1 and "heard the" in log.lines[0])
        await pilot.press("escape")
        app.set_focus(None)
        await pilot.press("p")
        await until(pilot, lambda: not app.query_one(LogPane).follow)
        assert "PAUSED" in str(app.query_one(LogPane).border_title)
        await pilot.press("p")
        await until(pilot, lambda: app.query_one(LogPane).follow)


async def test_log_scrollback_is_bounded_and_drops_are_reported(
    scripted: ScriptedConsole,
) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app, session = scripted.app, scripted.session
        pane = app.query_one(LogPane)
        for burst in range(2):
            for i in range(21_000):
                msg = LogMsg(i, LogLevel.INFO, f"flood {burst} {i}")
                session.emit(MessageReceived("A", T0, msg))
            app.drain()
            await until(pilot, lambda: pane.dropped == (burst + 1) * 1_000)  # noqa: B023
        assert len(pane.lines) == pane.scrollback == 20_000
        assert pane.dropped == 2 * 1_000  # the bridge keeps 20,000 between two drains
        view = app.query_one("#log", LogView)
        await until(pilot, lambda: any(x.endswith("flood 1 20999") for x in list(view.lines)[-4:]))
        assert len(view.lines) <= pane.scrollback + 3
        # Kept as plain tuples, which the collector stops tracking: no full collection
        # (the GIL held, ESTOP's input thread waiting) walks the 20,000 lines again.
        gc.collect()
        assert not any(gc.is_tracked(row) for row in pane._rows)


async def test_sliders_one_per_motor_locked_until_ready(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app, session = scripted.app, scripted.session
        sliders = app.query(MotorSlider)
        assert [s.spec.name for s in sliders] == [m.name for m in demo_creature().motors]
        assert all(s.disabled for s in sliders)
        script(session)
        app.refresh_now()
        await until(pilot, lambda: not any(s.disabled for s in app.query(MotorSlider)))
        neck = app.query_one(SlidersPanel).slider("A", "D1")
        assert neck.spec.where == "A/D1" and neck.spec.unit == "ticks"


async def test_no_creature_still_shows_telemetry_and_explains(scripted: ScriptedConsole) -> None:
    scripted.creature = None
    async with scripted.run(SIZE) as pilot:
        app = scripted.app
        assert not app.query(MotorSlider)
        note = app.query_one("#no-creature")
        assert str(note.render()) == NO_CREATURE
        assert _level(app, "A", "rail-VBUS") == "ok"
        log = app.query_one("#log", LogView)
        await until(pilot, lambda: any("bell" in line for line in log.lines))


async def test_estop_event_banner_locks_and_alert_banner(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE) as pilot:
        app, session = scripted.app, scripted.session
        session.emit(ArmedChanged(T0 + 1, True, "operator"))
        app.refresh_now()
        state = app.query_one("#state-text")
        await until(pilot, lambda: "ARMED" in str(state.render()))
        assert app.view.armed
        session.emit(SafetyAlert(T0 + 1.1, "board_temp_f", 185, 180, "warning", "board hot"))
        app.refresh_now()
        alert = app.query_one("#alert-banner", Banner)
        assert alert.shown and alert.has_class("-warning")
        session.emit(EstopSent(T0 + 1.2, ("A",), "watchdog: board_temp_f"))
        session.emit(LinkStateChanged("A", T0 + 1.2, LinkState.ESTOPPED, "ESTOP sent"))
        app.refresh_now()
        await until(pilot, lambda: "DISARMED" in str(state.render()))
        assert app.query_one("#estop-banner", Banner).shown
        assert all(s.disabled for s in app.query(MotorSlider))
        session.emit(SafetyAlert(T0 + 2, "board_temp_f", 170, 180, "clear", "cooled"))
        app.refresh_now()
        assert not alert.shown


def test_graph_bars_scale_and_bucket() -> None:
    assert bars([], 10) == "" and bars([1.0, 2.0], 0) == ""
    assert bars([5.0, 5.0, 5.0], 10) == "▁▁▁"  # flat: the floor, not noise
    assert bars([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], 8) == "▁▂▃▄▅▆▇█"
    wide = bars([0.0] * 99 + [9.0], 10)  # a spike in the last bucket stays visible
    assert len(wide) == 10 and wide[-1] == "█" and set(wide[:-1]) == {"▁"}


async def test_a_tripped_watchdog_shows_until_re_arm_resets_it(scripted: ScriptedConsole) -> None:
    session = scripted.session
    now = [T0]
    handle = install_safety(session, clock=lambda: now[0])
    async with scripted.run(SIZE, watchdog=handle) as pilot:
        app = scripted.app
        for t in (T0 + 1, T0 + 12):  # 205 °F held past the 200 °F limit's 10 s
            session.emit(MessageReceived("A", t, BoardSensors(205.0, {"VBUS": (5, 0.2, 1)})))
        now[0] = T0 + 12
        handle.check(now[0])
        assert handle.tripped is not None
        app.refresh_now()
        banner = app.query_one("#estop-banner", Banner)
        await until(pilot, lambda: banner.shown and "watchdog" in banner.text)
        assert app.query_one("#alert-banner", Banner).has_class("-limit")
        assert all(s.disabled for s in app.query(MotorSlider))
        await pilot.press("r")
        await until(pilot, lambda: handle.tripped is None and not banner.shown)


async def test_ctrl_e_is_estop_in_the_palette(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app = scripted.app
        banner = app.query_one("#estop-banner", Banner)
        await pilot.press("ctrl+p")
        await screen_of(pilot, CommandPalette)
        await pilot.press("ctrl+e")
        await until(pilot, lambda: banner.shown and app.view.estopped)
        await pilot.press("escape")
        await until(pilot, lambda: not isinstance(app.screen, CommandPalette))
        await pilot.press("r")  # nothing was halted (no module took the ESTOP): re-arm at once
        await until(pilot, lambda: not banner.shown)


async def test_space_is_estop_on_the_help_screen(scripted: ScriptedConsole) -> None:
    async with scripted.run(SIZE, feed=False) as pilot:
        app = scripted.app
        banner = app.query_one("#estop-banner", Banner)
        await pilot.press("question_mark")
        await screen_of(pilot, HelpScreen)
        assert not banner.shown
        await pilot.press("space")
        await until(pilot, lambda: banner.shown)
