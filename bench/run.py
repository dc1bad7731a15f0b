"""Run every bench/bench_*.py module's `run(quick)` in its own process; one line per figure.

python bench/run.py            # the full suite (about 18 minutes)
python bench/run.py --quick    # all of it, scaled down, in under a minute
python bench/run.py --only ingest --only frames --json out.json
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))

import common  # noqa: E402  (bench/ is not a package: its modules import each other flat)

QUICK_TIMEOUT = 120.0
NO_RUN = 3  # the child's exit status for a module without run(quick)
FULL_TIMEOUT = 1500.0


# Figure order; bench_ingest also runs before bench_console, which reuses its baseline.
ORDER = ["decoder", "ingest", "frames", "estop", "console", "memory", "startup", "record"]


def discover() -> list[str]:
    """Module names of bench/bench_*.py: the known ones in figure order, then the rest."""
    names = sorted(p.stem for p in BENCH.glob("bench_*.py"))
    rank = {f"bench_{n}": i for i, n in enumerate(ORDER)}
    return sorted(names, key=lambda n: (rank.get(n, len(ORDER)), n))


def _wanted(names: list[str], only: list[str]) -> list[str]:
    if not only:
        return names
    keys = {o.removeprefix("bench_").removesuffix(".py") for o in only}
    picked = [n for n in names if n.removeprefix("bench_") in keys]
    unknown = keys - {n.removeprefix("bench_") for n in picked}
    if unknown:
        raise SystemExit(f"run.py: no bench module {', '.join(sorted(unknown))}; have {names}")
    return picked


def _child(name: str, quick: bool, out: str) -> int:
    """In the child process: import one module, run it, write its rows as JSON."""
    module = importlib.import_module(name)
    if not callable(getattr(module, "run", None)):
        return NO_RUN  # a standalone script that shares the prefix
    rows = module.run(quick=quick)
    Path(out).write_text(json.dumps(rows, default=_jsonable))
    return 0


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)


def run_module(name: str, quick: bool, timeout: float) -> tuple[list[dict[str, Any]], str]:
    """Rows of one module run in a fresh interpreter, and an error text ('' when it worked)."""
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tmp:
        out = tmp.name
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", name, "--out", out]
    cmd += ["--quick"] if quick else []
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=common.ROOT)
        if proc.returncode == NO_RUN:
            return [], "skipped: no run(quick) in it"
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            return [], f"exit {proc.returncode}: " + " / ".join(tail)
        text = Path(out).read_text()
        return (json.loads(text) if text else []), ""
    except subprocess.TimeoutExpired:
        return [], f"timed out after {timeout:.0f} s"
    finally:
        Path(out).unlink(missing_ok=True)


def _num(value: Any, unit: str = "") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    v = float(value)
    text = f"{v:,.0f}" if abs(v) >= 100 else f"{v:,.2f}" if abs(v) >= 1 else f"{v:.3f}"
    return f"{text} {unit}".strip()


def format_row(r: dict[str, Any]) -> str:
    """figure | value unit | baseline value | ratio | target | met/MISSED/context [note]."""
    ratio = r.get("ratio")
    parts = [
        str(r.get("figure", "?")),
        _num(r.get("value"), str(r.get("unit", ""))),
        "baseline " + _num(r.get("baseline_value"), str(r.get("unit", ""))),
        "ratio " + ("-" if ratio is None else f"{float(ratio):.2f}x"),
        "target " + str(r.get("target", "-")),
        "context" if r.get("met", False) is None else "met" if r.get("met") else "MISSED",
    ]
    line = " | ".join(parts)
    return line + (f"  [{r['note']}]" if r.get("note") else "")


def run_all(names: list[str], quick: bool) -> tuple[list[dict[str, Any]], int]:
    """Run the modules one after the other, printing as they go; the rows and the failures."""
    results: list[dict[str, Any]] = []
    failed = 0
    # Modules share figures of this run through here (the readline() baseline of figure 2).
    shared = tempfile.TemporaryDirectory(prefix="creature-bench-run-")
    os.environ["BENCH_RUN_DIR"] = shared.name
    timeout = QUICK_TIMEOUT if quick else FULL_TIMEOUT
    for name in names:
        t0 = time.monotonic()
        rows, error = run_module(name, quick, timeout)
        for r in rows:
            r["module"] = name
            print(format_row(r), flush=True)
        if error.startswith("skipped"):
            print(f"{name}: {error}", flush=True)
        elif error:
            failed += 1
            print(f"{name}: FAILED ({error})", flush=True)
            results.append({"module": name, "error": error})
        results += rows
        print(f"#   {name}: {time.monotonic() - t0:.1f} s", file=sys.stderr, flush=True)
    shared.cleanup()
    return results, failed


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true", help="scaled-down run of every figure")
    p.add_argument("--only", action="append", default=[], metavar="NAME", help="e.g. ingest")
    p.add_argument("--json", metavar="OUT", help="write machine, date and every row here")
    p.add_argument("--list", action="store_true", help="list the bench modules and exit")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--out", help=argparse.SUPPRESS)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.child:
        return _child(args.child, args.quick, args.out)
    names = _wanted(discover(), args.only)
    if args.list:
        print("\n".join(names))
        return 0
    started = time.monotonic()
    waited = common.cpu_pressure_total()
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    info = common.machine()
    mode = "QUICK (scaled down)" if args.quick else "full"
    print(
        f"# creature-tui bench, {mode}, {when}; {info['nproc']} cores, {info['cpu']}, "
        f"Python {info['python']}, load {info['load']}, cpu pressure {info['cpu_pressure']}",
        flush=True,
    )
    results, failed = run_all(names, args.quick)
    total = time.monotonic() - started
    pressure = (common.cpu_pressure_total() - waited) / total * 100
    print(
        f"# {len(names)} modules in {total:.1f} s; tasks waited for a CPU {pressure:.0f} % "
        "of that time (other users of this shared machine included)",
        flush=True,
    )
    if args.json:
        doc = {"date": when, "quick": args.quick, "machine": info, "seconds": total}
        doc["cpu_pressure_during_run_percent"] = pressure
        doc["rows"] = results
        Path(args.json).write_text(json.dumps(doc, indent=2, default=_jsonable) + "\n")
    return 1 if failed else 0  # a missed target is a finding to report, not a crash


if __name__ == "__main__":
    sys.exit(main())
