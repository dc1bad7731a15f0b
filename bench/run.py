"""Run the bench: each bench/bench_*.py module's `run(quick)` in a fresh interpreter, in turn.

python bench/run.py                  # the ten figures of issue 17 (about 18 minutes)
python bench/run.py --quick          # all of them scaled down (about 90 s)
python bench/run.py --only console --only estop --json out.json
python bench/run.py --skip suite     # everything but the test suite
"""

from __future__ import annotations

import argparse
import datetime
import importlib
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))

import common  # noqa: E402  (bench/ is not a package: its modules import each other flat)

# In figure order; the suite last, since it is the slowest and disturbs nothing after it.
ORDER = ["decoder", "ingest", "console", "estop", "heavy", "startup", "record", "cpu", "suite"]
TIMEOUT_S = {"quick": 150.0, "full": 1500.0}


def _wanted(only: list[str], skip: list[str]) -> list[str]:
    names = only or ORDER
    unknown = sorted(set(names + skip) - set(ORDER))
    if unknown:
        raise SystemExit(f"run.py: no bench module {', '.join(unknown)}; have {', '.join(ORDER)}")
    return [n for n in ORDER if n in names and n not in skip]


def _child(name: str, quick: bool, out: str) -> int:
    """In the child interpreter: run one module, write its rows as JSON."""
    rows = importlib.import_module(f"bench_{name}").run(quick=quick)
    Path(out).write_text(json.dumps(rows, default=str))
    return 0


def run_module(name: str, quick: bool) -> tuple[list[dict[str, Any]], str]:
    """Rows of one module run in a fresh interpreter, and an error text ('' when it worked)."""
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tmp:
        out = Path(tmp.name)
    cmd = [sys.executable, __file__, "--child", name, "--out", str(out)]
    timeout = TIMEOUT_S["quick" if quick else "full"]
    try:
        proc = subprocess.run(cmd + (["--quick"] if quick else []), capture_output=True,
                              text=True, timeout=timeout, cwd=common.ROOT)  # fmt: skip
        if proc.returncode != 0:
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
            return [], f"exit {proc.returncode}: " + " / ".join(tail)
        return json.loads(out.read_text()), ""
    except subprocess.TimeoutExpired:
        return [], f"timed out after {timeout:.0f} s"
    finally:
        out.unlink(missing_ok=True)


def _num(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-" if value is None else str(value)
    v = float(value)
    if v == int(v) or abs(v) >= 100:
        return f"{v:,.0f}"
    return f"{v:.2f}" if abs(v) >= 1 else f"{v:.3f}"


def format_row(r: dict[str, Any]) -> str:
    """figure | value unit | baseline | ratio | target | met  [note]."""
    ratio = "-" if r.get("ratio") is None else f"{r['ratio']:.2f}x"
    parts = [r["figure"], f"{_num(r['value'])} {r['unit']}",
             f"baseline {_num(r.get('baseline_value'))}", f"ratio {ratio}",
             f"target {r['target']}", "met" if r["met"] else "MISSED"]  # fmt: skip
    return " | ".join(parts) + (f"  [{r['note']}]" if r.get("note") else "")


def markdown(rows: list[dict[str, Any]], quick: bool, when: str) -> str:
    """The table of BENCHMARKS.md, filled from this run."""
    label = f"quick run, {when}, not the full run" if quick else f"full run, {when}"
    out = ["| # | figure | target | value | baseline | ratio | met | how to run |",
           "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in sorted(rows, key=lambda r: int(r["figure"].split()[0])):
        number, _, figure = r["figure"].partition(" ")
        base = f"{_num(r['baseline_value'])} ({r['baseline']})" if r.get("baseline") else "-"
        ratio = "-" if r.get("ratio") is None else f"{r['ratio']:.2f}x"
        out.append(
            f"| {number} | {figure} | {r['target']} | {_num(r['value'])} {r['unit']} | {base} "
            f"| {ratio} | {'yes' if r['met'] else '**no**'} | `bench/run.py --only "
            f"{r['module']}` |"
        )
    return f"Values: {label}.\n\n" + "\n".join(out)


def run_all(names: list[str], quick: bool) -> tuple[list[dict[str, Any]], int]:
    results: list[dict[str, Any]] = []
    failed = 0
    for name in names:
        t0 = time.monotonic()
        rows, error = run_module(name, quick)
        for r in rows:
            r["module"] = name
            print(format_row(r), flush=True)
        if error:
            failed += 1
            print(f"{name}: FAILED ({error})", flush=True)
            results.append({"module": name, "error": error})
        results += rows
        print(f"#   {name}: {time.monotonic() - t0:.0f} s", file=sys.stderr, flush=True)
    return results, failed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true", help="every figure, scaled down")
    p.add_argument("--only", action="append", default=[], metavar="NAME", help=", ".join(ORDER))
    p.add_argument("--skip", action="append", default=[], metavar="NAME")
    p.add_argument("--json", metavar="OUT", help="write the machine, the date and every row")
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--out", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        return _child(args.child, args.quick, args.out)
    names = _wanted(args.only, args.skip)
    started, waited = time.monotonic(), common.cpu_pressure_total()
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    info = common.machine()
    print(f"# creature-tui bench, {'QUICK (scaled down)' if args.quick else 'full'}, {when}; "
          f"{info['nproc']} cores, {info['cpu']}, Python {info['python']}, "
          f"load {info['load']}", flush=True)  # fmt: skip
    results, failed = run_all(names, args.quick)
    total = time.monotonic() - started
    pressure = (common.cpu_pressure_total() - waited) / total * 100
    print(f"# {len(names)} modules in {total:.0f} s; some task waited for a CPU {pressure:.0f} % "
          "of that time (other users of the machine included)", flush=True)  # fmt: skip
    print("\n" + markdown([r for r in results if "figure" in r], args.quick, when))
    if args.json:
        doc = {"date": when, "quick": args.quick, "machine": info, "seconds": total,
               "cpu_pressure_percent": pressure, "rows": results}  # fmt: skip
        Path(args.json).write_text(json.dumps(doc, indent=2, default=str) + "\n")
    return 1 if failed else 0  # a missed target is a finding to report, not a failure


if __name__ == "__main__":
    sys.exit(main())
