"""`creature-tui`: parse the command line, build the session, hand it to the console or headless."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

from creature_tui import __version__
from creature_tui.errors import CreatureError
from creature_tui.protocol import LogLevel

LOG_LEVELS = tuple(level.name.lower() for level in LogLevel)  # verbose ... fatal, by value
DEMO_PORT = "sim://?board-version=4&seed=1"


def _non_negative(refusal: str) -> Callable[[str], float]:
    """An argparse type: a number, 0 or more (else argparse prints `refusal` and exits 2)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not value >= 0:  # nan too
            raise argparse.ArgumentTypeError(f"{text!r}{refusal}")
        return value

    return parse


_seconds = _non_negative(" is not a number of seconds, 0 or more")
_speed = _non_negative(": a speed is 0 (fastest) or more")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="creature-tui",
        description="A terminal console for animatronic creatures (creature controller boards).",
    )
    p.add_argument("port", nargs="?", help="device path or URL of module A (or the only module)")
    p.add_argument(
        "--port",
        dest="ports",
        action="append",
        default=[],
        metavar="M=PATH",
        help="the port of module M (A-D); repeat for several boards",
    )
    p.add_argument(
        "--config",
        "-c",
        metavar="FILE",
        help="creature file (.yaml or .json); demo: the bundled one",
    )
    p.add_argument("--check", action="store_true", help="validate --config, print its CONFIG lines")
    p.add_argument("--demo", action="store_true", help="run against the built-in simulator")
    p.add_argument("--headless", action="store_true", help="no UI: one JSON object per event")
    p.add_argument("--duration", type=_seconds, metavar="SECONDS", help="headless: stop after this")
    p.add_argument("--disarmed", action="store_true", help="headless: do not arm on READY")
    p.add_argument("--raw-lines", action="store_true", help="headless: print every raw line too")
    p.add_argument("--pose", metavar="NAME", help="headless: go to this pose once READY, hold it")
    p.add_argument("--play", metavar="FILE", help="headless: play this animation (file or name)")
    p.add_argument("--loop", action="store_true", help="with --play: loop until stopped")
    p.add_argument("--show", action="store_true", help="console: start in show mode")
    p.add_argument("--theme", help="console theme (dark, light, high-contrast, ...)")
    p.add_argument(
        "--log-level",
        choices=LOG_LEVELS,
        default="info",
        help="console: the lowest log level shown at start (default info)",
    )
    p.add_argument("--record", metavar="FILE", help="record every line, both ways, as JSON Lines")
    p.add_argument("--replay", metavar="FILE", help="play a recording back (never opens a port)")
    p.add_argument("--speed", type=_speed, default=1.0, help="replay speed: 1 real time, 0 fastest")
    p.add_argument("--export", metavar="FILE", help="a recording to export (with --csv)")
    p.add_argument("--csv", metavar="OUT", help="where --export writes its CSV")
    p.add_argument(
        "--no-realtime",
        dest="realtime",
        action="store_false",
        help="do not ask for real-time scheduling for the link engine (SCHED_FIFO, asked for "
        "where the system allows it: root, CAP_SYS_NICE or an rtprio limit; else it runs as "
        "it is)",
    )
    p.add_argument(
        "--board-version",
        dest="versions",
        action="append",
        type=int,
        default=[],
        help="accept this board version (default 3 and 4); repeatable",
    )
    p.add_argument("--version", action="version", version=f"creature-tui {__version__}")
    return p  # fmt: skip


def _ports(args: argparse.Namespace, creature: Any) -> dict[str, str]:
    ports: dict[str, str] = dict(creature.ports) if creature is not None else {}
    for item in args.ports:
        module, sep, path = item.partition("=")
        module = module.strip().upper()
        if not sep or module not in ("A", "B", "C", "D") or not path:
            raise CreatureError(f"--port {item!r}: expected M=PATH with M one of A-D")
        ports[module] = path
    # A single port is module A, or the creature's only module whatever its letter.
    modules: tuple[str, ...] = tuple(creature.modules()) if creature is not None else ()
    only = modules[0] if len(modules) == 1 else "A"
    if args.port:
        ports[only] = args.port
    if args.demo and not ports:
        ports["A"] = DEMO_PORT
    if not ports:
        from creature_tui.transport.ports import find_board

        ports[only] = find_board()
    return ports


def _load_creature(args: argparse.Namespace) -> Any:
    from creature_tui.config import demo_creature_path, load_creature

    if args.config == "demo":  # the bundled creature, wherever the package is installed
        return load_creature(demo_creature_path())
    if args.config:
        return load_creature(args.config)
    if args.demo:
        return load_creature(demo_creature_path())
    return None


def _session(args: argparse.Namespace, creature: Any, mode: str) -> Any:
    from creature_tui.session import EngineOptions, Session, SessionOptions

    engine = EngineOptions(realtime=args.realtime)
    options = SessionOptions(engine=engine, mode=mode)  # type: ignore[arg-type]
    if args.versions:
        options = SessionOptions(engine=engine, mode=mode, accepted_versions=tuple(args.versions))  # type: ignore[arg-type]
    return Session(creature, _ports(args, creature), options)


def _export(args: argparse.Namespace) -> int:
    from creature_tui.record import export_csv
    from creature_tui.record.export import motors_path

    def warn(text: str) -> None:
        print(f"creature-tui: {text}", file=sys.stderr)

    creature = _load_creature(args) if args.config else None
    rows = export_csv(args.export, args.csv, creature=creature, warn=warn)
    motors = motors_path(args.csv)
    table = f"; motors in {motors}" if motors.exists() else ""
    print(f"{args.csv}: {rows} rows{table}", file=sys.stderr)
    return 0


def _run(args: argparse.Namespace) -> int:
    if args.check:
        if not args.config:
            raise CreatureError("--check needs --config FILE")
        from creature_tui.check import run_check

        return run_check(args.config, sys.stdout, sys.stderr)
    if args.export:
        if not args.csv:
            raise CreatureError("--export needs --csv OUT")
        return _export(args)
    creature = _load_creature(args)
    if args.replay:
        from creature_tui.record import ReplaySession

        session: Any = ReplaySession(args.replay, speed=args.speed, creature=creature)
    else:
        session = _session(args, creature, "thread" if args.headless else "process")
    recorder = None
    safety = None
    if not args.replay:
        from creature_tui.record import RecordingControl
        from creature_tui.safety.handle import install_safety

        safety = install_safety(session)
        # Subscribed once; --record starts it at once, the console's key toggles it.
        recorder = RecordingControl(
            session,
            creature_name=creature.name if creature else None,
            ports=_plan_ports(session),
            path=args.record,
        )
    # A replay is a source of events, not a session: the console and headless are told which.
    source = {"replay": session} if args.replay else {"session": session}
    try:
        if args.headless:
            from creature_tui.headless import run_headless

            motion = _motion(args, creature, session)
            return run_headless(
                **source, duration=args.duration, arm=not args.disarmed, raw_lines=args.raw_lines,
                motion=motion,
            )  # fmt: skip
        from creature_tui.ui import run_console

        live = source if args.replay else {**source, "show": args.show}
        return int(
            run_console(
                **live,
                creature=creature,
                theme=args.theme,
                recorder=recorder,
                safety=safety,
                log_level=LOG_LEVELS.index(args.log_level),
            )
        )
    finally:
        if recorder is not None:
            recorder.close()


def _motion(args: argparse.Namespace, creature: Any, session: Any) -> Any:
    """--pose / --play / --loop as a headless MotionStarter (None without them).

    Raises CreatureError for an unknown pose, a bad animation file or --disarmed with them.
    """
    if not (args.pose or args.play):
        if args.loop:
            raise CreatureError("--loop needs --play FILE")
        return None
    from creature_tui.headless import MotionStarter
    from creature_tui.motion.cli import resolve_motion

    if args.pose and args.play:
        raise CreatureError("--pose and --play: give one of them")
    if args.disarmed or args.replay:
        raise CreatureError("--pose and --play move motors: not with --disarmed or --replay")
    pose, animation = resolve_motion(creature, session, args.pose, args.play)
    if args.play:  # the creature's files were read: one that did not load is said once
        for problem in session.animation_problems:
            print(f"creature-tui: animation left out: {problem}", file=sys.stderr)
    return MotionStarter(session, pose, animation, True if args.loop else None)


def _plan_ports(session: Any) -> dict[str, str]:
    return {p.module: p.port for p in getattr(session, "plans", [])}


def _one_line(err: CreatureError) -> str:
    """The error as one line; a creature file's further problems are counted, not listed."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    if not lines:
        return type(err).__name__
    if len(lines) == 1:
        return lines[0]
    more = len(lines) - 1
    return (
        f"{lines[0]} (and {more} more problem{'s' * (more > 1)}: --check --config FILE lists them)"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """The console script. Every expected failure is one line on stderr and a non-zero exit."""
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except CreatureError as err:
        print(f"creature-tui: {_one_line(err)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # what reads our output went away (`| head`): stop, quietly
        with contextlib.suppress(OSError):  # and no second one when Python flushes at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
