"""The link state table: exactly the legal transitions, and ESTOP's only way out."""

from __future__ import annotations

from creature_tui.protocol import TRANSITIONS, LinkEvent, LinkState

S, E = LinkState, LinkEvent

# written out again on purpose: a change to the table must be made twice, knowingly
EXPECTED = {
    (S.DISCONNECTED, E.OPENED): S.WAITING_INIT,
    (S.DISCONNECTED, E.CLOSED): S.DISCONNECTED,
    (S.WAITING_INIT, E.INIT): S.CONFIGURING,
    (S.WAITING_INIT, E.REFUSED): S.WAITING_INIT,
    (S.WAITING_INIT, E.READY): S.WAITING_INIT,
    (S.WAITING_INIT, E.ESTOP): S.ESTOPPED,
    (S.WAITING_INIT, E.CLOSED): S.DISCONNECTED,
    (S.CONFIGURING, E.INIT): S.CONFIGURING,
    (S.CONFIGURING, E.CONFIG_TIMEOUT): S.CONFIGURING,
    (S.CONFIGURING, E.REFUSED): S.WAITING_INIT,
    (S.CONFIGURING, E.READY): S.READY,
    (S.CONFIGURING, E.ESTOP): S.ESTOPPED,
    (S.CONFIGURING, E.CLOSED): S.DISCONNECTED,
    (S.READY, E.INIT): S.CONFIGURING,
    (S.READY, E.REFUSED): S.WAITING_INIT,
    (S.READY, E.READY): S.READY,
    (S.READY, E.ESTOP): S.ESTOPPED,
    (S.READY, E.CLOSED): S.DISCONNECTED,
    (S.ESTOPPED, E.ESTOP): S.ESTOPPED,
    (S.ESTOPPED, E.INIT): S.ESTOPPED,
    (S.ESTOPPED, E.READY): S.ESTOPPED,
    (S.ESTOPPED, E.OPENED): S.ESTOPPED,
    (S.ESTOPPED, E.CLOSED): S.ESTOPPED,
    (S.ESTOPPED, E.POWER_CYCLED): S.WAITING_INIT,
}


def test_table_is_exactly_the_expected_one() -> None:
    assert TRANSITIONS == EXPECTED


def test_only_a_power_cycle_ends_an_estop() -> None:
    # the firmware loops for ever after ESTOP: closing or reopening the port does not clear it
    exits = {(event, after) for (before, event), after in EXPECTED.items() if before is S.ESTOPPED}
    assert {after for _, after in exits} == {S.ESTOPPED, S.WAITING_INIT}
    assert [event for event, after in exits if after is not S.ESTOPPED] == [E.POWER_CYCLED]


def test_every_state_can_be_stopped() -> None:
    for state in S:
        if state is not S.DISCONNECTED:
            assert TRANSITIONS[(state, E.ESTOP)] is S.ESTOPPED
