"""`creature-sim`: serve a simulated board on a pty (or a TCP port) and print its path first."""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Sequence
from types import FrameType

from creature_tui.sim.board import FAULTS
from creature_tui.sim.options import SimOptions, option_fields, option_name
from creature_tui.sim.pty_server import PtyBoardServer
from creature_tui.sim.tcp_server import TcpBoardServer, parse_listen

_METAVARS = {
    "period": "SECONDS",
    "delay": "SECONDS",
    "after": "SECONDS",
    "rate": "FRACTION",
    "flood": "LINES_PER_SECOND",
    "log": "FILE",
    "version": "2|3|4",
    "seed": "N",
}


def build_parser() -> argparse.ArgumentParser:
    """The flags, one per SimOptions field, with the same names as the sim:// options."""
    parser = argparse.ArgumentParser(
        prog="creature-sim",
        description=(
            "Simulate a creature controller board on a pseudo-terminal. The first line of "
            "output is the port path; connect any serial program (tio, minicom, creature-tui) "
            "to it. Runs until SIGINT or SIGTERM; SIGUSR1 power-cycles the board (the port "
            "stays open). Times are seconds; *-after faults count "
            "from the first time a client opens the port. The same options work as "
            "sim://?name=value URLs."
        ),
        epilog=f"faults a test can also inject at will: {', '.join(FAULTS)}",
    )
    parser.add_argument(
        "--listen",
        metavar="[HOST:]PORT",
        help="serve the board on a TCP port instead of a pty (one client at a time; the "
        "first line of output is then its socket:// URL; port 0 picks a free one; the "
        "host defaults to 127.0.0.1)",
    )
    for f in option_fields():
        flag = "--" + option_name(f.name)
        parse = f.metadata["parse"]
        metavar = _METAVARS.get(f.name.rsplit("_", 1)[-1], f.name.upper())
        default = "off" if f.default is None else f.default
        text = f.metadata["help"]
        parser.add_argument(
            flag,
            dest=f.name,
            type=parse,
            default=f.default,
            metavar=metavar,
            help=text if "default" in text else f"{text} (default: {default})",
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the simulator; returns the exit status (0 after SIGINT/SIGTERM, 2 on bad flags)."""
    args = vars(build_parser().parse_args(argv))
    listen = args.pop("listen")
    try:
        options = SimOptions(**args)
        address = parse_listen(listen) if listen is not None else None
    except ValueError as err:
        print(f"creature-sim: {err}", file=sys.stderr)
        return 2
    done = threading.Event()
    wake = threading.Event()
    cycles: list[int] = []  # SIGUSR1s not served yet

    def on_signal(signum: int, frame: FrameType | None) -> None:
        if signum == signal.SIGUSR1:
            cycles.append(signum)
        else:
            done.set()
        wake.set()

    server: PtyBoardServer | TcpBoardServer
    try:
        server = (PtyBoardServer(options) if address is None
                  else TcpBoardServer(options, *address)).start()  # fmt: skip
    except OSError as err:
        where = "a pseudo-terminal" if address is None else f"{address[0]}:{address[1]}"
        print(f"creature-sim: cannot serve on {where}: {err.strerror or err}", file=sys.stderr)
        return 1
    signals = (signal.SIGINT, signal.SIGTERM, signal.SIGUSR1)
    previous = {s: signal.signal(s, on_signal) for s in signals}
    try:
        try:  # the one line a program reads to find the board: without it, nobody can
            print(server.path if isinstance(server, PtyBoardServer) else server.url, flush=True)
        except OSError as err:
            with contextlib.suppress(OSError):  # no second error when Python flushes at exit
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            print(
                f"creature-sim: cannot write the board's address: {err.strerror}", file=sys.stderr
            )
            return 1
        # A short wait in a loop: signal handlers run between waits, and a dead board ends us.
        # The power cycle runs here, not in the handler: the board's lock may be held.
        while not done.is_set() and server.running:
            wake.wait(0.2)
            wake.clear()
            while cycles:
                cycles.pop()
                server.board.power_cycle()
                print("creature-sim: power-cycled the board", file=sys.stderr, flush=True)
    finally:
        server.stop()
        for s, handler in previous.items():
            signal.signal(s, handler)
    if server.error is not None:
        print(f"creature-sim: the board stopped: {server.error!r}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
