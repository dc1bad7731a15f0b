"""The session core: handshake, frames, ESTOP, telemetry and events; it never imports Textual."""

from creature_tui.session.core import Session, SessionOptions, build_plans
from creature_tui.session.events import (
    ArmedChanged,
    BadLineReceived,
    Direction,
    EstopSent,
    Event,
    Level,
    LineIO,
    LinkStateChanged,
    Listener,
    MessageReceived,
    ModuleLost,
    Notice,
    PingMeasured,
    SafetyAlert,
    SessionError,
    StaleChanged,
)
from creature_tui.session.plan import EngineOptions, ModulePlan, MotorPlan
from creature_tui.session.telemetry import ModuleTelemetry, TelemetryStore

__all__ = [
    "ArmedChanged",
    "BadLineReceived",
    "Direction",
    "EngineOptions",
    "EstopSent",
    "Event",
    "Level",
    "LineIO",
    "LinkStateChanged",
    "Listener",
    "MessageReceived",
    "ModuleLost",
    "ModulePlan",
    "ModuleTelemetry",
    "MotorPlan",
    "Notice",
    "PingMeasured",
    "SafetyAlert",
    "Session",
    "SessionError",
    "SessionOptions",
    "StaleChanged",
    "TelemetryStore",
    "build_plans",
]
