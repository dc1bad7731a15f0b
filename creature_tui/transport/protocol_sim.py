"""`sim://?option=value…`: a pyserial port whose far end is a simulated board on a pty."""

from __future__ import annotations

import serial
import serial.serialposix

from creature_tui.sim.board import SimBoard
from creature_tui.sim.options import options_from_query
from creature_tui.sim.pty_server import PtyBoardServer


class Serial(serial.serialposix.Serial):
    """A real POSIX port on a pty slave, served by a PtyBoardServer started on open().

    `fileno()`, select, `in_waiting` and `cancel_read()` all work as on a device. Option
    names are the `creature-sim` flags without the dashes in front, e.g.
    `sim://?board-version=3&seed=1&stats-period=2&overheat-after=5`.
    """

    _sim_server: PtyBoardServer | None = None

    def open(self) -> None:
        """Start the simulated board and open its port.

        Raises ValueError for an unknown option or a bad value, SerialException if the
        pty cannot be opened.
        """
        if self.port is None:
            raise serial.SerialException("Port must be configured before it can be used.")
        if self.is_open:
            raise serial.SerialException("Port is already open.")
        url = str(self.port)
        if not url.lower().startswith("sim://"):
            raise serial.SerialException(f"expected a URL starting with sim://, not {url!r}")
        options = options_from_query(url)
        server = PtyBoardServer(options).start()
        self.portstr = server.path  # serialposix opens self.portstr; self.port stays the URL
        try:
            super().open()
        except BaseException:
            server.stop()
            raise
        finally:
            self.portstr = url
        self._sim_server = server

    def close(self) -> None:
        """Close the port, then stop the simulated board."""
        try:
            super().close()
        finally:
            server, self._sim_server = self._sim_server, None
            if server is not None:
                server.stop()

    @property
    def sim_server(self) -> PtyBoardServer:
        """The running server (raises SerialException while the port is closed)."""
        if self._sim_server is None:
            raise serial.SerialException("sim:// port is not open")
        return self._sim_server

    @property
    def sim_board(self) -> SimBoard:
        """The simulated board behind this port: counters, inject(), and power_cycle(),
        which any thread may call (the pty stays open; INIT comes again)."""
        return self.sim_server.board
