"""A power-cycled board ends READY whatever order its lines come in (ModuleLink, sans-IO).

The board is a small model of the firmware after a power cycle: INIT every second until a
CONFIG is taken, a READY for each CONFIG it takes, LOG lines that carry its restarted clock
whenever it likes (or none, for a board that logs at info and above). Hypothesis picks the
order; the board only takes a CONFIG the host wrote before the moment it answers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hypothesis import given, settings
from hypothesis import strategies as st

from creature_tui.protocol import Init, LinkState, Log, LogLevel, Pong, Ready
from creature_tui.session import EngineOptions, ModulePlan, MotorPlan
from creature_tui.session.link import ModuleLink

CONFIG = b"CONFIG\tSERVO 0 1000 2000\tCS 1377\n"
UPTIME_MS = 600_000  # the board had been up ten minutes when it was halted


@dataclass
class Board:
    """What the power-cycled board has and may say next."""

    link: ModuleLink
    now: float = 10.0
    clock_ms: int = 0
    configured: bool = False
    configs: list[float] = field(default_factory=list)  # when each unread CONFIG was written
    taken: int = 0

    def host_wrote(self, data: bytes) -> None:
        if data.startswith(b"CONFIG"):
            self.configs.append(self.now)

    def say(self, msg: object) -> None:
        self.host_wrote(self.link.on_message(msg, self.now))  # type: ignore[arg-type]

    def step(self, action: str, dt: float) -> None:
        self.now += dt
        self.clock_ms += int(dt * 1000)
        if action == "log":
            self.say(Log(self.clock_ms, LogLevel.DEBUG, "a line with the board's time"))
        elif action == "init" and not self.configured:
            self.say(Init(4))
        elif action == "take" and self.configs and self.configs[0] < self.now:
            self.configs.pop(0)  # the firmware answers every CONFIG it reads
            self.configured, self.taken = True, self.taken + 1
            self.say(Ready())
        elif action == "tick":
            self.host_wrote(self.link.due(self.now, 0.0))

    def run_on(self, seconds: float, logs: bool) -> None:
        """The board as it runs by itself: INIT each second until configured, answers."""
        for _ in range(int(seconds / 0.5)):
            self.step("tick", 0.5)
            self.step("take", 0.0)
            if self.now % 1.0 < 0.5:
                self.step("init", 0.0)
                if logs:
                    self.step("log", 0.0)


def halted_link(asked_before: bool) -> ModuleLink:
    plan = ModulePlan("A", "/dev/null", (MotorPlan("0", 1000, 2000, 0.0, 1500),), CONFIG)
    link = ModuleLink(plan, EngineOptions())
    link.opened(0.0)
    link.on_message(Init(4), 1.0)
    link.on_message(Ready(), 1.1)
    link.on_message(Pong(UPTIME_MS), 2.0)
    link.estop(3.0, "test")
    if asked_before:  # reopened while halted: its INIT got the one CONFIG, which it ignored
        link.closed(4.0, "reopen")
        link.opened(4.0)
        assert link.on_message(Init(4), 5.0) == CONFIG
    assert link.state is LinkState.ESTOPPED
    return link


_action = st.tuples(
    st.sampled_from(["log", "init", "take", "tick"]), st.sampled_from([0.0, 0.01, 0.3, 1.0, 2.5])
)


@settings(max_examples=400, deadline=None)
@given(
    asked_before=st.booleans(),
    logs=st.booleans(),
    actions=st.lists(_action, max_size=25),
)
def test_a_power_cycled_board_ends_ready_whatever_the_order(
    asked_before: bool, logs: bool, actions: list[tuple[str, float]]
) -> None:
    board = Board(halted_link(asked_before))
    for action, dt in actions:
        if action == "log" and not logs:
            action = "tick"  # a board that logs at info and above says nothing timed unasked
        board.step(action, dt)
    board.run_on(15.0, logs)
    assert board.link.state is LinkState.READY, board
    assert board.taken >= 1


def test_init_before_the_restarted_clock_then_ready() -> None:
    # The order of issue 27: INIT, our CONFIG, then a LOG with the restarted clock, then READY.
    board = Board(halted_link(asked_before=False))
    board.step("init", 1.0)
    assert board.configs, "the halted module asks with one CONFIG"
    board.step("log", 0.05)  # "[D] received a config message" at 1050 ms: a power cycle
    board.step("take", 0.01)
    assert board.link.state is LinkState.READY


def test_a_halted_board_is_asked_again_after_a_while() -> None:
    # Asked once while halted (the CONFIG was lost), then power-cycled: a board that logs at
    # info says nothing timed before its INIT, so only a new ask can tell it came back.
    board = Board(halted_link(asked_before=True), now=5.0)  # asked at 5.0
    asked = [board.now]
    for _ in range(8):
        before = len(board.configs)
        board.step("init", 1.0)
        if len(board.configs) > before:
            asked.append(board.now)
    assert len(asked) == 2 and asked[1] - asked[0] >= 5.0, asked
    board.step("take", 0.1)
    assert board.link.state is LinkState.READY
