"""Link reconciliation: what the host sent and received against what the board's STATS counted."""

from __future__ import annotations

import bisect
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from creature_tui.protocol import LinkState, Stats, limits
from creature_tui.session.events import (
    BadLineReceived,
    Direction,
    Event,
    Level,
    LineIO,
    LinkStateChanged,
    MessageReceived,
    Notice,
    PingMeasured,
)
from creature_tui.session.telemetry import counter_changes

# Lines sent this close before a STATS arrived may or may not be in its counters: the board
# sampled them one trip earlier. The window is twice the worst recent PING round trip,
# never under MIN_WINDOW (a USB frame and a scheduler tick) nor over MAX_WINDOW.
MIN_WINDOW = 0.1
MAX_WINDOW = 1.0
_RTTS = 10  # recent round trips remembered
# Past this without a STATS the baseline is dropped: the host's log of sent lines would
# grow without bound, and an interval of many missed STATS says nothing line by line.
MAX_INTERVAL = 300.0
_TRIM_EVERY = 512  # sent lines between trims of that log
_BOARD_COUNTERS = ("USB_MRECV", "S_PARSE", "F_PARSE", "CHKFAIL", "IN_DROP", "OUT_DROP",
                   "POS_PROC")  # fmt: skip


@dataclass(frozen=True, slots=True)
class Reconciliation:
    """One STATS interval of one module, both directions. Loss figures are lower bounds."""

    module: str
    t: float  # when this STATS arrived
    interval: float  # seconds since the previous STATS
    window: float  # the in-flight allowance at each end, seconds
    # host -> board
    sent: int  # lines the host wrote in the interval (bells are not lines)
    in_flight: int  # of those, lines within `window` of either end: counted either side
    board_received: int  # change of USB_MRECV
    board_parsed: int  # change of S_PARSE
    lost_to_board: int  # lines that cannot be in USB_MRECV even allowing for in-flight
    estimated_lost: int  # sent - USB_MRECV change: exact if both ends had as many in flight
    checksum_failed: int  # CHKFAIL
    unparsed: int  # F_PARSE
    overlong: int  # IN_DROP
    pos_sent: int
    pos_applied: int  # POS_PROC
    pos_not_applied: int
    # board -> host
    board_sent: int | None  # change of USB_SENT, when the board reports it
    received: int  # lines the host read, this STATS included
    missing: int  # board_sent - received, when positive
    out_dropped: int  # OUT_DROP
    bad_lines: int  # lines the host could not use

    @property
    def host_to_board_loss(self) -> bool:
        return bool(
            self.lost_to_board or self.checksum_failed or self.unparsed or self.overlong
            or self.pos_not_applied
        )  # fmt: skip

    @property
    def board_to_host_loss(self) -> bool:
        return bool(self.missing or self.out_dropped or self.bad_lines)

    def host_to_board_text(self) -> str:
        return (
            f"module {self.module} host->board over {self.interval:.0f} s: "
            f"{self.lost_to_board} of {self.sent} lines never counted by the board "
            f"(about {self.estimated_lost}; USB_MRECV +{self.board_received}, "
            f"{self.in_flight} in flight), "
            f"{self.checksum_failed} failed the checksum (CHKFAIL), {self.unparsed} unparsed "
            f"(F_PARSE), {self.overlong} over-long (IN_DROP); {self.pos_not_applied} of "
            f"{self.pos_sent} POS frames not applied (POS_PROC +{self.pos_applied})"
        )

    def board_to_host_text(self) -> str:
        sent = "?" if self.board_sent is None else str(self.board_sent)
        return (
            f"module {self.module} board->host over {self.interval:.0f} s: "
            f"{self.out_dropped} lines dropped by the board (OUT_DROP), {self.missing} of "
            f"{sent} sent lines missing (USB_SENT), {self.bad_lines} bad lines received"
        )


@dataclass(slots=True)
class _Module:
    sent: list[tuple[float, int, int]] = field(default_factory=list)  # (t, lines, POS) totals
    lines: int = 0
    pos: int = 0
    received: int = 0
    bad: int = 0
    rtts: deque[float] = field(default_factory=lambda: deque(maxlen=_RTTS))
    base: tuple[float, Mapping[str, int], int, int] | None = None  # t, STATS counts, rx, bad
    latest: Reconciliation | None = None

    def sent_by(self, t: float) -> tuple[int, int]:
        """Host totals (lines, POS) of everything written at or before `t`."""
        i = bisect.bisect_right(self.sent, (t, 1 << 62, 1 << 62))
        return (self.sent[i - 1][1], self.sent[i - 1][2]) if i else (0, 0)

    def window(self) -> float:
        worst = max(self.rtts, default=0.0)
        return min(MAX_WINDOW, max(MIN_WINDOW, 2.0 * worst))


class Reconciler:
    """A listener that compares each STATS interval with the host's own counts.

    `received` gives a module's lines received so far, exact at each event (a Session's
    `line_counts`), so only the lines the host sent need LineIO events.
    """

    accepts: frozenset[type] = frozenset(
        {LineIO, BadLineReceived, PingMeasured, LinkStateChanged, MessageReceived}
    )
    MESSAGES: frozenset[type] = frozenset({Stats})  # the messages it reads

    # Received lines are counted by the session (`received`): it needs LineIO only of sent ones.
    received_lines = False

    def __init__(self, emit: Callable[[Event], None], received: Callable[[str], int]) -> None:
        self._emit = emit
        self._received = received
        self._modules: dict[str, _Module] = {}

    def _mod(self, module: str) -> _Module:
        m = self._modules.get(module)
        if m is None:
            m = self._modules[module] = _Module()
        return m

    def latest(self, module: str) -> Reconciliation | None:
        m = self._modules.get(module)
        return None if m is None else m.latest

    def on_event(self, event: Event) -> None:
        if isinstance(event, LineIO):
            m = self._mod(event.module)
            if event.direction is not Direction.IN and event.raw != limits.BELL:
                m.lines += 1
                m.pos += event.raw.startswith(b"POS\t")
                m.sent.append((event.t, m.lines, m.pos))
                if m.lines % _TRIM_EVERY == 0:
                    _trim(m, event.t)
        elif isinstance(event, BadLineReceived):
            self._mod(event.module).bad += 1
        elif isinstance(event, PingMeasured):
            self._mod(event.module).rtts.append(event.rtt)
        elif isinstance(event, LinkStateChanged) and event.state is LinkState.DISCONNECTED:
            self._mod(event.module).base = None  # a new connection: a new baseline
        elif isinstance(event, MessageReceived) and isinstance(event.message, Stats):
            self._stats(event.module, event.t, event.message.values)

    def _stats(self, module: str, t: float, values: Mapping[str, int | float]) -> None:
        m = self._mod(module)
        m.received = self._received(module)
        counts = _counters(values)
        base = m.base
        if base is not None and any(k in base[1] and k not in counts for k in _BOARD_COUNTERS):
            return  # a counter's field was bad: the next STATS closes a longer interval
        m.base = (t, counts, m.received, m.bad)
        if base is None:
            return
        t0, old, rx0, bad0 = base
        changes, reset = counter_changes(old, counts)
        if reset or any(k in counts and k not in old for k in _BOARD_COUNTERS):
            return  # the board restarted its counters, or a new one appeared: unknowable
        delta = {k: int(changes.get(k, 0)) for k in (*_BOARD_COUNTERS, "USB_SENT")}
        sent_known = "USB_SENT" in counts and "USB_SENT" in old
        rx = (m.received - rx0, m.bad - bad0, delta["USB_SENT"] if sent_known else None)
        rec = m.latest = _compare(module, m, t0, t, delta, rx)
        _trim(m, t)
        if rec.host_to_board_loss:
            self._emit(Notice(module, t, Level.WARNING, rec.host_to_board_text(), "reconcile"))
        if rec.board_to_host_loss:
            self._emit(Notice(module, t, Level.WARNING, rec.board_to_host_text(), "reconcile"))


def _counters(values: Mapping[str, int | float]) -> dict[str, int]:
    """The whole-number values: a counter that came as nan or inf is no count at all."""
    return {k: v for k, v in values.items() if type(v) is int}


def _trim(m: _Module, now: float) -> None:
    """Forget sent lines no interval can ask about: before the baseline's window."""
    if m.base is not None and now - m.base[0] > MAX_INTERVAL:
        m.base = None
    start = (now if m.base is None else m.base[0]) - MAX_WINDOW
    keep = bisect.bisect_left(m.sent, (start,))
    del m.sent[: max(0, keep - 1)]  # the last line before `start` answers S(start)


def _compare(
    module: str,
    m: _Module,
    t0: float,
    t: float,
    delta: Mapping[str, int],
    rx: tuple[int, int, int | None],
) -> Reconciliation:
    """The figures of the interval (t0, t]; `rx` is (lines read, bad lines, USB_SENT change)."""
    w = m.window()
    # Host -> board: without loss the board counted everything sent up to t - w and nothing
    # sent after t; at t0 likewise. So its change is at least S(t - w) - S(t0).
    lines_t, pos_t = m.sent_by(t)
    lines_tw, pos_tw = m.sent_by(t - w)
    lines_0, pos_0 = m.sent_by(t0)
    lines_0w, _ = m.sent_by(t0 - w)
    # Board -> host is one ordered stream: every line counted in USB_SENT before the board
    # sampled this STATS reached us before the STATS itself, so no allowance is needed.
    received, bad, board_sent = rx
    return Reconciliation(
        module=module, t=t, interval=t - t0, window=w,
        sent=lines_t - lines_0, in_flight=(lines_t - lines_tw) + (lines_0 - lines_0w),
        board_received=delta["USB_MRECV"], board_parsed=delta["S_PARSE"],
        lost_to_board=max(0, (lines_tw - lines_0) - delta["USB_MRECV"]),
        estimated_lost=max(0, (lines_t - lines_0) - delta["USB_MRECV"]),
        checksum_failed=delta["CHKFAIL"], unparsed=delta["F_PARSE"],
        overlong=delta["IN_DROP"], pos_sent=pos_t - pos_0, pos_applied=delta["POS_PROC"],
        pos_not_applied=max(0, (pos_tw - pos_0) - delta["POS_PROC"]),
        board_sent=board_sent, received=received,
        missing=0 if board_sent is None else max(0, board_sent - received),
        out_dropped=delta["OUT_DROP"], bad_lines=bad,
    )  # fmt: skip
