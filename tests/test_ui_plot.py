"""The plot view (`g`): each motor's target against its position, several series, pause and
cursor, replay, export. Pilot at 100x30 and 120x40; the simulator on a pty where it lags."""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

import pytest
from test_ui_support import (
    SIM_URL,
    T0,
    demo_creature,
    make_app,
    running,
    said,
    script,
    sim_session,
    unstarted_session,
    until,
)
from textual.command import CommandList, CommandPalette
from textual.pilot import Pilot
from textual.widgets import OptionList, Static

from creature_tui.protocol import LinkState, Pos, encode
from creature_tui.record import Recorder, ReplaySession
from creature_tui.session import Direction, LineIO, LinkStateChanged, Session
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.canvas import plain
from creature_tui.ui.plot import GraphScreen, PlotCanvas
from creature_tui.ui.plotdata import NO_POSITION, value_at

SIZES = [(100, 30), (120, 40)]
MOTORS = ["Jaw", "Eye Left", "Eye Right", "Eyelids", "Tail", "Wings", "Neck Pan", "Neck Tilt",
          "Body Twist"]  # fmt: skip


def pos(module: str, t: float, **pins: int) -> LineIO:
    return LineIO(module, t, Direction.OUT, encode(Pos(tuple(pins.items()))).rstrip(b"\n"))


def targets(session: Session) -> None:
    """Frames the host sent over the scripted second: Neck Pan steps at T0 + 0.5."""
    for i in range(10):
        t = T0 + 0.1 * i
        session.emit(pos("A", t, **{"0": 1100, "3": 2000, "D1": 2048 if i < 5 else 3072}))


async def open_plot(app: CreatureApp, pilot: Pilot[Any]) -> GraphScreen:
    await pilot.press("g")
    await until(pilot, lambda: isinstance(app.screen, GraphScreen) and app.screen.frame is not None)
    screen = app.screen
    assert isinstance(screen, GraphScreen)
    return screen


def text_of(screen: GraphScreen, selector: str) -> str:
    return str(screen.query_one(selector, Static).content)


@pytest.mark.parametrize("size", SIZES)
async def test_the_plot_offers_each_motor_with_its_target_and_position(
    tmp_path: Path, size: tuple[int, int]
) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=size) as pilot:
        script(session)
        targets(session)
        screen = await open_plot(app, pilot)
        titles = [s.title for s in screen.series]
        assert titles[: len(MOTORS)] == MOTORS
        assert "A MP_IN power" in titles and "Neck Pan load" in titles
        options = screen.query_one(OptionList)
        assert options.option_count == len(titles)
        by = {s.title: s for s in screen.series}
        # The board of the script sends MSENSE for M0 and M1 only: pin 3 has no position.
        assert by["Jaw"].tracking and by["Eyelids"].note == NO_POSITION
        assert [ln.label for ln in by["Neck Pan"].lines] == ["target", "position"]
        assert (by["Neck Pan"].scale.low, by["Neck Pan"].scale.high) == (1024, 3072)
        assert screen.shown == ["A/0"]  # the first motor that reports its position
        legend = text_of(screen, "#plot-legend")
        assert "Jaw A/0" in legend and "target 1100" in legend and "position 1100" in legend
        await pilot.press("escape")
        assert not isinstance(app.screen, GraphScreen)


async def test_several_series_by_key_and_palette_each_with_its_scale(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        script(session)
        targets(session)
        screen = await open_plot(app, pilot)
        options = screen.query_one(OptionList)
        options.focus()
        keys = [s.key for s in screen.series]
        options.highlighted = keys.index("A/D1")
        await pilot.press("enter")  # adds Neck Pan
        assert screen.shown == ["A/0", "A/D1"]
        await pilot.press("enter")  # and takes it off again
        assert screen.shown == ["A/0"]
        options.highlighted = keys.index("A/0")
        await pilot.press("enter")
        assert screen.shown == []
        assert "nothing shown" in text_of(screen, "#plot-legend")
        await pilot.press("ctrl+p")
        await until(pilot, lambda: isinstance(app.screen, CommandPalette))
        await pilot.press(*"plot: show a mp_in power")

        def found() -> bool:
            hits = app.screen.query(CommandList)
            return bool(hits) and "A MP_IN power" in str(hits.first().get_option_at_index(0).prompt)

        await until(pilot, found)
        await pilot.press("enter")
        await until(pilot, lambda: screen.shown == ["A:MP_IN.W"])
        assert screen.frame is not None and screen.frame.axes == "one"
        screen.show("A:D1.load")  # watts and load: two scales, a left and a right axis
        assert screen.frame.axes == "two"
        legend = text_of(screen, "#plot-legend")
        assert "A MP_IN power 0\u201330 W" in legend and "3.6 W" in legend
        assert "Neck Pan load 0\u2013100 %" in legend and "warning 25, limit 30 W" in legend
        screen.show("A/D1")
        assert screen.frame.axes == "scaled"  # three scales: each drawn as % of its own


async def test_the_cursor_reads_every_shown_series_as_stored(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)  # the clock stands at T0 + 2
    async with app.run_test(headless=True, size=(120, 40)) as pilot:
        script(session)
        targets(session)
        screen = await open_plot(app, pilot)
        screen.show("A/D1")
        screen.show("A:MP_IN.W")
        while screen.span != 10.0:  # 30 s, 60 s, 5 min, 10 s: fine steps
            await pilot.press("t")
        await pilot.press("left")
        assert screen.paused and "PAUSED" in text_of(screen, "#plot-state")
        while (screen.cursor or 0.0) < 1.2:  # back into the scripted second, after the step
            await pilot.press("left")
        frame = screen.frame
        assert frame is not None and frame.cursor is not None
        at = frame.now - frame.cursor
        assert T0 + 0.5 < at < T0 + 1.0, at  # after Neck Pan's step, in the scripted second
        snap = session.telemetry.snapshot("A")
        for entry in frame.entries:
            for r in entry.readings:
                stored = value_at(list(snap.series[r.line.name]), at)
                assert stored is not None
                assert (r.at, r.value) == (stored[0], r.line.value(stored[1])), r.line
        neck = next(e for e in frame.entries if e.series.key == "A/D1")
        assert neck.readings[0].value == 3072
        assert f"cursor {frame.cursor:.1f} s ago" in text_of(screen, "#plot-state")
        legend = text_of(screen, "#plot-legend")
        assert "target 3072" in legend and f"position {neck.readings[1].value:.0f}" in legend
        await pilot.press("escape")  # the cursor goes first, the pause stays
        assert screen.cursor is None and screen.paused
        await pilot.press("p")
        assert not screen.paused


async def test_neck_pan_target_and_position_part_when_the_dynamixel_lags(tmp_path: Path) -> None:
    session = sim_session(demo_creature(), SIM_URL + "&dsense-period=0.05")
    app = make_app(session, tmp_path, clock=time.monotonic)
    async with running(session, app, (100, 30)) as pilot:
        await until(pilot, lambda: session.telemetry.snapshot("A").state == "READY", timeout=10)
        await until(pilot, lambda: not app.query("MotorSlider").first().disabled)
        await pilot.press("a")
        await until(pilot, lambda: session.armed)
        screen = await open_plot(app, pilot)
        screen.hide("A/0")
        screen.show("A/D1")
        await until(pilot, lambda: _last(session, "D1.target") == 2048)
        session.set_target("A", "D1", 3072)  # a step to its max

        def parted() -> bool:
            frame = screen.frame
            return frame is not None and (frame.entries[0].error or 0) > 300

        await until(pilot, parted)
        await until(pilot, lambda: _last(session, "D1.pos") > 3000)  # and it gets there
        frame = screen.frame
        assert frame is not None
        # What is drawn: a reading after the step began, far short of the target then.
        snap = session.telemetry.snapshot("A")
        step = next(t for t, v in snap.series["D1.target"] if v > 2048)
        lagging = [(t, v) for t, v in snap.series["D1.pos"] if t > step and v < 2600]
        assert lagging and all(frame.now - frame.span < t for t, _ in lagging)
        assert "max error" in text_of(screen, "#plot-legend")
        canvas = screen.query_one(PlotCanvas)
        assert any("\u2800" < ch <= "\u28ff" for ch in plain(canvas.rows()))  # braille lines


def _last(session: Session, name: str) -> float:
    return session.telemetry.snapshot("A").series.get(name, [(0.0, 0.0)])[-1][1]


async def test_pause_freezes_the_drawing_while_the_store_fills(tmp_path: Path) -> None:
    session = sim_session(demo_creature(), SIM_URL + "&dsense-period=0.05&bsense-period=0.1")
    app = make_app(session, tmp_path, clock=time.monotonic)
    async with running(session, app, (120, 40)) as pilot:
        await until(pilot, lambda: "D1.pos" in session.telemetry.snapshot("A").series, timeout=10)
        screen = await open_plot(app, pilot)
        screen.show("A:MP_IN.W")
        await pilot.press("p")
        assert "PAUSED" in text_of(screen, "#plot-state")
        frozen, draws, ticks = screen.frame, screen.draws, screen.ticks
        assert frozen is not None
        canvas = screen.query_one(PlotCanvas)
        picture = plain(canvas.rows())  # as the screen draws it, at the widget's size
        # New readings reach the store, and the plot's timer runs twice: nothing is drawn.
        await until(pilot, lambda: _newest(session) > frozen.now + 0.3)
        await until(pilot, lambda: screen.ticks >= ticks + 2)
        assert screen.draws == draws and screen.frame is frozen
        assert plain(canvas.rows()) == picture
        await pilot.press("p")
        assert screen.frame is not frozen and screen.frame.now > frozen.now
        assert "PAUSED" not in text_of(screen, "#plot-state")


def _newest(session: Session) -> float:
    return session.telemetry.snapshot("A").series["D1.pos"][-1][0]


def _recording(path: Path) -> Path:
    """Ten seconds of a Neck Pan that follows its target half a second late."""
    with Recorder(path, creature_name="Bench", ports={"A": "/dev/null"}, clock=lambda: 100.0) as r:
        r.on_event(LinkStateChanged("A", 100.0, LinkState.READY, "READY", 4))
        for i in range(100):
            t = 100.0 + i / 10
            goal = 2048 if i < 30 else 3072
            late = 2048 if i < 35 else 3072
            r.on_event(pos("A", t, D1=goal))
            dsense = b"DSENSE\tD1 90.0 100 7400 %d 1" % late
            r.on_event(LineIO("A", t + 0.001, Direction.IN, dsense))
    return path


async def test_a_replay_plots_the_same_with_wall_times(tmp_path: Path) -> None:
    replay = ReplaySession(_recording(tmp_path / "bench.jsonl"), speed=0.0,
                           creature=demo_creature())  # fmt: skip
    app = CreatureApp(replay=replay, settings_dir=tmp_path / "settings")
    replay.start()
    try:
        async with app.run_test(headless=True, size=(120, 40)) as pilot:
            await until(pilot, lambda: replay.finished)
            screen = await open_plot(app, pilot)
            assert screen.shown == ["A/D1"]
            while screen.span != 10.0:
                await pilot.press("t")
            frame = screen.frame
            assert frame is not None and frame.wall is not None
            assert frame.entries[0].error == 1024  # the half second it lagged
            assert "time of day, as recorded" in plain(screen.query_one(PlotCanvas).rows())
            while (screen.cursor or 0.0) < 6.0:  # back to the lag, 6.5 s before the end
                await pilot.press("left")
            frame = screen.frame
            at = frame.now - (frame.cursor or 0.0)
            assert f"cursor {frame.wall(at)}" in text_of(screen, "#plot-state")
            assert [r.value for r in frame.entries[0].readings] == [
                value_at(list(replay.telemetry.snapshot("A").series[n]), at)[1]  # type: ignore[index]
                for n in ("D1.target", "D1.pos")
            ]
    finally:
        replay.stop()


async def test_export_writes_what_is_shown(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    app.screenshot_dir = tmp_path / "shots"
    app.screenshot_dir.mkdir()
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        script(session)
        targets(session)
        screen = await open_plot(app, pilot)
        await pilot.press("ctrl+s")
        await until(pilot, lambda: list((tmp_path / "shots").glob("plot-*.svg")))
        svg = next((tmp_path / "shots").glob("plot-*.svg")).read_text()
        assert "seconds&#160;ago" in svg and "Jaw" in svg
        if shutil.which("rsvg-convert") or shutil.which("convert"):
            await screen.run_action("export('png')")
            await until(pilot, lambda: list((tmp_path / "shots").glob("plot-*.png")), timeout=20)
            png = next((tmp_path / "shots").glob("plot-*.png")).read_bytes()
            assert png.startswith(b"\x89PNG")
        monkeypatch.setenv("PATH", str(tmp_path / "nothing-here"))
        await screen.run_action("export('png')")
        await until(pilot, lambda: any("PNG needs rsvg-convert" in n for n in said(app)))


async def test_the_console_under_the_plot_is_not_redrawn_until_it_is_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Four series cost what they draw: the panels under the plot screen wait for its close."""
    session = unstarted_session(demo_creature())
    app = make_app(session, tmp_path)
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        script(session)
        await open_plot(app, pilot)
        main = app.screen_stack[0]
        drawn: list[float] = []
        from creature_tui.ui.sliders import SlidersPanel

        panel = main.query_one(SlidersPanel)
        real = panel.show
        monkeypatch.setattr(panel, "show", lambda *a, **k: (drawn.append(1), real(*a, **k)))
        app.refresh_now()  # a forced redraw, as a READY or a lost link brings
        assert drawn == []
        await pilot.press("g")  # back to the console
        await until(pilot, lambda: app.screen is main and drawn != [], "the console redrawn")
