"""The gamepad mapping with real evdev events, and a virtual controller where uinput exists."""

from __future__ import annotations

import os
import time
from typing import Any

import pytest

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.errors import ConfigError

evdev = pytest.importorskip("evdev", reason="the gamepad extra (evdev) is not installed")
from evdev import InputEvent, ecodes  # noqa: E402

from creature_tui.puppet.gamepad import GamepadMap, GamepadReader, apply  # noqa: E402

DEMO = load_creature(demo_creature_path())
RANGES = {ecodes.ABS_X: (0, 255), ecodes.ABS_Y: (0, 255), ecodes.ABS_RZ: (0, 1023)}


def event(kind: int, code: int, value: int) -> Any:
    return InputEvent(1, 0, kind, code, value)


def test_axes_set_their_motors_across_the_travel() -> None:
    mapping = GamepadMap(DEMO)
    assert mapping.intents(event(ecodes.EV_ABS, ecodes.ABS_X, 0), RANGES) == [
        ("set_fraction", ("A", "D1", 0.0))]  # fmt: skip
    assert mapping.intents(event(ecodes.EV_ABS, ecodes.ABS_X, 255), RANGES) == [
        ("set_fraction", ("A", "D1", 1.0))]  # fmt: skip
    # ABS_Y is inverted in the demo's mapping: up (0) is the far end
    ((name, (module, pin, f)),) = mapping.intents(event(ecodes.EV_ABS, ecodes.ABS_Y, 64), RANGES)
    assert (name, module, pin) == ("set_fraction", "A", "D2") and f == pytest.approx(1 - 64 / 255)
    assert mapping.intents(event(ecodes.EV_ABS, ecodes.ABS_HAT0X, 1), RANGES) == []


def test_buttons_do_their_actions_on_press_only() -> None:
    mapping = GamepadMap(DEMO)
    codes = (ecodes.BTN_SOUTH, ecodes.BTN_EAST, ecodes.BTN_NORTH, ecodes.BTN_MODE)
    press = {c: mapping.intents(event(ecodes.EV_KEY, c, 1), RANGES) for c in codes}
    assert press == {
        ecodes.BTN_SOUTH: [("go_pose", ("mouth_open",))],
        ecodes.BTN_EAST: [("play", ("Nod",))],
        ecodes.BTN_NORTH: [("stop_motion", ())],
        ecodes.BTN_MODE: [("estop", ("gamepad",))],
    }
    assert mapping.intents(event(ecodes.EV_KEY, ecodes.BTN_SOUTH, 0), RANGES) == []  # release
    assert mapping.intents(event(ecodes.EV_SYN, 0, 0), RANGES) == []


class Intents:
    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[Any, ...]]] = []

    def __getattr__(self, name: str) -> Any:
        return lambda *args: self.calls.append((name, args))


def test_apply_calls_the_session() -> None:
    session = Intents()
    apply(session, [("go_pose", ("rest",)), ("estop", ("gamepad",))])
    assert session.calls == [("go_pose", ("rest",)), ("estop", ("gamepad",))]


class PipePad:
    """A device as the reader uses one, over a pipe: each byte written is one queued event."""

    name = "pipe-pad"

    def __init__(self, events: list[Any]) -> None:
        self.fd, self._w = os.pipe()
        self._events = list(events)

    def capabilities(self) -> dict[int, list[Any]]:
        return {}

    def absinfo(self, code: int) -> Any:
        raise AssertionError("no axes here")

    def send(self, n: int) -> None:
        os.write(self._w, b"x" * n)

    def read(self) -> list[Any]:
        n = len(os.read(self.fd, 64))
        out, self._events = self._events[:n], self._events[n:]
        return out

    def close(self) -> None:
        os.close(self.fd)
        os.close(self._w)


def test_a_refused_button_is_said_and_the_pad_reads_on() -> None:
    class Refuses(Intents):  # a bad animation file: the session cannot play any
        def play(self, *args: Any) -> None:
            raise ConfigError(["demo.nod.anim.yaml: line 3: not valid YAML"])

    session, said = Refuses(), []
    pad = PipePad(
        [event(ecodes.EV_KEY, ecodes.BTN_EAST, 1), event(ecodes.EV_ABS, ecodes.ABS_X, -32768)]
    )
    reader = GamepadReader(session, DEMO, pad, said.append)
    try:
        pad.send(1)  # BTN_EAST: play Nod
        end = time.monotonic() + 3
        while not said and time.monotonic() < end:
            time.sleep(0.01)
        pad.send(1)  # then the stick: the reader is still there
        while not session.calls and time.monotonic() < end:
            time.sleep(0.01)
    finally:
        reader.close()
    assert said == ["gamepad pipe-pad: demo.nod.anim.yaml: line 3: not valid YAML"]
    assert session.calls == [("set_fraction", ("A", "D1", 0.0))]


@pytest.mark.usefixtures("no_leaks")
def test_the_pad_drives_the_one_session_before_and_after_a_port_switch() -> None:
    from conftest import wait_until

    from creature_tui.session import Session, SessionOptions

    url = "sim://?board-version=4&seed={}&init-delay=0.05"
    session = Session(DEMO, {"A": url.format(1)}, SessionOptions(mode="thread"))
    pad = PipePad([event(ecodes.EV_ABS, ecodes.ABS_X, v) for v in (-32768, 32767)])
    pan = session.motors[("A", "D1")]
    session.start()
    reader = GamepadReader(session, DEMO, pad)
    try:
        pad.send(1)  # the stick to one end
        wait_until(lambda: session.targets()[("A", "D1")] == pan.from_fraction(0.0))
        session.set_port("A", url.format(2))
        pad.send(1)  # and to the other, on the same session
        wait_until(lambda: session.targets()[("A", "D1")] == pan.from_fraction(1.0))
    finally:
        reader.close()
        session.stop()


async def test_the_console_closes_its_gamepad_when_it_ends(tmp_path: Any, monkeypatch: Any) -> None:
    from test_ui_support import make_app, unstarted_session

    from creature_tui.puppet import gamepad

    pad = PipePad([])
    monkeypatch.setattr(gamepad, "available", lambda: True)
    monkeypatch.setattr(gamepad, "find_device", lambda creature: pad)
    app = make_app(unstarted_session(DEMO), tmp_path)
    async with app.run_test(headless=True, size=(120, 40)):
        assert app.workbench is not None
        reader = app.workbench.gamepad
        assert isinstance(reader, GamepadReader) and reader._thread.is_alive()
    assert not reader._thread.is_alive() and app.workbench.gamepad is None
    with pytest.raises(OSError):
        os.fstat(pad.fd)  # the device is closed with it


NO_UINPUT = "no writable /dev/uinput here: the virtual controller needs it"


@pytest.mark.skipif(not os.access("/dev/uinput", os.W_OK), reason=NO_UINPUT)
def test_a_virtual_controller_drives_the_session() -> None:
    caps = {ecodes.EV_KEY: [ecodes.BTN_SOUTH, ecodes.BTN_MODE],
            ecodes.EV_ABS: [(ecodes.ABS_X, evdev.AbsInfo(0, 0, 255, 0, 0, 0))]}  # fmt: skip
    with evdev.UInput(caps, name="creature-test-pad") as pad:
        time.sleep(0.3)  # udev makes the event node
        device = next(evdev.InputDevice(p) for p in evdev.list_devices()
                      if evdev.InputDevice(p).name == "creature-test-pad")  # fmt: skip
        session = Intents()
        reader = GamepadReader(session, DEMO, device)
        try:
            pad.write(ecodes.EV_ABS, ecodes.ABS_X, 255)
            pad.write(ecodes.EV_KEY, ecodes.BTN_SOUTH, 1)
            pad.syn()
            end = time.monotonic() + 3
            while len(session.calls) < 2 and time.monotonic() < end:
                time.sleep(0.01)
        finally:
            reader.close()
    assert session.calls == [("set_fraction", ("A", "D1", 1.0)), ("go_pose", ("mouth_open",))]
