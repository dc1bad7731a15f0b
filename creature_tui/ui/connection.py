"""The connection panel: which port, connect/disconnect/flush, and each module's link health."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Button, Input, Select, Static

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.transport.ports import list_serial_ports

PORT_WIDTH = 22
ALL = "*"
# The port goes last: it is the longest and the picker above shows it in full.
COLUMNS = ("mod", "state", "ver", "rtt ms", "in", "out", "bad", "port")
WIDTHS = (3, 16, 3, 11, 7, 7, 4, PORT_WIDTH)
_STATE_STYLE = {"READY": "bold green", "ESTOP": "bold white on red", "lost": "bold red",
                "disconnected": "dim"}  # fmt: skip


def state_word(snap: ModuleTelemetry) -> str:
    """The state a person reads: waiting for INIT, configuring, READY, ESTOP, lost, disconnected."""
    return "lost" if snap.lost and snap.state != "disconnected" else snap.state


def rtt_text(snap: ModuleTelemetry) -> str:
    r = snap.rtt
    if r.last is None:
        return "-"
    mean = r.mean or 0.0
    return f"{r.last * 1000:.0f} ({mean * 1000:.0f}/{r.worst * 1000:.0f})"


class ModuleTable(Static):
    """One line per module in fixed columns (a DataTable cost ~13 ms per repaint here)."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self._rows: dict[str, tuple[str, ...]] = {}

    def on_mount(self) -> None:
        self._draw()

    def get_row(self, module: str) -> tuple[str, ...]:
        """The cells shown for a module, in COLUMNS order."""
        return self._rows[module]

    def show(self, snap: ModuleTelemetry, port: str) -> None:
        state = state_word(snap)
        if len(port) > PORT_WIDTH:  # keep state and counters in view on a narrow terminal
            port = port[: PORT_WIDTH - 1] + "…"
        cells = (snap.module, state, str(snap.version or "-"), rtt_text(snap),
                 str(snap.lines_in), str(snap.lines_out), str(snap.bad_total), port)  # fmt: skip
        if self._rows.get(snap.module) != cells:
            self._rows[snap.module] = cells
            self._draw()

    def _draw(self) -> None:
        text = Text(no_wrap=True, overflow="ellipsis")
        text.append(_line(COLUMNS), "bold")
        for cells in self._rows.values():
            text.append("\n")
            line = _line(cells)
            text.append(line)
            state = cells[1]
            at = len(_line(cells[:1])) + 1
            text.stylize(_STATE_STYLE.get(state, "yellow"), len(text) - len(line) + at,
                         len(text) - len(line) + at + len(state))  # fmt: skip
        self.update(text, layout=len(self._rows) + 1 != self.size.height)


def _line(cells: tuple[str, ...]) -> str:
    return " ".join(c.ljust(w) for c, w in zip(cells, WIDTHS, strict=False)).rstrip()


class ConnectionPanel(Vertical):
    """Posts `PortChosen`; the connect/disconnect/flush buttons run the app's actions."""

    DEFAULT_CSS = """
    ConnectionPanel { border: round $primary; border-title-color: $primary; height: auto; }
    ConnectionPanel > Horizontal { height: auto; }
    ConnectionPanel Select { width: 1fr; }
    ConnectionPanel #port-url { width: 1fr; }
    ConnectionPanel #module-choice { width: 10; }
    ConnectionPanel Button { min-width: 8; margin: 0 1 0 0; }
    ConnectionPanel ModuleTable { height: auto; max-height: 6; padding: 0 1;
                                  text-wrap: nowrap; text-overflow: ellipsis; }
    """

    class PortChosen(Message):
        """The operator wants `module` on `url` (a device path or pyserial URL)."""

        def __init__(self, module: str, url: str) -> None:
            super().__init__()
            self.module = module
            self.url = url

    def __init__(self, ports: dict[str, str], **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.ports = dict(ports)
        self.border_title = "Connection"

    def compose(self) -> ComposeResult:
        modules = sorted(self.ports)
        choices = [(m, m) for m in modules]
        if len(modules) > 1:
            choices.insert(0, ("all", ALL))  # connect/disconnect/flush every module at once
        with Horizontal():
            yield Select(choices, value=choices[0][1] if choices else Select.BLANK,
                         allow_blank=not choices, id="module-choice", compact=True)  # fmt: skip
            yield Select(self._port_options(), prompt="ports found", id="port-pick", compact=True)
            yield Input(placeholder="or a URL: socket://host:port, sim://", id="port-url",
                        compact=True)  # fmt: skip
        with Horizontal():
            yield Button("Use port", id="use-port", compact=True)
            yield Button("Connect (c)", id="connect", action="app.connect", compact=True)
            yield Button("Disconnect (x)", id="disconnect", action="app.disconnect", compact=True)
            yield Button("Flush (b)", id="flush", action="app.flush", compact=True)
            yield Button("↻ ports", id="rescan", compact=True)
        yield ModuleTable(id="modules")

    def _port_options(self) -> list[tuple[str, str]]:
        found = [(f"{p.device}  {p.description}".strip(), p.device) for p in list_serial_ports()]
        known = {url for _, url in found}
        found += [(url, url) for url in self.ports.values() if url not in known]
        return found

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "rescan":
            self.query_one("#port-pick", Select).set_options(self._port_options())
        elif event.button.id == "use-port":
            self._choose()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        if event.input.id == "port-url":
            self._choose()

    @property
    def chosen_module(self) -> str | None:
        """The module the buttons and keys act on; None means every module."""
        value = self.query_one("#module-choice", Select).value
        return value if isinstance(value, str) and value != ALL else None

    def _choose(self) -> None:
        module = self.chosen_module
        if module is None:
            self.notify("choose the module to put on that port first", severity="warning")
            return
        url = self.query_one("#port-url", Input).value.strip()
        picked = self.query_one("#port-pick", Select).value
        if not url and isinstance(picked, str):
            url = picked
        if url:
            self.post_message(self.PortChosen(module, url))

    def show(self, snaps: list[ModuleTelemetry], ports: dict[str, str]) -> None:
        self.ports = dict(ports)
        table = self.query_one(ModuleTable)
        for snap in snaps:
            table.show(snap, ports.get(snap.module, "?"))
