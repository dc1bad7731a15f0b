"""A simulated creature controller board: the firmware model, a pty server and its CLI."""

from creature_tui.sim.board import FAULTS, SimBoard
from creature_tui.sim.options import SimOptions, options_from_query
from creature_tui.sim.pty_server import PtyBoardServer
from creature_tui.sim.receive import BoardState
from creature_tui.sim.tcp_server import TcpBoardServer

__all__ = ["FAULTS", "BoardState", "PtyBoardServer", "SimBoard", "SimOptions", "TcpBoardServer",
           "options_from_query"]  # fmt: skip
