"""A game controller (Linux evdev) as intents: axes to motor travel, buttons to actions.

Optional: `pip install 'creature-tui[gamepad]'` brings `evdev`. The mapping is pure (an
`evdev.InputEvent` and the axis ranges in, session intents out); `GamepadReader` is the
one thread that reads a device and hands its intents to the session, through the session's
public intents only (`set_fraction`, `go_pose`, `play`, `stop_motion`, `estop`).
"""

from __future__ import annotations

import selectors
import threading
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from creature_tui.errors import CreatureError

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.session.api import SessionLike

Intent = tuple[str, tuple[Any, ...]]  # (session method, its arguments)
EV_KEY, EV_ABS = 1, 3  # linux/input-event-codes.h: fixed by the kernel ABI
_ACTIONS = {"pose": "go_pose", "play": "play", "stop": "stop_motion", "estop": "estop"}


def available() -> bool:
    """Whether the `gamepad` extra (evdev) is installed."""
    try:
        import evdev  # type: ignore[import-not-found,unused-ignore]  # noqa: F401
    except ImportError:
        return False
    return True


class GamepadMap:
    """The creature's `controls: gamepad:` by evdev event code."""

    def __init__(self, creature: Creature) -> None:
        from evdev import ecodes  # type: ignore[import-not-found,unused-ignore]

        ws = creature.workshop
        self.axes = {ecodes.ecodes[a.axis]: (creature.motor_by_id(a.motor), a.invert)
                     for a in ws.axes if a.axis in ecodes.ecodes}  # fmt: skip
        self.buttons = {ecodes.ecodes[b.button]: b for b in ws.buttons if b.button in ecodes.ecodes}

    def intents(self, event: Any, ranges: Mapping[int, tuple[int, int]]) -> list[Intent]:
        """What one event asks of the session (nothing for events it does not map)."""
        if event.type == EV_ABS and event.code in self.axes:
            motor, invert = self.axes[event.code]
            lo, hi = ranges.get(event.code, (-32768, 32767))
            f = (event.value - lo) / (hi - lo) if hi > lo else 0.5
            f = 1.0 - f if invert else f
            return [("set_fraction", (motor.module, motor.wire_pin, min(1.0, max(0.0, f))))]
        if event.type == EV_KEY and event.value == 1 and event.code in self.buttons:
            button = self.buttons[event.code]
            args: tuple[Any, ...] = (button.target,) if button.target else ()
            if button.action == "estop":
                args = ("gamepad",)
            return [(_ACTIONS[button.action], args)]
        return []


def apply(session: SessionLike, intents: list[Intent]) -> None:
    """Call each intent's session method (one of the names `GamepadMap.intents` gives)."""
    for name, args in intents:
        getattr(session, name)(*args)


class GamepadReader:
    """Reads one evdev device in a thread and applies its intents; `close()` joins it.

    Errors (the device unplugged) go to `on_error` once, and the thread ends. An intent the
    session refuses (an animation whose file is bad) goes to `on_error` too; reading goes on.
    """

    def __init__(self, session: SessionLike, creature: Creature, device: Any,
                 on_error: Callable[[str], None] | None = None) -> None:  # fmt: skip
        self.session, self.device = session, device
        self.mapping = GamepadMap(creature)
        self.on_error = on_error
        self.ranges = {code: (device.absinfo(code).min, device.absinfo(code).max)
                       for code in self.mapping.axes
                       if code in dict(device.capabilities().get(EV_ABS, []))}  # fmt: skip
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="creature-gamepad", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        with selectors.DefaultSelector() as sel:
            sel.register(self.device.fd, selectors.EVENT_READ)
            while not self._stop.is_set():
                if not sel.select(0.2):
                    continue
                try:
                    for event in self.device.read():
                        self._apply(self.mapping.intents(event, self.ranges))
                except OSError as err:
                    if self.on_error is not None:
                        self.on_error(f"gamepad {self.device.name}: {err.strerror or err}")
                    return

    def _apply(self, intents: list[Intent]) -> None:
        try:
            apply(self.session, intents)
        except CreatureError as err:
            if self.on_error is not None:
                self.on_error(f"gamepad {self.device.name}: {err}")

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self.device.close()


def find_device(creature: Creature) -> Any:
    """The first input device with a button or axis the creature maps, or None."""
    import evdev  # type: ignore[import-not-found,unused-ignore]

    mapping = GamepadMap(creature)
    wanted = set(mapping.axes) | set(mapping.buttons)
    for path in evdev.list_devices():
        try:
            device = evdev.InputDevice(path)
        except OSError:
            continue
        caps = device.capabilities()
        codes = {
            c if isinstance(c, int) else c[0] for t in (EV_KEY, EV_ABS) for c in caps.get(t, [])
        }
        if wanted & codes:
            return device
        device.close()
    return None
