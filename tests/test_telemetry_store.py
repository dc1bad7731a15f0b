"""The telemetry store keeps what the board said even before a handshake completes."""

from creature_tui.protocol import Init, LinkState
from creature_tui.session import LinkStateChanged, MessageReceived, TelemetryStore


def test_init_version_is_known_without_a_creature_file() -> None:
    store = TelemetryStore()
    store.on_event(LinkStateChanged("A", 1.0, LinkState.WAITING_INIT, "port open"))
    store.on_event(MessageReceived("A", 1.1, Init(3)))
    snap = store.snapshot("A")
    assert snap.version == 3
    assert snap.state == LinkState.WAITING_INIT.value
    assert snap.last_seen["Init"] == 1.1
