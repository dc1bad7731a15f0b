"""The workshop in the console (Pilot): pose keys, palette entries, the panel, show mode."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from test_ui_support import demo_creature, make_app, script, unstarted_session, wait_until
from textual.command import CommandPalette
from textual.widgets._footer import FooterKey

from creature_tui.session.events import Level, MotionChanged
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.show import LEAVE_KEY, SHOW_ALLOWED, LeaveShow, ShowScreen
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


def armed_app(tmp_path: Path) -> tuple[CreatureApp, Spy]:
    session = unstarted_session(demo_creature())
    spy = Spy(session)
    app = make_app(session, tmp_path, live=False)
    script(session)
    session.armed = True
    return app, spy


async def test_number_keys_go_to_the_first_nine_poses(tmp_path: Path) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await pilot.press("2", "1", "9", "s")
        assert spy.calls == [("go_pose", ("mouth_open",)), ("go_pose", ("rest",)),
                             ("stop_motion", ())]  # fmt: skip
        app.session.armed = False
        await pilot.press("3")
        assert len(spy.calls) == 3, "nothing is asked of an unarmed session"


async def test_control_keys_play_and_hold_to_move(tmp_path: Path) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await pilot.press("n", "o")
        assert spy.calls[:2] == [("play", ("Nod", None)), ("go_pose", ("mouth_open",))]
        await pilot.press("l")  # neck_pan, +60 % of travel a second while held
        app._step_held()
        assert spy.calls[-1][0] == "set_target" and spy.calls[-1][1][:2] == ("A", "D1")


async def test_a_key_held_while_the_console_closes_moves_nothing_and_raises_nothing(
    tmp_path: Path,
) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await pilot.press("l")  # held: the hold timer steps neck_pan
    assert not app.screen_stack
    app._held = {"l": time.monotonic() + 60}  # still held at the tick (a slow host lets go)
    calls = len(spy.calls)
    app._step_held()  # the hold timer's tick as the app closes (it raised IndexError)
    assert len(spy.calls) == calls and not app._held


def _hold_timer_runs(app: CreatureApp) -> bool:
    timer = app._hold_timer
    assert timer is not None
    return timer._active.is_set()  # Textual's Timer says "paused" only through this event


async def test_the_hold_timer_runs_only_while_a_control_key_is_held(tmp_path: Path) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        assert not _hold_timer_runs(app), "at rest nothing is held: no 25 Hz wake-ups"
        await pilot.pause()
        app.action_workshop_key("l")  # as the key does, with no wait in which a hold could end
        assert _hold_timer_runs(app)
        app._step_held()
        assert spy.calls[-1][0] == "set_target"
        app._held = {key: 0.0 for key in app._held}  # the hold ran out: the key was let go
        app._step_held()
        assert not _hold_timer_runs(app)


async def test_every_pose_and_animation_is_in_the_palette(tmp_path: Path) -> None:
    app, _spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        titles = [c.title for c in app.get_system_commands(app.screen)]
        for name in app.creature.workshop.pose_names:
            assert f"Pose: {name}" in titles
        for name in ("Nod", "Look around"):
            assert f"Play: {name}" in titles and f"Loop: {name}" in titles
        assert {"Stop motion", "Capture", "Show mode"} <= set(titles)
        await pilot.press("ctrl+p")
        assert isinstance(app.screen, CommandPalette)


async def test_the_panel_shows_poses_animations_and_what_plays(tmp_path: Path) -> None:
    app, _ = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        panel = app.query_one(WorkshopPanel)
        text = panel.render()
        assert "1[/b] rest" in text and "Look around · Nod" in text
        nod = MotionChanged(None, 5.0, Level.INFO, "", "motion", "Nod", "animation", "playing",
                            0.0, 2.4)  # fmt: skip
        app.session._tracker.on_event(nod)
        app.workshop_refresh()
        await pilot.pause()
        assert panel.playing.startswith("▶ Nod  ") and panel.playing.endswith(" / 2.4 s")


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
async def test_show_mode_refuses_every_inert_key(tmp_path: Path, half: int) -> None:
    app, spy = armed_app(tmp_path)
    live = {str(i) for i in range(1, 10)} | {c.key for c in app.creature.workshop.keys}
    extra = {"ctrl+c", "ctrl+z", "ctrl+p", "tab", "escape"}
    inert = sorted({key.strip() for b in CreatureApp.BINDINGS
                    if b.action.split("(")[0] not in SHOW_ALLOWED and b.key != "space"
                    for key in b.key.split(",")} - live | extra)  # fmt: skip
    assert {"x", "b", "c", "ctrl+q", "r", "ctrl+r", "question_mark"} <= set(inert)
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        await pilot.press("ctrl+g")
        assert isinstance(app.screen, ShowScreen) and app.show_mode
        for key in inert[half::2]:
            await pilot.press(key)
            assert isinstance(app.screen, ShowScreen), f"{key} left show mode"
            assert app.is_running, f"{key} quit"
        assert [n for n in spy.names() if n not in ("go_pose", "stop_motion")] == [], spy.calls
        assert list(app.get_system_commands(app.screen)) == []


async def test_show_mode_keeps_arm_estop_poses_and_asks_before_leaving(tmp_path: Path) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        await pilot.press("ctrl+g")
        assert isinstance(app.screen, ShowScreen) and app.show_mode
        await pilot.press("z", "a")  # a show may start disarmed: arm and disarm stay
        assert spy.names()[-2:] == ["disarm", "arm"]
        await pilot.press("space")
        assert app.view.estopped, "ESTOP stays live in show mode"
        await pilot.press("2")
        assert ("go_pose", ("mouth_open",)) in spy.calls
        await pilot.press(LEAVE_KEY)
        assert isinstance(app.screen, LeaveShow)
        await pilot.press("n")  # anything but y stays
        assert isinstance(app.screen, ShowScreen)
        await pilot.press(LEAVE_KEY, "y")
        assert not isinstance(app.screen, ShowScreen | LeaveShow) and not app.show_mode


@pytest.mark.parametrize("button", ["pose-1", "anim-1", "stop"])
async def test_show_mode_buttons(tmp_path: Path, button: str) -> None:
    app, spy = armed_app(tmp_path)
    async with app.run_test(headless=True, size=(100, 30)) as pilot:
        app.action_workshop_show()
        await pilot.pause()
        await pilot.click(f"#{button}")
        expected = {"pose-1": ("go_pose", ("mouth_open",)), "anim-1": ("play", ("Nod", None)),
                    "stop": ("stop_motion", ())}  # fmt: skip
        assert spy.calls[-1] == expected[button]


async def test_sliders_show_where_a_playback_left_the_motors(tmp_path: Path) -> None:
    app, _ = armed_app(tmp_path)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        done = MotionChanged(None, 5.0, Level.INFO, "", "motion", "mouth_open", "pose",
                             "finished", 0.5, 0.5, False, (("A", "0", 1900),))  # fmt: skip
        app.session._tracker.on_event(done)
        assert app.session.target("A", "0") == 1900
        app.workshop_refresh()
        await pilot.pause()
        assert app.query_one(SlidersPanel).slider("A", "0").value == 1900


async def test_leaving_show_mode_brings_back_every_key_in_the_footer(tmp_path: Path) -> None:
    app, _ = armed_app(tmp_path)

    def keys() -> set[str]:
        return {k.key for k in app.screen.query(FooterKey)}

    async with app.run_test(headless=True, size=(160, 30)) as pilot:
        # the reference once the console's footer is whole (a busy host builds it late)
        await wait_until(lambda: {"v", "t", "ctrl+o"} <= keys())
        await pilot.pause()
        before = keys()
        await pilot.press("ctrl+g")
        assert isinstance(app.screen, ShowScreen)
        await pilot.pause()
        shown = keys()
        await pilot.press(LEAVE_KEY, "y")
        try:
            await wait_until(lambda: keys() == before)
        except AssertionError:  # say which keys, for the next one who meets it
            why = f"footer {sorted(keys())}, before show mode {sorted(before)}"
            raise AssertionError(why) from None
        assert before > shown  # show mode showed fewer: only what it allows


def _creature_with_a_bad_animation(tmp_path: Path) -> Any:
    """The demo creature beside its good look-around file and a nod file that is not YAML."""
    from creature_tui.config import demo_creature_path, load_creature

    demo = demo_creature_path()
    for name in (demo.name, f"{demo.stem}.look-around.anim.yaml"):
        (tmp_path / name).write_text((demo.parent / name).read_text())
    (tmp_path / f"{demo.stem}.nod.anim.yaml").write_text("name: Nod\nkeyframes: [t: 0\n")
    return load_creature(tmp_path / demo.name)


async def test_a_bad_animation_file_is_said_once_and_the_others_play(tmp_path: Path) -> None:
    session = unstarted_session(_creature_with_a_bad_animation(tmp_path))
    app = make_app(session, tmp_path, live=False)
    script(session)
    session.armed = True
    async with app.run_test(headless=True, size=SIZE) as pilot:
        await pilot.press("n", "h")  # Nod (the bad file), Look around (a good file)
        await pilot.pause()
        said = [n.message for n in app._notifications]
        left_out = [m for m in said if m.startswith("animations left out:")]
        assert len(left_out) == 1 and "demo-creature.nod.anim.yaml" in left_out[0]
        assert "not valid YAML" in left_out[0]
        assert any(m.startswith("cannot play Nod: no animation 'Nod' (not loaded: ")
                   and "not valid YAML" in m for m in said)  # fmt: skip
        assert not any(m.startswith("cannot play Look around") for m in said)
        assert app.is_running
        assert app.query_one(WorkshopPanel).animations == ("Look around",)


async def test_a_capture_beside_a_bad_animation_file_is_saved_and_the_console_runs_on(
    tmp_path: Path,
) -> None:
    from creature_tui.motion.files import load_animation

    creature = _creature_with_a_bad_animation(tmp_path)
    session = unstarted_session(creature)
    app = make_app(session, tmp_path, live=False)
    script(session)
    async with app.run_test(headless=True, size=SIZE) as pilot:
        app.action_workshop_capture()  # started; the samples come by hand (nothing runs)
        targets = session.targets()
        for i in range(50):
            app._capture.record(time.monotonic(), {**targets, ("A", "0"): 1100 + 10 * i})
        await pilot.press("m")
        await wait_until(lambda: any(n.message.startswith("captured ")
                                     for n in app._notifications))  # fmt: skip
        [path] = tmp_path.glob("demo-creature.capture-*.anim.yaml")
        name = load_animation(path, creature).name
        assert name.startswith("Capture ") and name in session.animations
        assert "Look around" in session.animations and app.is_running
