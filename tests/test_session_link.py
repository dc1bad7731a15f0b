"""ModuleLink, sans-IO with an injected clock: handshake, refusals, heartbeat, frames, ESTOP."""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.config import example_path, load_creature
from creature_tui.errors import CreatureError
from creature_tui.protocol import (
    TRANSITIONS,
    Config,
    Estop,
    Init,
    LinkState,
    Log,
    LogLevel,
    Ping,
    Pong,
    Pos,
    Ready,
    ServoConfig,
    encode,
    limits,
    parse_host_line,
)
from creature_tui.session import (
    EngineOptions,
    LinkStateChanged,
    ModuleLost,
    ModulePlan,
    MotorPlan,
    Notice,
    PingMeasured,
    build_plans,
)
from creature_tui.session.link import ModuleLink

SERVOS = (
    MotorPlan("0", 1000, 2000, 0.0, 1500),
    MotorPlan("1", 1200, 1800, 0.9, 1200, inverted=True),
    MotorPlan("D5", 1024, 3072, 0.5, 2048),
)
CONFIG = encode(
    Config(
        (ServoConfig(0, 1000, 2000), ServoConfig(1, 1200, 1800))  # D5's field is not needed here
    )
)


def make_link(
    motors: tuple[MotorPlan, ...] = SERVOS,
    *,
    needs_dxl: bool = False,
    accepted: tuple[int, ...] = (3, 4),
    **options: float,
) -> ModuleLink:
    plan = ModulePlan("A", "/dev/null", motors, CONFIG, needs_dxl, accepted)
    return ModuleLink(plan, EngineOptions(**options))  # type: ignore[arg-type]


def ready_link(**kw: object) -> ModuleLink:
    link = make_link(**kw)  # type: ignore[arg-type]
    link.opened(0.0)
    assert link.on_message(Init(4), 0.1) == CONFIG
    link.on_message(Ready(), 0.2)
    assert link.state is LinkState.READY
    return link


def host(line: bytes) -> object:
    """The board's view of one host line (parse_host_line takes it without its newline)."""
    assert line.endswith(b"\n") and line.count(b"\n") == 1
    return parse_host_line(line[:-1])


def states(link: ModuleLink) -> list[LinkState]:
    return [e.state for e in link.events if isinstance(e, LinkStateChanged)]


def notices(link: ModuleLink, kind: str | None = None) -> list[Notice]:
    return [e for e in link.events if isinstance(e, Notice) and kind in (None, e.kind)]


# ---------------------------------------------------------------- handshake
def test_handshake_bell_config_ready_in_order() -> None:
    link = make_link()
    assert link.opened(0.0) == limits.BELL
    assert link.state is LinkState.WAITING_INIT
    assert link.frame() == b"" and link.due(0.05, 0.0) == b""  # nothing before READY
    assert link.on_message(Init(3), 0.1) == CONFIG
    assert link.state is LinkState.CONFIGURING and link.version == 3
    assert link.frame() == b""
    assert link.on_message(Ready(), 0.2) == b""
    assert states(link) == [LinkState.WAITING_INIT, LinkState.CONFIGURING, LinkState.READY]
    assert link.frame().startswith(b"POS\t")


@pytest.mark.parametrize("version", [3, 4])
def test_supported_versions_get_config(version: int) -> None:
    link = make_link()
    link.opened(0.0)
    assert link.on_message(Init(version), 0.0) == CONFIG


@pytest.mark.parametrize("version", [0, 2, 5, 99])
def test_unknown_version_is_refused_naming_it_and_nothing_is_sent(version: int) -> None:
    link = make_link()
    link.opened(0.0)
    out = [link.on_message(Init(version), t / 10) for t in range(5)]  # INIT repeats
    out += [link.due(t, 0.0) for t in range(10)]
    assert out == [b""] * len(out)
    assert link.frame() == b"" and link.state is LinkState.WAITING_INIT
    refused = notices(link, "refused")
    assert len(refused) == 1, "the refusal is said once, not per INIT"
    assert f"version {version}" in refused[0].text and "nothing sent" in refused[0].text


def test_accepted_versions_are_configurable() -> None:
    link = make_link(accepted=(5,))
    link.opened(0.0)
    assert link.on_message(Init(5), 0.0) == CONFIG
    link2 = make_link(accepted=(5,))
    link2.opened(0.0)
    assert link2.on_message(Init(4), 0.0) == b""
    assert "versions 5-5" in notices(link2, "refused")[0].text


def test_dynamixel_creature_on_version_3_board_is_refused() -> None:
    link = make_link(needs_dxl=True)
    link.opened(0.0)
    assert link.on_message(Init(3), 0.0) == b""
    assert link.state is LinkState.WAITING_INIT
    text = notices(link, "refused")[0].text
    assert "version 4 hardware" in text and "version 3" in text
    assert link.on_message(Init(4), 1.0) == CONFIG  # a version-4 board is fine


def test_a_board_other_than_the_creature_file_declares_is_refused() -> None:
    plan = ModulePlan("B", "/dev/null", SERVOS[:2], CONFIG, False, (3, 4), None, 3)
    link = ModuleLink(plan, EngineOptions())
    link.opened(0.0)
    assert link.on_message(Init(4), 0.0) == b""
    text = notices(link, "refused")[0].text
    assert text.startswith("module B: the board reports version 4") and "says version 3" in text
    assert link.on_message(Init(3), 1.0) == CONFIG


def test_build_plans_refuses_a_declared_version_the_host_does_not_accept() -> None:
    with pytest.raises(CreatureError, match="says board version 3, but this host accepts 4"):
        build_plans(HERON, {"A": "a", "B": "b"}, (4,))
    plans = build_plans(HERON, {"A": "a", "B": "b"}, (3, 4))
    assert [p.declared_version for p in plans] == [3, 3]


def test_config_resent_when_ready_does_not_follow() -> None:
    link = make_link(ready_timeout=2.0)
    link.opened(0.0)
    link.on_message(Init(4), 1.0)
    assert link.due(2.9, 0.0) == b""
    assert link.due(3.0, 0.0) == CONFIG
    assert link.due(4.5, 0.0) == b""  # the timeout starts again from the resend
    assert link.due(5.0, 0.0) == CONFIG
    assert len(notices(link, "config-resent")) == 2
    link.on_message(Ready(), 5.1)
    assert link.state is LinkState.READY


def test_fresh_init_while_ready_restarts_the_handshake() -> None:
    link = ready_link()
    assert link.on_message(Init(4), 5.0) == CONFIG
    assert link.state is LinkState.CONFIGURING
    assert notices(link, "board-reset")
    assert link.frame() == b"", "no POS until READY again"
    link.on_message(Ready(), 5.1)
    assert link.frame().startswith(b"POS")


def test_stale_ready_before_config_is_ignored() -> None:
    link = make_link()
    link.opened(0.0)
    link.on_message(Ready(), 0.0)
    assert link.state is LinkState.WAITING_INIT and link.frame() == b""


def test_no_creature_waits_and_says_so_once() -> None:
    plan = ModulePlan("A", "/dev/null")
    link = ModuleLink(plan, EngineOptions())
    link.opened(0.0)
    assert [link.on_message(Init(4), t) for t in (0.0, 1.0)] == [b"", b""]
    assert len(notices(link, "no-creature")) == 1
    assert link.state is LinkState.WAITING_INIT


def test_every_state_change_is_in_the_one_table() -> None:
    link = ready_link()
    link.on_message(Init(4), 1.0)
    link.on_message(Ready(), 1.1)
    link.estop(2.0, "test")
    link.closed(3.0, "gone")
    seen = [LinkState.DISCONNECTED, *states(link)]
    for a, b in itertools.pairwise(seen):
        assert b in {new for (old, _), new in TRANSITIONS.items() if old is a}


# ---------------------------------------------------------------- heartbeat
def test_ping_once_a_second_and_rtt() -> None:
    link = ready_link()
    pings = [t / 100 for t in range(20, 400) if link.due(t / 100, 1_700_000_000.0)]
    assert pings == [0.2, 1.2, 2.2, 3.2]  # PONGs never came: one PING a second anyway
    link2 = ready_link()
    line = link2.due(0.3, 1_700_000_000.9)
    assert host(line) == Ping(1_700_000_000)
    link2.on_message(Pong(), 0.3015)
    rtt = [e.rtt for e in link2.events if isinstance(e, PingMeasured)]
    assert rtt == [pytest.approx(0.0015)]


def test_module_silent_for_three_seconds_is_lost_then_found() -> None:
    link = ready_link(lost_after=3.0)
    t = 0.2
    while t < 3.19:
        link.due(t, 0.0)
        t = round(t + 0.01, 2)
    assert not link.lost
    link.due(3.2, 0.0)
    lost = [e for e in link.events if isinstance(e, ModuleLost)]
    assert link.lost and len(lost) == 1 and lost[0].silent_for == pytest.approx(3.0)
    link.due(4.0, 0.0)
    assert len([e for e in link.events if isinstance(e, ModuleLost)]) == 1, "said once"
    link.on_message(Pong(), 4.1)
    found = [e for e in link.events if isinstance(e, ModuleLost)][-1]
    assert not found.lost and not link.lost


# ---------------------------------------------------------------- motion
def test_frame_carries_every_motor_at_its_default() -> None:
    link = ready_link()
    assert host(link.frame()) == Pos((("0", 1500), ("1", 1200), ("D5", 2048)))


def test_smoothing_matches_the_reference_host() -> None:
    # current = lround(target * (1 - s) + current * s), on whole units, once per frame
    link = ready_link(motors=(MotorPlan("0", 1000, 2000, 0.5, 1000),))
    link.set_target("0", 2000)
    got = [dict(host(link.frame()).positions)["0"] for _ in range(4)]
    assert got == [1500, 1750, 1875, 1938]  # 1937.5 rounds away from zero, as lround does
    link = ready_link(motors=(MotorPlan("0", 1000, 2000, 0.95, 1500),))
    link.set_target("0", 1510)
    got = [dict(host(link.frame()).positions)["0"] for _ in range(50)]
    assert got[0] == 1501 and got[-1] == 1501  # the reference's integer state stalls here too


def test_higher_smoothing_is_smoother() -> None:
    def first_step(s: float) -> int:
        link = ready_link(motors=(MotorPlan("0", 1000, 2000, s, 1000),))
        link.set_target("0", 2000)
        return dict(host(link.frame()).positions)["0"] - 1000

    steps = [first_step(s) for s in (0.0, 0.3, 0.6, 0.9)]
    assert steps == sorted(steps, reverse=True) and steps[0] == 1000


def test_set_target_clamps_and_ignores_unknown_pins() -> None:
    link = ready_link(motors=(MotorPlan("0", 1000, 2000, 0.0, 1500),))
    cases = ((5000, 2000), (-1, 1000), (math.inf, 2000), (-math.inf, 1000), (10**400, 2000),
             (1500.5, 1501), (-(10**400), 1000))  # fmt: skip
    for value, expect in cases:
        link.set_target("0", value)
        assert dict(host(link.frame()).positions)["0"] == expect
    link.set_target("0", math.nan)
    assert dict(host(link.frame()).positions)["0"] == 1500
    link.set_target("7", 1234)
    assert "7" not in link.targets


def test_from_fraction_applies_inverted() -> None:
    m = MotorPlan("0", 1000, 2000, 0.0, 1500, inverted=True)
    assert (m.from_fraction(0.0), m.from_fraction(1.0), m.from_fraction(0.25)) == (2000, 1000, 1750)
    assert m.from_fraction(math.nan) == 1500 and m.from_fraction(-3) == 2000


def test_estop_halts_until_the_board_is_power_cycled() -> None:
    link = ready_link()
    link.set_target("0", 1900)
    assert host(link.estop(1.0, "test")) == Estop()
    assert link.state is LinkState.ESTOPPED
    assert link.targets["0"] == 1500, "targets go back to their defaults"
    halted = [e for e in link.events if isinstance(e, Notice) and e.kind == "halted"]
    assert len(halted) == 1 and "power-cycle" in halted[0].text
    assert link.frame() == b"" and link.due(2.0, 0.0) == b""
    link.closed(4.0, "reopen")
    assert link.state is LinkState.ESTOPPED, "closing the port does not clear a halt"
    link.opened(4.0)
    assert link.state is LinkState.ESTOPPED, "nor does reopening it"
    assert link.on_message(Init(4), 5.0) == CONFIG, "one CONFIG per connection asks"
    assert link.on_message(Init(4), 6.0) == b"", "and only one: no CONFIG loop at a halted board"
    assert link.on_message(Ready(), 6.5) == b"", "it answered: power-cycled, and has our CONFIG"
    assert link.state is LinkState.READY and link.targets["0"] == 1500


def test_a_board_that_restarts_on_the_same_connection_is_asked_once() -> None:
    # A board halted while READY sends no INIT: one that does has restarted (a UART link
    # stays open through a power cycle). Up for a moment, its clock cannot tell.
    link = ready_link()
    link.on_message(Pong(60), 0.25)
    assert host(link.estop(0.3, "test")) == Estop()
    link.on_message(Log(0, LogLevel.DEBUG, "started asking the computer for our config"), 0.4)
    assert link.state is LinkState.ESTOPPED, "0 ms after 60: within the two tasks' jitter"
    assert link.on_message(Init(4), 0.45) == CONFIG, "one CONFIG asks"
    assert link.on_message(Init(4), 1.45) == b"", "and only one"
    assert link.on_message(Ready(), 1.5) == b"", "it answered: power-cycled, and has our CONFIG"
    assert link.state is LinkState.READY
    assert [e.kind for e in link.events if isinstance(e, Notice)][-1] == "power-cycled"


def test_a_halted_board_that_answers_nothing_stays_halted() -> None:
    link = ready_link()
    link.estop(1.0, "test")
    assert link.on_message(Init(4), 2.0) == CONFIG
    for t in (3.0, 4.0, 5.0):  # a board halted mid-handshake INITs every second, answers none
        assert link.on_message(Init(4), t) == b""
    assert link.state is LinkState.ESTOPPED and link.frame() == b""
    link.estop(6.0, "again")  # each ESTOP may ask once more
    assert link.on_message(Init(4), 7.0) == CONFIG
    assert link.state is LinkState.ESTOPPED


def test_a_board_clock_that_restarts_ends_the_halt() -> None:
    link = ready_link()
    link.estop(1.0, "test")
    link.on_message(Log(60_000, LogLevel.WARNING, "system in emergency stop state"), 2.0)
    link.on_message(Log(61_000, LogLevel.DEBUG, "sent init request"), 3.0)
    link.on_message(Log(60_980, LogLevel.INFO, "We heard the bell!"), 3.0)  # two tasks' logs
    assert link.state is LinkState.ESTOPPED, "a clock that goes on is the same halted board"
    link.on_message(Log(1_000, LogLevel.DEBUG, "sent init request"), 4.0)
    assert link.state is LinkState.WAITING_INIT
    assert [e.kind for e in link.events if isinstance(e, Notice)][-1] == "power-cycled"
    assert link.on_message(Init(4), 5.0) == CONFIG


def test_a_clock_at_its_wrap_is_not_a_power_cycle() -> None:
    link = ready_link()
    link.estop(1.0, "test")
    link.on_message(Log(2**32 - 1_000, LogLevel.WARNING, "system in emergency stop state"), 2.0)
    link.on_message(Log(3_000, LogLevel.WARNING, "system in emergency stop state"), 3.0)
    assert link.state is LinkState.ESTOPPED, "49.7 days up: the 32-bit clock wrapped"
    link.on_message(Log(100, LogLevel.DEBUG, "sent init request"), 4.0)
    assert link.state is LinkState.WAITING_INIT, "a clock that goes back soon after boot"


def test_ready_in_the_chunk_of_its_init_is_not_an_answer() -> None:
    link = make_link()
    link.opened(0.0)
    assert link.on_message(Init(4), 0.1) == CONFIG
    link.on_message(Ready(), 0.1)  # the same read: the board had not seen our CONFIG
    assert link.state is LinkState.CONFIGURING
    link.on_message(Ready(), 0.2)
    assert link.state is LinkState.READY


def test_a_board_reset_puts_every_target_back_to_its_default() -> None:
    link = ready_link()
    link.set_target("0", 1900)
    link.on_message(Init(4), 1.0)  # INIT while READY: the board reset
    assert link.targets["0"] == 1500 and link.positions()["0"] == 1500


@pytest.mark.parametrize(
    "words",
    ["started asking the computer for our configuration", "Controller reset request received"],
)
def test_a_board_that_asks_again_in_its_log_is_configured_at_once(words: str) -> None:
    # The firmware logs it as it stops taking frames; its INIT comes a second later.
    link = ready_link()
    assert link.on_message(Log(9_000, LogLevel.DEBUG, words), 5.0) == CONFIG
    assert link.state is LinkState.CONFIGURING and link.frame() == b""
    assert f"'{words}' while READY" in notices(link, "board-reset")[0].text
    assert link.on_message(Init(4), 6.0) == CONFIG, "an INIT after all: CONFIG again"
    link.on_message(Ready(), 6.1)
    assert link.on_message(Log(9_500, LogLevel.DEBUG, words), 7.0) == CONFIG


def test_other_logs_while_ready_change_nothing() -> None:
    link = ready_link()
    assert link.on_message(Log(9_000, LogLevel.DEBUG, "received ping with time: 1"), 5.0) == b""
    assert link.state is LinkState.READY


def test_a_version_4_board_that_had_frames_is_reopened_before_a_config() -> None:
    # Its resent CONFIG would release the Dynamixels, and only a connection's first frame
    # gives their torque back: the port is closed and reopened, then configured.
    link = ready_link(needs_dxl=True)
    assert link.frame().startswith(b"POS")
    assert link.on_message(Init(4), 5.0) == b"", "no CONFIG on this connection"
    assert "torque-off" in link.wants_reopen
    link.closed(5.0, "reopened")
    link.opened(5.3)
    assert link.wants_reopen == "" and link.on_message(Init(4), 6.3) == CONFIG
    link.on_message(Ready(), 6.4)
    assert link.state is LinkState.READY


def test_a_config_timeout_after_frames_reopens_too() -> None:
    link = ready_link(needs_dxl=True)
    link.frame()
    link.on_message(Init(4), 5.0)
    link.wants_reopen = ""  # as if the engine had not acted yet: the next CONFIG asks again
    assert link.due(7.0, 0.0) == b"" and link.wants_reopen


def test_no_reopen_without_frames_or_dynamixels() -> None:
    unframed = ready_link(needs_dxl=True)
    assert unframed.on_message(Init(4), 5.0) == CONFIG, "no frame yet: torque comes with one"
    servos = ready_link()
    servos.frame()
    assert servos.on_message(Init(4), 5.0) == CONFIG, "PWM servos keep their relay on"
    assert unframed.wants_reopen == servos.wants_reopen == ""


# ---------------------------------------------------------------- property: never out of range
HERON = load_creature(example_path("heron.yaml"))
HERON_PLANS = build_plans(HERON, {"A": "a", "B": "b"}, (3, 4))
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
)
_step = st.one_of(
    st.tuples(st.just("target"), st.integers(0, 9), _values),
    st.tuples(st.just("fraction"), st.integers(0, 9), _values),
    st.tuples(
        st.sampled_from(["frame", "init", "ready", "estop", "reopen"]), st.just(0), st.just(0)
    ),
)


@settings(max_examples=300, deadline=None)
@given(module=st.sampled_from([0, 1]), steps=st.lists(_step, max_size=60))
def test_no_input_puts_a_value_out_of_range_on_the_wire(
    module: int, steps: list[tuple[str, int, float]]
) -> None:
    plan = HERON_PLANS[module]
    by_pin = {m.wire_pin: m for m in plan.motors}
    link = ModuleLink(plan, EngineOptions())
    link.opened(0.0)
    link.on_message(Init(3), 0.0)
    ready = False
    for op, index, value in steps:
        motor = plan.motors[index % len(plan.motors)]
        if op == "target":
            link.set_target(motor.wire_pin, value)  # Session.set_target passes it on as it is
        elif op == "fraction":
            link.set_target(motor.wire_pin, motor.from_fraction(value))
        elif op == "init":
            link.on_message(Init(3), 0.0)
            ready = False
        elif op == "ready":
            link.on_message(Ready(), 0.0)
            ready = link.state is LinkState.READY
        elif op == "estop":
            link.estop(0.0, "property")
            ready = False
        elif op == "reopen":
            link.closed(0.0, "x")
            link.opened(0.0)
            link.on_message(Init(3), 0.0)
            ready = False
        line = link.frame()
        if not ready:
            assert line == b"", f"POS while {link.state}"
            continue
        pos = host(line)
        assert isinstance(pos, Pos)
        assert [pin for pin, _ in pos.positions] == [m.wire_pin for m in plan.motors]
        for pin, v in pos.positions:
            assert by_pin[pin].min <= v <= by_pin[pin].max, (pin, v)
