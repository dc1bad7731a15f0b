"""The session: one core that the console and headless mode both drive, knowing no UI."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from creature_tui.errors import (
    CreatureError,
    PortBusyError,
    PortNotFoundError,
    PortPermissionError,
    TransportError,
)
from creature_tui.protocol import encode, limits
from creature_tui.session.dispatch import Dispatcher
from creature_tui.session.events import (
    ArmedChanged,
    Level,
    Notice,
    SessionError,
)
from creature_tui.session.ingest import Ingest, LineCounts
from creature_tui.session.plan import EngineOptions, ModulePlan, MotorPlan
from creature_tui.session.realtime import BULK_SLICE_NS, set_slice
from creature_tui.session.runner import EngineHandle, Mode
from creature_tui.session.telemetry import TelemetryStore

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.motion.animation import Animation
    from creature_tui.motion.playback import MotionChanged, MotionTracker

_ERRORS: dict[str, type[TransportError]] = {
    "PortNotFoundError": PortNotFoundError,
    "PortPermissionError": PortPermissionError,
    "PortBusyError": PortBusyError,
}


@dataclass(frozen=True, slots=True)
class SessionOptions:
    """How a session runs: engine timings, where the engine lives, which versions to accept."""

    engine: EngineOptions = field(default_factory=EngineOptions)
    mode: Mode = "thread"
    accepted_versions: tuple[int, ...] = tuple(limits.SUPPORTED_BOARD_VERSIONS)
    open_timeout: float = 5.0


def build_plans(
    creature: Creature | None, ports: Mapping[str, str], accepted: tuple[int, ...]
) -> list[ModulePlan]:
    """One plan per module that has a port. Raises CreatureError for a module without one."""
    plans = []
    modules = set(ports) | (set(creature.modules()) if creature else set())
    for module in sorted(modules):
        if module not in ports:
            raise CreatureError(f"module {module} has motors but no port (--port {module}=PATH)")
        motors: tuple[MotorPlan, ...] = ()
        config_line = b""
        needs_dxl = False
        if creature is not None and creature.motors_for(module):
            motors = tuple(
                MotorPlan(m.wire_pin, m.min, m.max, m.smoothing, m.default_value, m.inverted)
                for m in creature.motors_for(module)
            )
            config_line = encode(creature.config_for(module))
            needs_dxl = creature.needs_dynamixel(module)
        declared = creature.board_versions.get(module) if creature is not None else None
        if declared is not None and declared not in accepted:
            raise CreatureError(
                f"module {module}: the creature file says board version {declared}, "
                f"but this host accepts {', '.join(map(str, accepted))} (--board-version)"
            )
        plans.append(
            ModulePlan(
                module, ports[module], motors, config_line, needs_dxl, accepted, None, declared
            )
        )
    return plans


class Session(Dispatcher):
    """Connects to every module of a creature, keeps telemetry, sends frames, ESTOPs.

    Listeners subscribe before `start()`; they are called on the dispatch thread.
    """

    def __init__(
        self,
        creature: Creature | None,
        ports: Mapping[str, str],
        options: SessionOptions | None = None,
    ) -> None:
        self.options = options or SessionOptions()
        self.creature = creature
        self.plans = build_plans(creature, ports, self.options.accepted_versions)
        self.motors: dict[tuple[str, str], MotorPlan] = {
            (p.module, m.wire_pin): m for p in self.plans for m in p.motors
        }
        self._ingest = {p.module: Ingest(p.module) for p in self.plans}
        # The store reads line counts from the Ingests: no LineIO event is built for it.
        self.telemetry = TelemetryStore({m: i.counts for m, i in self._ingest.items()})
        Dispatcher.__init__(self, self.telemetry)  # the store hears every event first
        self._targets: dict[tuple[str, str], int] = {k: m.default for k, m in self.motors.items()}
        self._handle: EngineHandle | None = None
        self._thread: threading.Thread | None = None
        self._opened: dict[str, str | None] = {}
        self._open_done = threading.Event()
        self._arm_guards: list[Callable[[], str | None]] = []
        self._timers: list[list[Any]] = []  # [period, next due, callback]
        self.armed = False
        self.running = False

    @property
    def modules(self) -> list[str]:
        return [p.module for p in self.plans]

    def line_counts(self, module: str) -> LineCounts:
        """Lines and bytes received from and sent to `module` so far (KeyError if unknown).

        Exact at any event: a listener handling a message sees its line counted already.
        """
        return self._ingest[module].counts

    def every(self, period: float, callback: Callable[[float], None]) -> None:
        """Call `callback(now)` about every `period` seconds on the dispatch thread.

        For listeners that must notice what does *not* arrive (stale data, lost links).
        """
        self._timers.append([period, time.monotonic() + period, callback])

    def _run_timers(self) -> None:
        now = time.monotonic()
        for timer in self._timers:
            if now >= timer[1]:
                timer[1] = now + timer[0]
                try:
                    timer[2](now)
                except Exception as err:
                    self.emit(SessionError(None, now, f"timer failed: {err}", repr(err)))

    # ------------------------------------------------------------------ life
    def start(self, wait_open: bool = True) -> None:
        """Start the engine and, by default, wait until every port opened once.

        Raises PortNotFoundError, PortPermissionError, PortBusyError or TransportError
        when a port cannot be opened at first (the session is stopped again).
        """
        self._handle = EngineHandle(self.plans, self.options.engine, self.options.mode)
        self.running = True
        self._thread = threading.Thread(target=self._dispatch, name="creature-session", daemon=True)
        self._thread.start()
        if not wait_open:
            return
        if not self._open_done.wait(self.options.open_timeout):
            self.stop()
            raise TransportError("the ports did not open in time")
        failures = [text for text in self._opened.values() if text]
        if failures:
            kind = self._first_failure_kind
            self.stop()
            raise _ERRORS.get(kind, TransportError)(failures[0])

    def stop(self) -> None:
        """Stop frames, close every port, join the engine and the dispatch thread."""
        if self._handle is None:
            return
        handle, self._handle = self._handle, None
        handle.send("stop")
        if self._thread is not None:
            self._thread.join(5.0)
        handle.join(5.0)
        handle.close()
        self.running = False

    def __enter__(self) -> Session:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------------ intents
    def estop(self, reason: str = "operator") -> None:
        """ESTOP to every module at once, ahead of anything queued. Never blocks on a frame."""
        if self._handle is not None:
            self._handle.estop(reason)

    def set_target(self, module: str, wire_pin: str, value: float) -> int:
        """Target in the motor's own units (µs or ticks); returns the clamped value sent."""
        motor = self.motors[(module, wire_pin)]
        v = motor.clamp(value)
        self._targets[(module, wire_pin)] = v
        self._send("target", module, wire_pin, v)
        return v

    def set_fraction(self, module: str, wire_pin: str, fraction: float) -> int:
        """Target as 0..1 of the motor's range (`inverted` applied); returns the value sent."""
        return self.set_target(
            module, wire_pin, self.motors[(module, wire_pin)].from_fraction(fraction)
        )

    def go_default(self, module: str, wire_pin: str) -> int:
        return self.set_target(module, wire_pin, self.motors[(module, wire_pin)].default)

    def target(self, module: str, wire_pin: str) -> int:
        return self._targets[(module, wire_pin)]

    def add_arm_guard(self, guard: Callable[[], str | None]) -> None:
        """`guard()` returns why arming is not allowed now (e.g. a tripped watchdog), or None."""
        self._arm_guards.append(guard)

    def arm(self, reason: str = "operator") -> str | None:
        """Allow frames (once a module is READY); returns why not, when a guard refuses."""
        for guard in self._arm_guards:
            refusal = guard()
            if refusal:
                # Told through the engine so the notice takes its place in the event stream.
                self._send("notice", None, Level.WARNING.value, f"cannot arm: {refusal}", "arm")
                return refusal
        self._send("arm", True, reason)
        return None

    def disarm(self, reason: str = "operator") -> None:
        """Stop frames and hold the last positions."""
        self._send("arm", False, reason)

    def rearm(self, module: str | None = None) -> None:
        """After ESTOP: reconnect and run the handshake again (the board needs a reopen)."""
        self._send("rearm", module)

    def connect(self, module: str | None = None) -> None:
        self._send("connect", module)

    def disconnect(self, module: str | None = None) -> None:
        self._send("disconnect", module)

    def flush(self, module: str | None = None) -> None:
        """Send the bell: the board drops its partial input line."""
        self._send("flush", module)

    def _send(self, *cmd: Any) -> None:
        if self._handle is not None:
            self._handle.send(*cmd)

    # ------------------------------------------------------------------ dispatch
    def _dispatch(self) -> None:
        assert self._handle is not None
        conn = self._handle.events
        # Decoding and dispatch are bulk work: a long slice lets whatever wakes beside
        # this thread (the kernel's tty workers, the console's loop) have the CPU first.
        set_slice(BULK_SLICE_NS)
        try:
            while True:
                try:
                    if not conn.poll(0.1):
                        self._run_timers()
                        continue
                    batch = conn.recv()
                except (EOFError, OSError):
                    break
                if batch is None:
                    break
                self._handle_batch(batch)
                self._run_timers()
        except Exception as err:  # reported, never swallowed
            self.emit(SessionError(None, time.monotonic(), f"session failed: {err}", repr(err)))
        finally:
            self.running = False
            self._open_done.set()

    def _handle_batch(self, batch: Iterable[Any]) -> None:
        emit = self.emit
        for item in batch:
            if not isinstance(item, tuple):
                if isinstance(item, ArmedChanged):
                    self.armed = item.armed
                emit(item)
                continue
            kind = item[0]
            if kind == "rx":
                # Asked per chunk: without a listener that needs them (a recording), no
                # LineIO is built for a received line; one that starts gets the next chunk's.
                self._ingest[item[1]].dispatch(item[2], item[3], emit, self.wants_received_lines())
            elif kind == "tx":
                for event in self._ingest[item[1]].sent(item[2], item[3]):
                    emit(event)
            elif kind == "armed":
                self.armed = item[2]
                emit(ArmedChanged(item[1], item[2], item[3]))
            elif kind in ("opened", "open-failed"):
                self._on_open_result(item)

    def _on_open_result(self, item: tuple[Any, ...]) -> None:
        kind, module, t, text = item[:4]
        first = module not in self._opened
        if kind == "opened":
            self._opened[module] = None
            self.emit(Notice(module, t, Level.INFO, f"module {module}: {text} open", "opened"))
        else:
            if first:
                self._opened[module] = text
                self._first_failure_kind = item[4]
            self.emit(Notice(module, t, Level.ERROR, text, "open-failed"))
        if len(self._opened) == len(self.plans):
            self._open_done.set()

    _first_failure_kind = ""

    # ------------------------------------------------------------------ workshop (motion/)
    def _motion_tracker(self) -> MotionTracker:
        tracker: MotionTracker | None = self.__dict__.get("_tracker")
        if tracker is None:
            from creature_tui.motion.playback import MotionTracker

            tracker = self.__dict__["_tracker"] = MotionTracker(self._targets)
            self.subscribe(tracker)
        return tracker

    @property
    def motion(self) -> MotionChanged | None:
        """The latest pose/animation event (what plays, where it is), None before any."""
        return self._motion_tracker().latest

    @property
    def animations(self) -> dict[str, Animation]:
        """The creature's animations by name, read once. Raises ConfigError for a bad file."""
        found: dict[str, Animation] | None = self.__dict__.get("_animations")
        if found is None:
            from creature_tui.motion.files import load_animations

            anims = load_animations(self.creature) if self.creature is not None else ()
            found = self.__dict__["_animations"] = {a.name: a for a in anims}
        return found

    def go_pose(self, name: str) -> None:
        """Ramp to pose `name` over the creature's pose_time, only while armed (KeyError:
        no such pose). Motors the pose leaves out hold."""
        if self.creature is None:
            raise KeyError(name)
        from creature_tui.motion.playback import pose_playback

        playback = pose_playback(self.creature, name)
        self._motion_tracker()
        self._send("motion", playback)

    def play(self, animation: Animation | str, loop: bool | None = None) -> None:
        """Play an animation (or the creature's animation of that name; KeyError if none),
        once or looping (None: as its file says), only while armed."""
        if self.creature is None:
            raise KeyError(animation)
        anim = self.animations[animation] if isinstance(animation, str) else animation
        from creature_tui.motion.playback import animation_playback

        self._motion_tracker()
        self._send("motion", animation_playback(self.creature, anim, loop))

    def stop_motion(self) -> None:
        """Stop the pose or animation playing; the motors hold where it left them."""
        self._send("motion", None)
