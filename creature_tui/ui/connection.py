"""The connection panel: a line per module, and its controls only while a module is not READY."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Select, Static

from creature_tui.session.telemetry import ModuleTelemetry
from creature_tui.transport.ports import list_serial_ports
from creature_tui.ui.estop import KeyButton, state_style

PORT_WIDTH = 40
ALL = "*"


def state_word(snap: ModuleTelemetry) -> str:
    """The state a person reads: waiting for INIT, configuring, READY, ESTOP, lost, disconnected."""
    return "lost" if snap.lost and snap.state != "disconnected" else snap.state


def _ms(seconds: float | None) -> str:
    return "-" if seconds is None else f"{max(0.0, seconds) * 1000:.0f}"


def rtt_text(snap: ModuleTelemetry) -> str:
    """`4 ms (4/6)`: the last PING round trip, then mean and worst; never a negative zero."""
    r = snap.rtt
    if r.last is None:
        return "- ms"
    return f"{_ms(r.last)} ms ({_ms(r.mean or 0.0)}/{_ms(r.worst)})"


class ModuleTable(Static):
    """One line per module, each cell labelled (a DataTable cost ~13 ms per repaint here)."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self._rows: dict[str, tuple[str, ...]] = {}
        self.words: dict[str, str] = {}  # module -> the state word shown (refused, ESTOP...)

    def get_row(self, module: str) -> tuple[str, ...]:
        """The cells shown for a module: module, state, version, rtt, in, out, bad, port."""
        return self._rows[module]

    def show(self, snap: ModuleTelemetry, port: str, word: str | None = None) -> None:
        state = word or state_word(snap)
        if len(port) > PORT_WIDTH:  # keep state and counters in view on a narrow terminal
            port = "…" + port[-(PORT_WIDTH - 1) :]
        cells = (snap.module, state, str(snap.version or "-"), rtt_text(snap),
                 str(snap.lines_in), str(snap.lines_out), str(snap.bad_total), port)  # fmt: skip
        if self._rows.get(snap.module) != cells:
            self._rows[snap.module] = cells
            self._draw()

    def _draw(self) -> None:
        lines = []
        for module, state, ver, rtt, lin, lout, bad, port in self._rows.values():
            lines.append(Text.assemble(
                (module, "bold"), " ", (state, state_style(state)), " " * max(1, 16 - len(state)),
                ("v", "dim"), ver.ljust(2), ("rtt ", "dim"), rtt.ljust(16),
                ("in ", "dim"), lin.ljust(8), ("out ", "dim"), lout.ljust(8),
                ("bad ", "dim"), (bad.ljust(5), "bold red" if bad != "0" else ""),
                (port, "dim"), no_wrap=True, overflow="ellipsis",
            ))  # fmt: skip
        self.update(Text("\n").join(lines), layout=len(lines) != self.size.height)


class ConnectionPanel(Vertical):
    """Collapsed to its table once every module is READY; ctrl+o opens the port dialog."""

    DEFAULT_CSS = """
    ConnectionPanel { height: auto; padding: 0 1; }
    ConnectionPanel ModuleTable { height: auto; text-wrap: nowrap; text-overflow: ellipsis; }
    ConnectionPanel #connection-hint { height: auto; color: $warning; text-style: bold; }
    ConnectionPanel > Horizontal { height: 1; }
    ConnectionPanel Button { min-width: 8; margin: 0 1 0 0; }
    ConnectionPanel.-collapsed > Horizontal { display: none; }
    """

    class PortChosen(Message):
        """The operator wants `module` on `url` (a device path or pyserial URL)."""

        def __init__(self, module: str, url: str) -> None:
            super().__init__()
            self.module = module
            self.url = url

    def __init__(self, ports: dict[str, str], live: bool = True, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.live = live  # a replay's panel has no buttons: it opens no port
        self.ports = dict(ports)
        modules = sorted(self.ports)
        self.chosen_module: str | None = modules[0] if len(modules) == 1 else None
        """The module the buttons and keys act on; None means every module."""

    def compose(self) -> ComposeResult:
        yield ModuleTable(id="modules")
        hint = Static("", id="connection-hint")
        hint.display = False
        yield hint
        if not self.live:
            return
        with Horizontal(id="connection-controls"):
            yield KeyButton("Ports… (^o)", id="ports", action="screen.ports", compact=True)
            yield KeyButton("Connect (c)", id="connect", action="screen.connect", compact=True)
            yield KeyButton("Disconnect (x)", id="disconnect", action="screen.disconnect",
                         compact=True)  # fmt: skip
            yield KeyButton("Flush (b)", id="flush", action="screen.flush", compact=True)

    def show(self, snaps: list[ModuleTelemetry], ports: dict[str, str],
             words: dict[str, str], hint: str) -> None:  # fmt: skip
        self.ports = dict(ports)
        table = self.query_one(ModuleTable)
        for snap in snaps:
            table.show(snap, ports.get(snap.module, "?"), words.get(snap.module))
        self.set_class(bool(snaps) and all(s.state == "READY" for s in snaps), "-collapsed")
        label = self.query_one("#connection-hint", Static)
        if str(label.content) != hint:
            label.update(hint)
            label.display = bool(hint)


class PortScreen(ModalScreen[tuple[str, str] | None]):
    """Put a module on another port: one found on this machine, or any pyserial URL."""

    DEFAULT_CSS = """
    PortScreen { align: center middle; }
    PortScreen > Vertical { width: 80%; max-width: 90; height: auto; border: thick $primary;
                            background: $surface; padding: 1 2; }
    PortScreen Horizontal { height: auto; margin: 1 0 0 0; }
    PortScreen Select, PortScreen Input { width: 1fr; }
    PortScreen #module-choice { width: 12; }
    PortScreen Button { margin: 0 1 0 0; }
    """
    BINDINGS = [Binding("escape", "dismiss", "Close")]

    def __init__(self, ports: dict[str, str], chosen: str | None) -> None:
        super().__init__()
        self.ports = ports
        self.chosen = chosen

    def compose(self) -> ComposeResult:
        modules = sorted(self.ports)
        choices = [(m, m) for m in modules]
        if len(modules) > 1:
            choices.insert(0, ("all", ALL))  # connect/disconnect/flush every module at once
        value = self.chosen or (choices[0][1] if choices else Select.BLANK)
        with Vertical():
            yield Static("[b]Ports[/b]  the module, then a port found here or a URL")
            with Horizontal():
                yield Select(choices, value=value, allow_blank=not choices, id="module-choice",
                             compact=True)  # fmt: skip
                yield Select(self._port_options(), prompt="ports found", id="port-pick",
                             compact=True)  # fmt: skip
            yield Input(placeholder="or a URL: socket://host:port, sim://", id="port-url")
            with Horizontal():
                yield Button("Use port", id="use-port", variant="primary", compact=True)
                yield Button("↻ rescan", id="rescan", compact=True)
                yield Button("Close (esc)", id="close", compact=True)

    def _port_options(self) -> list[tuple[str, str]]:
        found = [(f"{p.device}  {p.description}".strip(), p.device) for p in list_serial_ports()]
        known = {url for _, url in found}
        found += [(url, url) for url in self.ports.values() if url not in known]
        return found

    @property
    def module(self) -> str | None:
        value = self.query_one("#module-choice", Select).value
        return value if isinstance(value, str) and value != ALL else None

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "rescan":
            self.query_one("#port-pick", Select).set_options(self._port_options())
        elif event.button.id == "use-port":
            self._choose()
        elif event.button.id == "close":
            self.dismiss(None)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self._choose()

    def _choose(self) -> None:
        module = self.module
        if module is None:
            self.notify("choose the module to put on that port first", severity="warning")
            return
        url = self.query_one("#port-url", Input).value.strip()
        picked = self.query_one("#port-pick", Select).value
        if not url and isinstance(picked, str):
            url = picked
        if url:
            self.dismiss((module, url))
