"""ESTOP straight from Textual's input thread, before a busy UI loop gets to the key."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from textual import events
from textual.driver import Driver

# How long after the input thread sent ESTOP the app's own handler only updates the screen.
ALREADY_SENT_S = 1.0


class EstopSender:
    """Sends the operator's ESTOP once per press, from whichever thread sees the key first."""

    def __init__(self, session: Callable[[], Any]) -> None:
        self.session = session  # the current one: choosing another port replaces it
        self.sent_at = 0.0

    def from_input_thread(self) -> None:
        """Called on the driver's input thread: the session's estop() is thread-safe."""
        self.sent_at = time.monotonic()
        self.session().estop("operator (console)")

    def from_app(self) -> None:
        """Called by the app's action: send unless the input thread just did."""
        if time.monotonic() - self.sent_at > ALREADY_SENT_S:
            self.session().estop("operator (console)")


def estop_first(base: type[Driver], sender: EstopSender) -> type[Driver]:
    """`base` with the space bar turned into ESTOP on the input thread.

    Under a telemetry flood the UI loop can be a few hundred milliseconds behind; the
    input thread is not, so the ESTOP leaves then, and the key still reaches the app
    (which shows the banner and locks the sliders).
    """

    class EstopFirstDriver(base):  # type: ignore[valid-type, misc]
        def process_message(self, message: Any) -> None:
            if isinstance(message, events.Key) and message.key == "space":
                sender.from_input_thread()
            super().process_message(message)

    return EstopFirstDriver
