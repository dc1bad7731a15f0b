"""The simulator's options: one frozen dataclass, shared by the CLI flags and `sim://` URLs."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qsl, urlsplit

from creature_tui.protocol import limits

LOG_LEVELS = ("verbose", "debug", "info", "warning", "error", "fatal")  # as LogLevel orders them


def _opt(default: Any, parse: Callable[[str], Any], help_text: str) -> Any:
    # One place per option for its default, its parser and its help, so that the CLI,
    # the URL handler and the docs can never disagree on names or meanings.
    return field(default=default, metadata={"parse": parse, "help": help_text})


def _maybe_float(text: str) -> float | None:
    return None if text.lower() in ("", "none", "off") else float(text)


def _maybe_str(text: str) -> str | None:
    return text or None


@dataclass(frozen=True, slots=True)
class SimOptions:
    """Everything that makes one simulated board behave as it does. Raises ValueError."""

    board_version: int = _opt(
        4, int, "hardware version the board reports (2, 3 or 4; the console takes 3-4)"
    )
    seed: int = _opt(0, int, "random seed: the same seed gives the same telemetry and faults")
    init_period: float = _opt(
        limits.INIT_RESEND_S, float, "seconds between INIT lines until a valid CONFIG"
    )
    init_delay: float | None = _opt(
        None, _maybe_float, "seconds from the port opening to the first INIT (default: one "
        "init-period, as the firmware's timer: 1.0 s)"
    )  # fmt: skip
    bsense_period: float = _opt(
        limits.BSENSE_PERIOD_S, float, "seconds between BSENSE (board sensor) lines"
    )
    msense_period: float = _opt(0.2, float, "seconds between MSENSE (PWM motor) lines")
    dsense_period: float = _opt(
        limits.DSENSE_PERIOD_S, float, "seconds between DSENSE (Dynamixel) lines"
    )
    stats_period: float = _opt(limits.STATS_PERIOD_S, float, "seconds between STATS lines")
    estop_warn_period: float = _opt(5.0, float, "seconds between emergency-stop reminders")
    garble_rate: float = _opt(0.0, float, "fraction (0-1) of sent lines garbled with junk bytes")
    drop_rate: float = _opt(0.0, float, "fraction (0-1) of sent characters dropped")
    overlong_after: float | None = _opt(
        None, _maybe_float, "when (seconds after the first open) to send one 5000-character line"
    )
    reset_after: float | None = _opt(
        None, _maybe_float, "when to reset the board: INIT again while configured, config lost"
    )
    reset_request_after: float | None = _opt(
        None, _maybe_float, "when the board's reset request fires (its reset pin): INIT again "
        "on the open port; the clock, the first frame and Dynamixel torque are kept"
    )  # fmt: skip
    silent_after: float | None = _opt(
        None, _maybe_float, "when the link goes silent: the board stops sending"
    )
    hangup_after: float | None = _opt(
        None, _maybe_float, "when the board side hangs up the port (the client's port errors)"
    )
    dxl_offline_after: float | None = _opt(
        None, _maybe_float, "when the first Dynamixel goes offline (reports zeros, online 0)"
    )
    overpower_after: float | None = _opt(
        None, _maybe_float, "when motor power in (MP_IN) goes over 30 W"
    )
    overheat_after: float | None = _opt(
        None, _maybe_float, "when the board temperature goes over 200 F"
    )
    log_level: str = _opt(
        "debug", str.lower, "the lowest level of LOG line the board sends: verbose, debug (the "
        "firmware's default), info, warning, error or fatal"
    )  # fmt: skip
    flood: float = _opt(0.0, float, "extra mixed lines per second, spread evenly (benchmarks)")
    timing_log: str | None = _opt(
        None, _maybe_str, "append '<monotonic_ns>\\t<type>' per host line received to FILE"
    )

    def __post_init__(self) -> None:
        if self.board_version not in (2, 3, 4):
            raise ValueError(
                f"board-version must be 3 or 4 (or 2, the older hardware), not {self.board_version}"
            )
        if self.init_delay is not None and not self.init_delay >= 0:
            raise ValueError("init-delay must be 0 seconds or more")
        for name in ("init_period", "bsense_period", "msense_period", "dsense_period"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{option_name(name)} must be above 0 seconds")
        if not (self.stats_period > 0 and self.estop_warn_period > 0):
            raise ValueError("stats-period and estop-warn-period must be above 0 seconds")
        for name in ("garble_rate", "drop_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{option_name(name)} must be between 0 and 1")
        if self.log_level not in LOG_LEVELS:
            raise ValueError(f"log-level must be one of {', '.join(LOG_LEVELS)}")
        if self.flood < 0:
            raise ValueError("flood must be 0 or more lines per second")

    @property
    def lowest_log(self) -> int:
        """The LogLevel value of the lowest level sent."""
        return LOG_LEVELS.index(self.log_level)

    @property
    def first_init_delay(self) -> float:
        """Seconds from an open (or a power cycle) to the first INIT."""
        return self.init_period if self.init_delay is None else self.init_delay


def option_name(field_name: str) -> str:
    """The public (CLI and URL) spelling of a field: `stats_period` -> `stats-period`."""
    return field_name.replace("_", "-")


def option_fields() -> list[dataclasses.Field[Any]]:
    """The option fields, in declaration order, each with `parse` and `help` metadata."""
    return list(dataclasses.fields(SimOptions))


def options_from_query(query: str) -> SimOptions:
    """SimOptions from `a-b=1&c=2`, `?a-b=1` or a whole `sim://…?a-b=1` URL.

    Raises ValueError naming an unknown option or a bad value.
    """
    if "://" in query:
        query = urlsplit(query).query
    query = query.lstrip("?")
    known = {option_name(f.name): f for f in option_fields()}
    values: dict[str, Any] = {}
    for key, text in parse_qsl(query, keep_blank_values=True, strict_parsing=bool(query)):
        spec = known.get(key.replace("_", "-"))
        if spec is None:
            raise ValueError(
                f"unknown sim:// option {key!r}; known options: {', '.join(sorted(known))}"
            )
        try:
            values[spec.name] = spec.metadata["parse"](text)
        except ValueError as err:
            raise ValueError(f"sim:// option {key!r}: bad value {text!r} ({err})") from err
    return SimOptions(**values)
