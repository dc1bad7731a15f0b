"""The safety watchdog: the four readings of PROTOCOL.md's table, warnings, and the ESTOP latch."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from creature_tui.config.model import Safety, Threshold
from creature_tui.protocol import BoardSensors, DynamixelSensors, LinkState
from creature_tui.session.events import Event, LinkStateChanged, MessageReceived, SafetyAlert

# reading -> (words for a person, unit). The keys are Safety's field names, so a reading,
# its threshold in the creature file and its SafetyAlert.reading share one spelling.
READINGS: dict[str, tuple[str, str]] = {
    "motor_power_w": ("motor power in (MP_IN)", "W"),
    "board_temp_f": ("board temperature", "°F"),
    "dynamixel_temp_f": ("temperature", "°F"),
    "dynamixel_load_pct": ("load", "%"),
}
# A warning clears only this fraction of (limit - warning) below its level, so a reading
# hovering on the level (sensor noise) does not flash the banner on every sample.
CLEAR_HYSTERESIS = 0.05
_EPS = 1e-9  # hold times are compared on floats built from sums of periods


def _over(value: float, level: float) -> bool:
    """Over `level`, or not a number at all: a sensor that reads nan or inf cannot show that
    the creature is safe, so it counts as over (the hold time still has to pass)."""
    return value > level or not math.isfinite(value)


def _rank(value: float) -> float:
    # the servo to watch is the worst one, and a reading that is not a number is the worst
    return value if math.isfinite(value) else math.inf


def _raises(value: float | None, warning: float, last: float | None) -> bool:
    """Whether the good part of a partly unknown reading may stand for it: over the warning
    level and no lower than the last value (the unknown part may be the worst)."""
    if value is None or not _over(value, warning):
        return False
    return last is None or _rank(value) >= _rank(last)


@dataclass(slots=True)
class Reading:
    """One reading of one module as the watchdog last saw it."""

    module: str
    name: str  # a READINGS key
    value: float | None = None  # None: nothing to judge (not reported, all servos offline)
    source: str = ""  # the servo it came from ("D3"), for the Dynamixel readings
    t: float = 0.0  # when the value arrived
    warned: bool = False  # over the warning level since the last upward crossing
    over_since: float | None = None  # first of an unbroken run of readings over the limit

    def describe(self) -> str:
        words = READINGS[self.name][0]
        where = f"Dynamixel {self.source} {words}" if self.source else words
        return f"module {self.module} {where}"

    def shown(self) -> str:
        """The value with its unit, or what it is when it is not a number."""
        assert self.value is not None
        if not math.isfinite(self.value):
            return f"reads {self.value}, not a number,"
        return f"{self.value:.1f} {READINGS[self.name][1]}"


Values = dict[str, tuple[float | None, str]]  # reading -> (value or None, the servo it is from)


def board_readings(msg: BoardSensors) -> tuple[Values, frozenset[str]]:
    """Board temperature and MP_IN watts (None when the board reports no MP_IN rail), and the
    readings a bad field left unknown (TEMP's field, or MP_IN's when a rail field was bad)."""
    rail = msg.rails.get("MP_IN")
    unknown = {"board_temp_f"} if msg.temperature is None else set()
    if rail is None and msg.bad_fields:
        unknown.add("motor_power_w")  # the bad field may have been MP_IN, its name and all
    values: Values = {
        "board_temp_f": (msg.temperature, ""),
        "motor_power_w": (None if rail is None else float(rail[2]), ""),
    }
    return values, frozenset(unknown)


def dynamixel_readings(msg: DynamixelSensors, full_scale: float) -> tuple[Values, frozenset[str]]:
    """The hottest and the most loaded ONLINE servo; offline servos' zeros never count. A bad
    servo field leaves both partly unknown: the bad servo may have been the worst one."""
    unknown = frozenset(READINGS_OF_DSENSE if msg.bad_fields else ())
    online = [(name, r) for name, r in msg.servos.items() if r.is_online]
    if not online:
        return {"dynamixel_temp_f": (None, ""), "dynamixel_load_pct": (None, "")}, unknown
    hot_name, hot = max(online, key=lambda nr: _rank(nr[1].temperature_f))
    load_name, loaded = max(online, key=lambda nr: abs(nr[1].load))
    values: Values = {
        "dynamixel_temp_f": (float(hot.temperature_f), hot_name),
        "dynamixel_load_pct": (abs(loaded.load) * 100.0 / full_scale, load_name),
    }
    return values, unknown


READINGS_OF_DSENSE = ("dynamixel_temp_f", "dynamixel_load_pct")


class Watchdog:
    """A session listener that judges readings against a creature's Safety limits.

    `emit` receives SafetyAlert events, `estop(reason)` is called once when a limit has
    been held for its time; the watchdog then stays `tripped` until `reset()`.
    Call `check(now)` often (the session's `every` timer) so a limit is judged on time
    even when its reading stops arriving: the last value stands until a new one replaces
    it or the module's port closes.
    """

    accepts: frozenset[type] = frozenset({MessageReceived, LinkStateChanged})
    MESSAGES: frozenset[type] = frozenset({BoardSensors, DynamixelSensors})  # what it reads

    def __init__(
        self,
        safety: Safety,
        emit: Callable[[Event], None],
        estop: Callable[[str], None],
    ) -> None:
        self.safety = safety
        self._emit = emit
        self._estop = estop
        self._readings: dict[tuple[str, str], Reading] = {}
        self.tripped: str | None = None  # the ESTOP reason while latched

    def threshold(self, name: str) -> Threshold:
        threshold: Threshold = getattr(self.safety, name)
        return threshold

    def readings(self) -> list[Reading]:
        """Copies of every reading seen, sorted by module and name."""
        return [replace(r) for _, r in sorted(self._readings.items())]

    # ------------------------------------------------------------------ events
    def on_event(self, event: Event) -> None:
        if isinstance(event, MessageReceived):
            msg = event.message
            if isinstance(msg, BoardSensors):
                self._update(event.module, event.t, *board_readings(msg))
            elif isinstance(msg, DynamixelSensors):
                scale = self.safety.dynamixel_full_scale_load
                self._update(event.module, event.t, *dynamixel_readings(msg, scale))
        elif isinstance(event, LinkStateChanged) and event.state is LinkState.DISCONNECTED:
            # The port closed: the board itself stopped motion and cut torque, so its old
            # readings no longer describe a running creature. The hold starts afresh.
            for r in self._readings.values():
                if r.module == event.module:
                    r.value, r.over_since = None, None

    def _update(self, module: str, t: float, values: Values, unknown: frozenset[str]) -> None:
        """`unknown`: readings a bad field may have hidden. Their good part may raise a warning
        or start a hold; it never lowers the reading, clears a warning or breaks a hold."""
        for name, (value, source) in values.items():
            th = self.threshold(name)
            r = self._readings.get((module, name))
            partial = name in unknown
            if partial and not _raises(value, th.warning, None if r is None else r.value):
                if r is not None:  # counts toward nothing: the last reading stands, and holds
                    self._judge(r, t)
                continue
            if r is None:
                r = self._readings[(module, name)] = Reading(module, name)
            r.value, r.source, r.t = value, source, t
            if value is None:
                r.over_since = None  # nothing reported: nothing held (the warning stays)
                continue
            self._warn(r, t)
            if _over(value, th.limit):
                if r.over_since is None:
                    r.over_since = t
            elif not partial:
                r.over_since = None  # the limit must be held without a break
            self._judge(r, t)

    # ------------------------------------------------------------------ judging
    def _warn(self, r: Reading, t: float) -> None:
        assert r.value is not None
        th = self.threshold(r.name)
        unit = READINGS[r.name][1]
        if not r.warned and _over(r.value, th.warning):
            r.warned = True
            text = (
                f"{r.describe()} {r.shown()} is over its {th.warning:g} {unit} "
                f"warning level (limit {th.limit:g} {unit} for {th.hold_s:g} s)"
            )
            self._emit(SafetyAlert(t, r.name, r.value, th.warning, "warning", text, r.module))
        elif (
            r.warned
            and math.isfinite(r.value)  # -inf is no better than nan
            and r.value < th.warning - CLEAR_HYSTERESIS * (th.limit - th.warning)
        ):
            r.warned = False
            text = f"{r.describe()} {r.shown()} is back under {th.warning:g} {unit}"
            self._emit(SafetyAlert(t, r.name, r.value, th.warning, "clear", text, r.module))

    def check(self, now: float) -> None:
        """Judge every held limit at `now` (also when no reading arrived lately)."""
        for r in list(self._readings.values()):
            self._judge(r, now)

    def _judge(self, r: Reading, now: float) -> None:
        if self.tripped is not None or r.over_since is None or r.value is None:
            return
        th = self.threshold(r.name)
        if now - r.over_since + _EPS < th.hold_s:
            return
        unit = READINGS[r.name][1]
        reason = (
            f"watchdog: {r.describe()} {r.shown()} over its {th.limit:g} {unit} "
            f"limit for {th.hold_s:g} s"
        )
        self.tripped = reason
        self._estop(reason)  # first: nothing else may delay the stop
        self._emit(SafetyAlert(now, r.name, r.value, th.limit, "limit", reason, r.module))

    def reset(self, now: float) -> None:
        """Release the latch (the console's re-arm). A limit still exceeded holds from `now`."""
        self.tripped = None
        for r in self._readings.values():
            over = r.value is not None and _over(r.value, self.threshold(r.name).limit)
            r.over_since = now if over else None
