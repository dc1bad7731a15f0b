"""The workshop in the console (Pilot): pose keys, palette entries, the panel, show mode."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from test_ui_support import ScriptedConsole, said, script, shown, until
from textual.binding import Binding
from textual.command import CommandPalette
from textual.widgets._footer import FooterKey

from creature_tui.session.events import Level, MotionChanged
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.console import ConsoleScreen
from creature_tui.ui.show import LEAVE_KEY, LeaveShow, ShowScreen
from creature_tui.ui.sliders import SlidersPanel
from creature_tui.ui.workshop import WorkshopPanel, motion_line

SIZE = (120, 40)
INTENTS = ("go_pose", "play", "stop_motion", "arm", "disarm", "rearm", "connect", "disconnect",
           "flush", "set_target", "estop")  # fmt: skip


class Spy:
    """Stands in for the session's intents: records each call, sends nothing."""

    def __init__(self, session: Any) -> None:
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        for name in INTENTS:
            setattr(session, name, self._record(name))

    def _record(self, name: str) -> Any:
        def call(*args: Any, **kw: Any) -> Any:
            self.calls.append((name, args))

        return call

    def names(self) -> list[str]:
        return [n for n, _ in self.calls]


def armed_app(scripted: ScriptedConsole) -> tuple[CreatureApp, Spy]:
    """The scripted console, armed, its session's intents recorded (run it with feed=False)."""
    spy = Spy(scripted.session)
    app = scripted.make(live=False)
    script(scripted.session)
    scripted.session.armed = True
    return app, spy


async def test_number_keys_go_to_the_first_nine_poses(scripted: ScriptedConsole) -> None:
    app, spy = armed_app(scripted)
    async with scripted.run(SIZE, feed=False) as pilot:
        await pilot.press("2", "1", "9", "s")
        poses = [("go_pose", ("mouth_open",)), ("go_pose", ("rest",)), ("stop_motion", ())]
        await until(pilot, lambda: spy.calls == poses)
        app.session.armed = False
        await pilot.press("3")
        await until(pilot, lambda: "not armed: arm (a) first" in said(app))
        assert len(spy.calls) == 3, "nothing is asked of an unarmed session"


# A held key repeats in the terminal; one press holds for HOLD_S. Tests that do not test its
# release hold it for a minute: a busy host can take longer than HOLD_S to look.
HELD_S = 60.0


async def test_control_keys_play_and_hold_to_move(
    scripted: ScriptedConsole, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("creature_tui.ui.workshop.HOLD_S", HELD_S)
    _, spy = armed_app(scripted)
    async with scripted.run(SIZE, feed=False) as pilot:
        await pilot.press("n", "o")
        await until(pilot, lambda: spy.calls[:2] == [("play", ("Nod", None)),
                                                     ("go_pose", ("mouth_open",))])  # fmt: skip
        await pilot.press("l")  # neck_pan, +60 % of travel a second while held
        # the hold timer steps it
        await until(pilot, lambda: ("set_target", "A", "D1") in _steps(spy))


def _steps(spy: Spy) -> list[tuple[str, str, str]]:
    return [(name, *args[:2]) for name, args in spy.calls if name == "set_target"]


async def test_a_key_held_while_the_console_closes_moves_nothing_and_raises_nothing(
    scripted: ScriptedConsole, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("creature_tui.ui.workshop.HOLD_S", HELD_S)
    app, spy = armed_app(scripted)
    async with scripted.run(SIZE, feed=False) as pilot:
        await pilot.press("l")  # held: the hold timer steps neck_pan
        await until(pilot, lambda: "l" in app.workbench.held)
    assert not app.screen_stack
    app.workbench.held = {"l": time.monotonic() + 60}  # still held at the tick (a slow host)
    calls = len(spy.calls)
    app.workbench.step_held()  # the hold timer's tick as the app closes (it raised IndexError)
    assert len(spy.calls) == calls and not app.workbench.held


def _hold_timer_runs(app: CreatureApp) -> bool:
    assert app.workbench is not None
    timer = app.workbench.hold_timer
    assert timer is not None
    return timer._active.is_set()  # Textual's Timer says "paused" only through this event


async def test_the_hold_timer_runs_only_while_a_control_key_is_held(
    scripted: ScriptedConsole,
) -> None:
    app, spy = armed_app(scripted)
    async with scripted.run(SIZE, feed=False):
        assert not _hold_timer_runs(app), "at rest nothing is held: no 25 Hz wake-ups"
        bench = app.workbench
        bench.key("l")  # as the key does, with no wait in which a hold could end
        assert _hold_timer_runs(app)
        bench.step_held()
        assert spy.calls[-1][0] == "set_target"
        bench.held = {key: 0.0 for key in bench.held}  # the hold ran out: the key was let go
        bench.step_held()
        assert not _hold_timer_runs(app)


async def test_every_pose_and_animation_is_in_the_palette(scripted: ScriptedConsole) -> None:
    app, _spy = armed_app(scripted)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        titles = [c.title for c in app.get_system_commands(app.screen)]
        for name in app.creature.workshop.pose_names:
            assert f"Pose: {name}" in titles
        for name in ("Nod", "Look around"):
            assert f"Play: {name}" in titles and f"Loop: {name}" in titles
        assert {"Stop motion", "Capture", "Show mode"} <= set(titles)
        await pilot.press("ctrl+p")
        await until(pilot, lambda: isinstance(app.screen, CommandPalette))


async def test_the_panel_shows_poses_animations_and_what_plays(scripted: ScriptedConsole) -> None:
    app, _ = armed_app(scripted)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        panel = app.query_one(WorkshopPanel)
        text = panel.render()
        assert "1[/b] rest" in text and "Look around · Nod" in text
        nod = MotionChanged(None, 5.0, Level.INFO, "", "motion", "Nod", "animation", "playing",
                            0.0, 2.4)  # fmt: skip
        app.session._tracker.on_event(nod)
        app.workbench.refresh()
        await until(pilot, lambda: panel.playing.startswith("▶ Nod  "))
        assert panel.playing.endswith(" / 2.4 s")


def test_motion_line() -> None:
    assert motion_line(None, 0.0) == "nothing playing"
    e = MotionChanged(None, 10.0, Level.INFO, "", "motion", "Wave", "animation", "looped",
                      0.5, 2.0, True)  # fmt: skip
    assert motion_line(e, 12.0) == "▶ Wave  0.5 / 2.0 s  (loop)"
    done = MotionChanged(None, 1.0, Level.INFO, "", "motion", "rest", "pose", "stopped")
    assert motion_line(done, 2.0) == "■ pose rest: stopped"


# Every other inert key per test, each half from a fresh console: one sweep of all 31 took
# 4 s beside three other workers.
@pytest.mark.parametrize("half", [0, 1])
async def test_show_mode_refuses_every_inert_key(scripted: ScriptedConsole, half: int) -> None:
    app, spy = armed_app(scripted)
    live = {str(i) for i in range(1, 10)} | {c.key for c in app.creature.workshop.keys}
    extra = {"ctrl+c", "ctrl+z", "ctrl+p", "tab", "escape"}
    show_keys = {b.key for b in ShowScreen.BINDINGS if isinstance(b, Binding)}
    inert = sorted({key.strip() for b in ConsoleScreen.BINDINGS if isinstance(b, Binding)
                    if b.key not in show_keys
                    for key in b.key.split(",")} - live | extra)  # fmt: skip
    assert {"x", "b", "c", "ctrl+q", "r", "ctrl+r", "question_mark"} <= set(inert)
    async with scripted.run((100, 30), feed=False) as pilot:
        await pilot.press("ctrl+g")
        await until(pilot, lambda: isinstance(app.screen, ShowScreen))
        for key in inert[half::2]:
            await pilot.press(key)
        # each key reached show mode before this one, which it allows: then look
        await pilot.press("2")
        await until(pilot, lambda: spy.calls and spy.calls[-1] == ("go_pose", ("mouth_open",)))
        assert isinstance(app.screen, ShowScreen) and app.is_running, "a key left or quit"
        assert [n for n in spy.names() if n not in ("go_pose", "stop_motion")] == [], spy.calls
        assert list(app.get_system_commands(app.screen)) == []


async def test_show_mode_keeps_arm_estop_poses_and_asks_before_leaving(
    scripted: ScriptedConsole,
) -> None:
    app, spy = armed_app(scripted)
    async with scripted.run((100, 30), feed=False) as pilot:
        await pilot.press("ctrl+g")
        await until(pilot, lambda: isinstance(app.screen, ShowScreen))
        await pilot.press("z", "a")  # a show may start disarmed: arm and disarm stay
        await until(pilot, lambda: spy.names()[-2:] == ["disarm", "arm"])
        await pilot.press("space")
        await until(pilot, lambda: app.view.estopped, "ESTOP, which stays live in show mode")
        await pilot.press("2")
        await until(pilot, lambda: ("go_pose", ("mouth_open",)) in spy.calls)
        await pilot.press(LEAVE_KEY)
        await until(pilot, lambda: isinstance(app.screen, LeaveShow))
        await pilot.press("n")  # anything but y stays
        await until(pilot, lambda: isinstance(app.screen, ShowScreen))
        await pilot.press(LEAVE_KEY, "y")
        await until(pilot, lambda: not isinstance(app.screen, ShowScreen | LeaveShow))
        assert app.screen is app.main


@pytest.mark.parametrize("button", ["pose-1", "anim-1", "stop"])
async def test_show_mode_buttons(scripted: ScriptedConsole, button: str) -> None:
    app, spy = armed_app(scripted)
    async with scripted.run((100, 30), feed=False) as pilot:
        await app.main.run_action("workshop_show")
        assert await pilot.click(await shown(pilot, f"#{button}"))
        expected = {"pose-1": ("go_pose", ("mouth_open",)), "anim-1": ("play", ("Nod", None)),
                    "stop": ("stop_motion", ())}  # fmt: skip
        await until(pilot, lambda: spy.calls and spy.calls[-1] == expected[button])


async def test_sliders_show_where_a_playback_left_the_motors(scripted: ScriptedConsole) -> None:
    app, _ = armed_app(scripted)
    async with scripted.run(SIZE, feed=False) as pilot:
        done = MotionChanged(None, 5.0, Level.INFO, "", "motion", "mouth_open", "pose",
                             "finished", 0.5, 0.5, False, (("A", "0", 1900),))  # fmt: skip
        app.session._tracker.on_event(done)
        assert app.session.target("A", "0") == 1900
        app.workbench.refresh()
        await until(pilot, lambda: app.query_one(SlidersPanel).slider("A", "0").value == 1900)


async def test_leaving_show_mode_brings_back_every_key_in_the_footer(
    scripted: ScriptedConsole,
) -> None:
    app, _ = armed_app(scripted)

    def keys() -> set[str]:
        return {k.key for k in app.screen.query(FooterKey)}

    async with scripted.run((160, 30), feed=False) as pilot:
        # the reference once the console's footer is whole (a busy host builds it late)
        await until(pilot, lambda: {"v", "t", "ctrl+o"} <= keys())
        before = keys()
        await pilot.press("ctrl+g")
        await until(pilot, lambda: isinstance(app.screen, ShowScreen))  # mounted
        shown = keys()
        assert before > shown  # show mode shows fewer: only what it allows
        await pilot.press(LEAVE_KEY, "y")
        await until(pilot, lambda: keys() == before, f"the footer's keys {sorted(before)} back")


def _creature_with_a_bad_animation(tmp_path: Path) -> Any:
    """The demo creature beside its good look-around file and a nod file that is not YAML."""
    from creature_tui.config import demo_creature_path, load_creature

    demo = demo_creature_path()
    for name in (demo.name, f"{demo.stem}.look-around.anim.yaml"):
        (tmp_path / name).write_text((demo.parent / name).read_text())
    (tmp_path / f"{demo.stem}.nod.anim.yaml").write_text("name: Nod\nkeyframes: [t: 0\n")
    return load_creature(tmp_path / demo.name)


async def test_a_bad_animation_file_is_said_once_and_the_others_play(
    tmp_path: Path, scripted: ScriptedConsole
) -> None:
    scripted.creature = _creature_with_a_bad_animation(tmp_path)
    session = scripted.session
    played: list[str] = []
    play = session.play

    def playing(name: str, loop: bool | None = None) -> None:
        played.append(name)
        play(name, loop)

    session.play = playing  # type: ignore[method-assign]
    app = scripted.make(live=False)
    script(session)
    session.armed = True
    async with scripted.run(SIZE, feed=False) as pilot:
        await pilot.press("n", "h")  # Nod (the bad file), Look around (a good file)
        await until(pilot, lambda: played == ["Nod", "Look around"])
        left_out = [m for m in said(app) if m.startswith("animations left out:")]
        assert len(left_out) == 1 and "demo-creature.nod.anim.yaml" in left_out[0]
        assert "not valid YAML" in left_out[0]
        assert any(m.startswith("cannot play Nod: no animation 'Nod' (not loaded: ")
                   and "not valid YAML" in m for m in said(app))  # fmt: skip
        assert not any(m.startswith("cannot play Look around") for m in said(app))
        assert app.is_running
        assert app.query_one(WorkshopPanel).animations == ("Look around",)


async def test_a_capture_beside_a_bad_animation_file_is_saved_and_the_console_runs_on(
    tmp_path: Path, scripted: ScriptedConsole
) -> None:
    from creature_tui.motion.files import load_animation

    creature = _creature_with_a_bad_animation(tmp_path)
    scripted.creature = creature
    session = scripted.session
    app = scripted.make(live=False)
    async with scripted.run(SIZE) as pilot:
        app.workbench.toggle_capture()  # started; the samples come by hand (nothing runs)
        targets = session.targets()
        bench = app.workbench
        for i in range(50):
            bench.capture.record(time.monotonic(), {**targets, ("A", "0"): 1100 + 10 * i})
        await pilot.press("m")
        await until(pilot, lambda: any(m.startswith("captured ") for m in said(app)))
        [path] = tmp_path.glob("demo-creature.capture-*.anim.yaml")
        name = load_animation(path, creature).name
        assert name.startswith("Capture ") and name in session.animations
        assert "Look around" in session.animations and app.is_running
