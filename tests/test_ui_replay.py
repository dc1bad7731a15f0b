"""The console over a replay: the replay bar, pause/seek/speed keys, the recorded clock."""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator, Iterator
from pathlib import Path

import pytest
from test_ui_support import demo_creature, unstarted_session, until
from textual.pilot import Pilot
from textual.widgets import Footer

from creature_tui.protocol import LinkState
from creature_tui.record import Recorder, ReplaySession
from creature_tui.session.events import Direction, Level, LineIO, LinkStateChanged, Notice
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.board import BoardBlock
from creature_tui.ui.bridge import LogLine
from creature_tui.ui.estop import Banner
from creature_tui.ui.help import HelpScreen
from creature_tui.ui.logpane import LogPane
from creature_tui.ui.replaybar import (
    ReplayBar,
    clock_text,
    faster,
    slower,
    speed_text,
    split_at_seek,
)
from creature_tui.ui.slider import MotorSlider
from creature_tui.ui.sliders import SlidersPanel
from creature_tui.ui.stats import StatsScreen, StatsTable

SIZE = (120, 40)
T0 = 100.0  # the recorded monotonic clock at the start of the recording
SECONDS = 60


def _recording(path: Path) -> Path:
    """A minute of a version-4 board: a log line and BSENSE every second, STATS at 30 s."""
    with Recorder(path, creature_name="Bench", ports={"A": "/dev/null"}, clock=lambda: T0) as r:
        r.on_event(LinkStateChanged("A", T0, LinkState.READY, "READY", 4))
        for i in range(SECONDS):
            t = T0 + i
            r.on_event(LineIO("A", t, Direction.IN, b"LOG\t%d\t[I]\ttick %d" % (i * 1000, i)))
            bsense = b"BSENSE\tTEMP 85.33\tVBUS 5.012 0.210 1.052\tMP_IN 7.400 1.250 9.250"
            r.on_event(LineIO("A", t + 0.001, Direction.IN, bsense))
            if i == 30:
                r.on_event(LineIO("A", t + 0.002, Direction.IN, b"STATS\tHEAP_FREE 1\tCHKFAIL 0"))
    return path


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _recording(tmp_path_factory.mktemp("rec") / "bench.jsonl")


@pytest.fixture
def replay(recording: Path) -> Iterator[ReplaySession]:
    session = ReplaySession(recording, speed=1.0, creature=demo_creature())
    try:
        yield session
    finally:
        session.stop()


def _app(replay: ReplaySession, tmp_path: Path) -> CreatureApp:
    # No clock given: a replay's app takes the recorded one (as run_console passes it).
    return CreatureApp(replay=replay, settings_dir=tmp_path / "settings")


def _bar(app: CreatureApp) -> str:
    return str(app.query_one(ReplayBar).content)


def _ticks(app: CreatureApp) -> list[str]:
    return [line.text for line in app.main.query_one(LogPane).lines if line.text.startswith("tick")]


# ---------------------------------------------------------------------- pure parts
def test_bar_texts() -> None:
    assert clock_text(0) == "00:00.0"
    assert clock_text(65.47) == "01:05.4"
    assert clock_text(6000.0) == "100:00.0"
    assert [speed_text(s) for s in (1.0, 4.0, 0.5, 0.0)] == ["1x", "4x", "1/2x", "max"]
    assert faster(1.0) == 2.0 and slower(1.0) == 0.5
    assert slower(0.0) == 64.0 and faster(64.0) == 64.0 and slower(1 / 16) == 1 / 16


def test_split_at_seek_keeps_only_what_follows_the_last_seek() -> None:
    seek = Notice(None, T0, Level.INFO, "replay: back to the start", "replay-seek")
    other = Notice(None, T0, Level.INFO, "hello", "x")
    logs = [LogLine(2, "A", 1.0, "old"), LogLine(2, "host", 0.0, seek.text),
            LogLine(2, "A", 0.5, "new")]  # fmt: skip
    assert split_at_seek(logs, [other]) == (False, logs, [other])
    assert split_at_seek(logs, [other, seek, other]) == (True, logs[1:], [other])
    assert split_at_seek(logs[2:], [seek]) == (True, logs[2:], [])  # its line was dropped


# ---------------------------------------------------------------------- in the console
async def test_keys_pause_and_seek(replay: ReplaySession, tmp_path: Path) -> None:
    app = _app(replay, tmp_path)
    assert app.clock == replay.now and app.bridge.t0 == T0
    replay.start()
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await until(pilot, lambda: _bar(app).startswith("PLAYING") and "/ 00:59.0" in _bar(app))
        await pilot.press("k")
        await until(pilot, lambda: replay.paused)
        await until(pilot, lambda: _bar(app).startswith("PAUSED"))
        start = replay.position
        await pilot.press("right_square_bracket")
        await until(pilot, lambda: abs(replay.position - (start + 5)) < 1e-6)
        await pilot.press("right_curly_bracket")
        await until(pilot, lambda: abs(replay.position - (start + 35)) < 1e-6)
        await until(pilot, lambda: clock_text(start + 35) + " / 00:59.0" in _bar(app))
        await pilot.press("left_square_bracket")  # back: replays from the start, up to it
        await until(pilot, lambda: abs(replay.position - (start + 30)) < 1e-6)
        await pilot.press("0")
        await until(pilot, lambda: replay.position == 0.0)
        await until(pilot, lambda: "PAUSED    00:00.0 / 00:59.0  ░░░" in _bar(app))


async def test_keys_change_speed_and_play_on_to_the_end(
    replay: ReplaySession, tmp_path: Path
) -> None:
    app = _app(replay, tmp_path)
    replay.pause()  # from the start, as after `k`: speeds change while nothing plays
    replay.start()
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await until(pilot, lambda: "PAUSED    00:00.0 / 00:59.0  ░░░" in _bar(app))
        for key, speed in [("minus", 0.5), ("plus", 1.0), ("equals_sign", 2.0), ("1", 1.0),
                           ("f", 0.0), ("minus", 64.0)]:  # fmt: skip
            await pilot.press(key)
            await until(pilot, lambda: replay.speed == speed, f"speed {speed} after {key}")  # noqa: B023
        await until(pilot, lambda: _bar(app).endswith("speed 64x"))
        await pilot.press("right_curly_bracket")  # from 30 s: half a second to the end at 64x
        await until(pilot, lambda: abs(replay.position - 30.0) < 1e-6)
        await pilot.press("k")
        await until(pilot, lambda: not replay.paused)
        await until(pilot, lambda: replay.finished and _bar(app).startswith("FINISHED"))
        assert "00:59.0 / 00:59.0  " + "█" * 30 in _bar(app)


@contextlib.asynccontextmanager
async def _finished_on_stats(
    replay: ReplaySession, tmp_path: Path
) -> AsyncIterator[tuple[CreatureApp, Pilot[int], StatsTable]]:
    """The replay played straight to its end in the console, and the STATS screen open."""
    replay.set_speed(0)
    app = _app(replay, tmp_path)
    replay.start()
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await until(pilot, lambda: replay.finished and len(_ticks(app)) == SECONDS)
        await pilot.press("t")
        stats = await until(pilot, lambda: app.screen.query_one(StatsTable))
        await until(pilot, lambda: stats.row_count == 2)  # HEAP_FREE and CHKFAIL from 30 s
        yield app, pilot, stats


async def test_the_stats_screen_of_a_finished_replay_is_modal(
    replay: ReplaySession, tmp_path: Path
) -> None:
    async with _finished_on_stats(replay, tmp_path) as (app, pilot, _):
        assert isinstance(app.screen, StatsScreen)
        await pilot.press("escape")  # the STATS screen is modal: the replay keys are not
        await until(pilot, lambda: not isinstance(app.screen, StatsScreen))
        await pilot.press("k")
        await until(pilot, lambda: replay.paused)


async def test_backward_seek_clears_the_log_and_the_views(
    replay: ReplaySession, tmp_path: Path
) -> None:
    async with _finished_on_stats(replay, tmp_path) as (app, pilot, stats):
        replay.pause()  # as `k` does above: the seek then stays at 10 s
        replay.seek(10.0)
        await until(pilot, lambda: abs(replay.position - 10.0) < 1e-6 and not replay.finished)
        await until(pilot, lambda: _ticks(app) == [f"tick {i}" for i in range(11)])
        pane = app.main.query_one(LogPane)
        assert pane.lines[0].text.startswith("replay: back to the start")
        assert "tick 59" not in "\n".join(pane.log_widget.lines)
        assert stats.row_count == 0  # STATS came at 30 s: gone at the seek, not a second later
        # Ages on the recorded clock: the reading of 10 s is fresh at 10 s, not days old.
        board = app.main.query_one(BoardBlock)
        # (waited for: a draw during the replay's refill up to 10 s may see an older reading)
        await until(
            pilot, lambda: "temp" in board.rows["A"] and board.level("A", "temp") != "stale"
        )
        # Log times count from the recording's start.
        tick3 = next(line for line in pane.lines if line.text == "tick 3")
        assert tick3.render().startswith("3.000 A    [I] tick 3")
        assert app.view.states == {"A": "READY"}  # folded again from the rows up to 10 s


async def test_a_paused_replay_draws_what_a_seek_brings_at_once(
    replay: ReplaySession, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Disarmed, the console redraws telemetry every 3 s (figure 9: CPU at rest). A paused
    # replay streams nothing, so what a seek brings waits for no such tick.
    app = _app(replay, tmp_path)
    replay.pause()
    replay.start()
    async with app.run_test(headless=True, size=(200, 55)) as pilot:  # wide: STATS inline
        replay.seek(10.0)
        inline = app.main.query_one("#stats-inline", StatsTable)
        await until(pilot, lambda: len(_ticks(app)) == 11)
        app.refresh_now()  # a draw has just been made
        assert inline.row_count == 0
        # The resting redraw an hour away: only the paused replay's own redraw can bring it.
        monkeypatch.setattr("creature_tui.ui.app.REST_S", 3600.0)
        replay.seek(40.0)  # past STATS at 30 s
        await until(pilot, lambda: inline.row_count == 2)


async def test_sliders_stay_locked_and_space_estops_harmlessly(
    replay: ReplaySession, tmp_path: Path
) -> None:
    sent: list[LineIO] = []
    replay.subscribe(LineCollector(sent))
    app = _app(replay, tmp_path)
    replay.start()
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await until(pilot, lambda: app.view.states.get("A") == "READY")
        await pilot.press("k")
        await until(pilot, lambda: replay.paused)
        start = replay.position
        await pilot.press("right_square_bracket", "space")
        await until(pilot, lambda: app.query_one("#estop-banner", Banner).shown)
        await until(pilot, lambda: abs(replay.position - (start + 5)) < 1e-6)
        assert all(s.disabled for s in app.query(MotorSlider))
        assert not replay.armed and replay.paused  # ESTOP does not touch the replay
        await pilot.press("a", "k")
        await until(pilot, lambda: not replay.paused)  # after the a: it came first
        assert not replay.armed
        assert all(s.disabled for s in app.query(MotorSlider))
    assert not [e for e in sent if e.direction is Direction.OUT]  # nothing was ever sent


class LineCollector:
    """A listener that keeps the line events."""

    def __init__(self, into: list[LineIO]) -> None:
        self.into = into

    def on_event(self, event: object) -> None:
        if isinstance(event, LineIO):
            self.into.append(event)


async def test_help_and_palette_list_the_replay_keys(replay: ReplaySession, tmp_path: Path) -> None:
    app = _app(replay, tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        titles = [c.title for c in app.get_system_commands(app.screen)]
        assert "Replay: pause or play" in titles and "Replay: back 5 s" in titles
        shown = {b.binding.action for b in app.screen.active_bindings.values() if b.binding.show}
        assert {"replay_toggle", "replay_seek(-5)", "replay_slower"} <= shown
        assert {"estop", "rearm", "toggle_follow"} <= shown
        assert not shown & {"arm", "disarm", "connect", "disconnect", "flush"}  # inert: room
        await pilot.press("question_mark")
        await until(pilot, lambda: isinstance(app.screen, HelpScreen))
        assert "replay: pause / resume" in str(app.screen.query_one("#help-text").content)


async def test_a_live_session_has_no_bar_and_no_replay_keys(tmp_path: Path) -> None:
    session = unstarted_session(demo_creature())
    app = CreatureApp(session, settings_dir=tmp_path / "settings", live=False)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        assert not app.query(ReplayBar)
        assert not [b for b in app.screen.active_bindings.values() if "replay" in b.binding.action]
        shown = {b.binding.action for b in app.screen.active_bindings.values()}
        assert {"arm", "disarm", "connect", "disconnect", "flush"} <= shown
        titles = [c.title for c in app.get_system_commands(app.screen)]
        assert not [t for t in titles if t.startswith("Replay")]
        await pilot.press("k", "0", "f")  # no replay: nothing happens, nothing fails
        assert app.query_one(Footer)
        await pilot.press("question_mark")  # after those three
        await until(pilot, lambda: isinstance(app.screen, HelpScreen))
        assert "replay:" not in str(app.screen.query_one("#help-text").content)


def test_run_console_gives_a_replay_its_recorded_clock(
    replay: ReplaySession, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from creature_tui.ui import run_console

    seen: list[CreatureApp] = []

    def run(self: CreatureApp) -> int:  # the wiring only: no terminal here to run the app
        seen.append(self)
        assert replay.running  # run_console started the replay before the app
        return 0

    monkeypatch.setattr(CreatureApp, "run", run)
    monkeypatch.setattr("creature_tui.ui.has_terminal", lambda: True)
    assert run_console(replay=replay, creature=None, theme=None, settings_dir=tmp_path) == 0
    (app,) = seen
    assert app.clock == replay.now and app.bridge.t0 == T0
    assert not replay.running  # and stopped it on the way out


async def test_bug5_replay_sliders_show_the_recorded_targets(
    replay: ReplaySession, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The sliders read ReplaySession.target(): the commanded position as recorded (stood in
    # for here; 0 for what it never commanded), and out-of-range values keep the default.
    recorded = {("A", "0"): 1800}
    monkeypatch.setattr(replay, "target", lambda m, p: recorded.get((m, p), 0))
    app = _app(replay, tmp_path)
    replay.start()
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await until(pilot, lambda: app.view.states.get("A") == "READY")
        app.refresh_now()
        panel = app.query_one(SlidersPanel)
        await until(pilot, lambda: panel.slider("A", "0").value == 1800)
        eyes = panel.slider("A", "1")
        assert eyes.value == eyes.spec.default  # nothing recorded: the default
