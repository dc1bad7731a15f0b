"""The link state table: every legal transition, and HandshakeError for everything else."""

from __future__ import annotations

import itertools

import pytest

from creature_tui.errors import HandshakeError
from creature_tui.protocol import TRANSITIONS, LinkEvent, LinkState, next_state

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
    (S.ESTOPPED, E.CLOSED): S.DISCONNECTED,
}


def test_table_is_exactly_the_expected_one() -> None:
    assert TRANSITIONS == EXPECTED


@pytest.mark.parametrize(("key", "after"), EXPECTED.items(), ids=lambda x: str(x))
def test_legal_transition(key: tuple[LinkState, LinkEvent], after: LinkState) -> None:
    assert next_state(*key) is after


ILLEGAL = [k for k in itertools.product(LinkState, LinkEvent) if k not in EXPECTED]


@pytest.mark.parametrize(("state", "event"), ILLEGAL, ids=lambda x: str(x))
def test_illegal_transition_raises(state: LinkState, event: LinkEvent) -> None:
    with pytest.raises(HandshakeError, match="illegal transition") as info:
        next_state(state, event)
    assert event.value in str(info.value) and state.value in str(info.value)


def test_a_session_walks_the_handshake() -> None:
    state = S.DISCONNECTED
    for event in (E.OPENED, E.INIT, E.CONFIG_TIMEOUT, E.INIT, E.READY, E.ESTOP, E.CLOSED):
        state = next_state(state, event)
    assert state is S.DISCONNECTED


def test_no_way_out_of_estop_but_closing() -> None:
    exits = {after for (before, _), after in EXPECTED.items() if before is S.ESTOPPED}
    assert exits == {S.ESTOPPED, S.DISCONNECTED}
    assert (S.ESTOPPED, E.OPENED) in ILLEGAL
