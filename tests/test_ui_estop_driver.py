"""The space bar's ESTOP leaves from the input thread, once per press."""

from __future__ import annotations

from typing import Any

from textual import events
from textual.driver import Driver

from creature_tui.ui.estop_driver import EstopSender, estop_first


class FakeSession:
    def __init__(self) -> None:
        self.estops: list[str] = []

    def estop(self, reason: str) -> None:
        self.estops.append(reason)


class RecordingDriver(Driver):
    """A driver base that only records what it was given (the real ones need a terminal)."""

    def __init__(self) -> None:  # no app, no terminal
        self.seen: list[Any] = []

    def process_message(self, message: Any) -> None:
        self.seen.append(message)

    def write(self, data: str) -> None: ...
    def start_application_mode(self) -> None: ...
    def disable_input(self) -> None: ...
    def stop_application_mode(self) -> None: ...


def test_space_sends_estop_on_the_input_thread_and_still_reaches_the_app() -> None:
    session = FakeSession()
    sender = EstopSender(lambda: session)
    driver = estop_first(RecordingDriver, sender)()
    space = events.Key("space", " ")
    driver.process_message(space)
    driver.process_message(events.Key("a", "a"))
    assert session.estops == ["operator (console)"]
    assert driver.seen == [space, driver.seen[1]]  # both keys go on to the app
    sender.from_app()  # the app's own handler for the same press: no second ESTOP
    assert session.estops == ["operator (console)"]


def test_the_app_sends_estop_itself_when_the_input_thread_did_not() -> None:
    session = FakeSession()
    sender = EstopSender(lambda: session)
    sender.from_app()  # the red button, or a Pilot key in tests
    assert session.estops == ["operator (console)"]
