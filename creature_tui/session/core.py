"""The session: one core that the console and headless mode both drive, knowing no UI."""

from __future__ import annotations

import dataclasses
import functools
import queue
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from creature_tui.errors import ConfigError, CreatureError, TransportError
from creature_tui.protocol import LinkState, encode, limits
from creature_tui.session import commands as cmd
from creature_tui.session.dispatch import Dispatcher
from creature_tui.session.events import (
    ArmedChanged,
    Level,
    LinkStateChanged,
    MotionChanged,
    Notice,
    SessionError,
    TargetsReset,
)
from creature_tui.session.ingest import Ingest, LineCounts
from creature_tui.session.link import HALTED
from creature_tui.session.plan import EngineOptions, ModulePlan, MotorPlan
from creature_tui.session.player import MotionTracker
from creature_tui.session.runner import EngineHandle, Mode
from creature_tui.session.telemetry import TelemetryStore

if TYPE_CHECKING:
    from creature_tui.config.model import Creature
    from creature_tui.motion.animation import Animation
    from creature_tui.motion.files import Animations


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
            # Dynamixels smooth on the servo (Profile Velocity, from the same setting), so
            # their targets go out raw, as the reference host sends them.
            motors = tuple(
                MotorPlan(
                    m.wire_pin,
                    m.min,
                    m.max,
                    0.0 if m.wire_pin.startswith("D") else m.smoothing,
                    m.default_value,
                    m.inverted,
                )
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
        self._targets: dict[tuple[str, str], float] = {k: m.default for k, m in self.motors.items()}
        self._handle: EngineHandle | None = None
        self._thread: threading.Thread | None = None
        self._opened: dict[str, TransportError | None] = {}
        self._open_done = threading.Event()
        self._arm_guards: list[Callable[[], str | None]] = []
        self._estops = 0  # ESTOPs sent: an arm asked before one never arms after it
        self._estop_lock = threading.Lock()
        self._timers: list[list[Any]] = []  # [period, next due, callback]
        self._states: dict[str, LinkState] = {p.module: LinkState.DISCONNECTED for p in self.plans}
        self._tracker = MotionTracker(self._targets)  # where a playback left the motors
        self.subscribe(self._tracker)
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
            waiting = [
                f"{p.port} (module {p.module})" for p in self.plans if p.module not in self._opened
            ]
            self.stop()
            raise TransportError(
                f"{', '.join(waiting) or 'the ports'}: did not open within "
                f"{self.options.open_timeout:g} s (is the host reachable?)"
            )
        failures = [err for err in self._opened.values() if err is not None]
        if failures:
            self.stop()
            raise failures[0]

    def stop(self) -> None:
        """Stop frames, close every port, join the engine and the dispatch thread."""
        if self._handle is None:
            return
        handle, self._handle = self._handle, None
        handle.send(cmd.Stop())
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
        with self._estop_lock:
            self._estops += 1
        if self._handle is not None:
            self._handle.estop(reason)

    def set_target(self, module: str, wire_pin: str, value: float) -> None:
        """Target in the motor's own units (µs or ticks), sent as it is: the engine clamps it
        into the motor's range, once, as it makes the frames (KeyError: no such motor)."""
        key = (module, wire_pin)
        if key not in self.motors:
            raise KeyError(key)
        self._targets[key] = value
        self._send(cmd.SetTarget(module, wire_pin, value))

    def set_fraction(self, module: str, wire_pin: str, fraction: float) -> None:
        """Target as 0..1 of the motor's range (`inverted` applied)."""
        self.set_target(module, wire_pin, self.motors[(module, wire_pin)].from_fraction(fraction))

    def target(self, module: str, wire_pin: str) -> float:
        """The latest target asked for (the frames carry it clamped into the range)."""
        return self._targets[(module, wire_pin)]

    def targets(self) -> dict[tuple[str, str], float]:
        """Every motor's target, (module, wire pin) -> value in its own units: a copy, as
        the session holds it now (what the operator and a playback last set)."""
        return dict(self._targets)

    def add_arm_guard(self, guard: Callable[[], str | None]) -> None:
        """`guard()` returns why arming is not allowed now (e.g. a tripped watchdog), or None."""
        self._arm_guards.append(guard)

    def arm(self, reason: str = "operator") -> str | None:
        """Allow frames (once a module is READY); returns why not, when a guard refuses."""
        estops = self._estops  # before the guards: a stop after this undoes their yes
        for guard in self._arm_guards:
            refusal = guard()
            if refusal:
                # Told through the engine so the notice takes its place in the event stream.
                self._send(cmd.PostNotice(None, Level.WARNING, f"cannot arm: {refusal}", "arm"))
                return refusal
        self._send(cmd.Arm(True, reason, estops))
        return None

    def disarm(self, reason: str = "operator") -> None:
        """Stop frames and hold the last positions."""
        self._send(cmd.Arm(False, reason))

    def halted(self) -> list[str]:
        """The modules an ESTOP halted that have not come back from a power cycle yet."""
        return [m for m, state in self._states.items() if state is LinkState.ESTOPPED]

    def rearm(self, module: str | None = None) -> str | None:
        """After an ESTOP: why arming cannot come yet (a halted board), or None.

        A real board stays halted until it is power-cycled: no reconnect clears it."""
        halted = [m for m in self.halted() if module in (None, m)]
        if not halted:
            return None
        text = f"module {', '.join(halted)}: {HALTED}"
        self._send(cmd.PostNotice(None, Level.WARNING, text, "halted"))
        return text

    def connect(self, module: str | None = None) -> None:
        self._send(cmd.Connect(module))

    def disconnect(self, module: str | None = None) -> None:
        self._send(cmd.Disconnect(module))

    def set_port(self, module: str, url: str) -> None:
        """Put `module` on the port at `url` (any pyserial URL) for the rest of the run.

        The engine disarms (every module: frames stop), closes the module's old port and
        opens the new one, where the handshake starts again; listeners hear each step as
        an event, and `plans` names the new port at once. A port that fails to open keeps
        retrying and says why, as at start. Raises KeyError for a module not driven here.
        """
        index = next((i for i, p in enumerate(self.plans) if p.module == module), None)
        if index is None:
            raise KeyError(module)
        self.plans[index] = dataclasses.replace(self.plans[index], port=url, prefer_serial=None)
        self._send(cmd.SetPort(module, url))

    def flush(self, module: str | None = None) -> None:
        """Send the bell: the board drops its partial input line."""
        self._send(cmd.Flush(module))

    def power_cycle_simulated(self, module: str | None = None) -> None:
        """Power-cycle the simulated board(s) behind `sim://` ports (the demo's stand-in for
        unplugging a real board's power after an ESTOP)."""
        self._send(cmd.PowerCycleSimulated(module))

    def _send(self, command: cmd.Command) -> None:
        if self._handle is not None:
            self._handle.send(command)

    # ------------------------------------------------------------------ dispatch
    def _dispatch(self) -> None:
        assert self._handle is not None
        handle = self._handle
        try:
            while True:
                try:
                    batch = handle.events.get(timeout=0.1)
                except queue.Empty:
                    self._run_timers()
                    if not handle.alive():
                        break  # ended without its end of stream (killed)
                    continue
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
            if isinstance(item, cmd.Received):
                # Asked per chunk: without a listener that needs them (a recording), no
                # LineIO is built for a received line.
                ingest = self._ingest[item.module]
                ingest.dispatch(item.t, item.data, emit, self.wants_received_lines())
            elif isinstance(item, cmd.Sent):
                for event in self._ingest[item.module].sent(item.t, item.data):
                    emit(event)
            elif isinstance(item, cmd.PortOpened | cmd.OpenFailed):
                self._on_open_result(item)
            else:
                if isinstance(item, ArmedChanged):
                    self.armed = item.armed
                elif isinstance(item, LinkStateChanged):
                    self._states[item.module] = item.state
                elif isinstance(item, TargetsReset):
                    for pin, value in item.targets:
                        self._targets[(item.module, pin)] = value
                emit(item)

    def _on_open_result(self, item: cmd.PortOpened | cmd.OpenFailed) -> None:
        module, t = item.module, item.t
        if isinstance(item, cmd.PortOpened):
            self._opened[module] = None
            self.emit(Notice(module, t, Level.INFO, f"module {module}: {item.url} open", "opened"))
        else:
            if module not in self._opened:
                self._opened[module] = item.error
            self.emit(Notice(module, t, Level.ERROR, str(item.error), "open-failed"))
        if len(self._opened) == len(self.plans):
            self._open_done.set()

    # ------------------------------------------------------------------ poses and animations
    @property
    def motion(self) -> MotionChanged | None:
        """The latest pose/animation event (what plays, where it is), None before any."""
        return self._tracker.latest

    @functools.cached_property
    def _animation_files(self) -> Animations:
        from creature_tui.motion.files import Animations, read_animations

        return read_animations(self.creature) if self.creature else Animations((), (), ())

    @functools.cached_property
    def animations(self) -> dict[str, Animation]:
        """The creature's animations by name, read once. A file that does not read is left
        out (`animation_problems` says why); the others load."""
        return {a.name: a for a in self._animation_files.found}

    @property
    def animation_problems(self) -> list[str]:
        """Why animation files were left out or a control plays nothing, each naming its
        file: to be said once. Empty when every file loaded."""
        return self._animation_files.problems

    def go_pose(self, name: str) -> None:
        """Ramp to pose `name` over the creature's pose_time, only while armed (KeyError:
        no such pose). Motors the pose leaves out hold."""
        from creature_tui.motion.playback import pose_playback

        if self.creature is None:
            raise KeyError(name)
        self._send(cmd.Play(pose_playback(self.creature, name)))

    def play(self, animation: Animation | str, loop: bool | None = None) -> None:
        """Play an animation (or the creature's animation of that name), once or looping
        (None: as its file says), only while armed. Raises ConfigError for a name the
        creature has no animation of (saying which files did not load)."""
        from creature_tui.motion.playback import animation_playback

        if self.creature is None:
            raise KeyError(animation)
        if isinstance(animation, str) and animation not in self.animations:
            from creature_tui.motion.files import no_animation

            raise ConfigError([no_animation(animation, self._animation_files.file_problems)])
        anim = self.animations[animation] if isinstance(animation, str) else animation
        self._send(cmd.Play(animation_playback(self.creature, anim, loop)))

    def stop_motion(self) -> None:
        """Stop the pose or animation playing; the motors hold where it left them."""
        self._send(cmd.StopMotion())


if TYPE_CHECKING:
    from creature_tui.session.api import SessionLike

    def _conforms(session: Session) -> SessionLike:
        return session  # mypy checks that a Session is what its drivers are typed against
