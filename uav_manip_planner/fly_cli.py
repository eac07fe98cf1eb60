"""``uav-manip-fly PLAN.json``: fly a plan in the physics flight check and write what it measured.

Writes into ``--out`` (default: the plan's folder) ``flight.json`` (the
numbers and events), ``flight.png``, ``summary.txt`` (the plan's summary and
the flight's) and ``run.mcap`` (the plan's topics and the flight's ``/sim/...``
topics; with the folder's ``tree.json`` when there is one).
Exit codes: 0 the flight passed, 1 it failed, 2 bad input (one line on stderr naming the option or
file, the field, the value and why, before any flying: an unreadable or malformed plan, one
``plan_document.document_problem`` refuses, a ``tree.json`` beside it that is not a tree, an unusable
``--out``, a ``--rate`` or ``--settle`` out of range), 3 an internal error (one line;
``UAV_MANIP_TRACEBACK=1`` prints the traceback too), 130 interrupted (Ctrl-C).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import List, Optional

from . import command_line, files, flight, plan_io

PROG = "uav-manip-fly"
MAX_RATE_HZ = 10000.0
"""Hz: the highest --rate (the flight steps about 15 000 times per second of CPU: 10 kHz is some 15 s
for a plan of 20 s)."""
MAX_SETTLE_S = 60.0
"""s: the longest --settle, the hold after the plan."""


def fly_and_write(doc: dict, out_dir: str, tree: Optional[dict] = None, record: bool = True,
                  options: flight.FlightOptions = flight.FlightOptions()) -> flight.FlightReport:
    """Fly the plan and write flight.json, flight.png, summary.txt and (``record``) run.mcap into out_dir."""
    report = flight.fly(doc, options)
    os.makedirs(out_dir, exist_ok=True)
    plan_io.write_json(os.path.join(out_dir, "flight.json"), report.as_dict())
    plan_io.atomic_write(os.path.join(out_dir, "summary.txt"),
                         (plan_io.summary_text(doc) + flight.summary_text(report)).encode())
    from . import flight_plot
    flight_plot.plot_flight(doc, report, os.path.join(out_dir, "flight.png"))
    if record:
        from . import flight_messages, recorder
        recorder.record_run(os.path.join(out_dir, "run.mcap"), doc, tree,
                            extra=flight_messages.flight_messages(doc, report))
    return report


def _at_most(hi: float, unit: str):
    """An argparse type: a finite number at most hi (FlightOptions checks its own lower limits)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: must be a number") from None
        if not (math.isfinite(value) and value <= hi):
            raise argparse.ArgumentTypeError(f"{text}: must be a finite number of at most {hi:g} {unit}")
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    p = command_line.Parser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("plan", help="a plan.json (the plan document)")
    p.add_argument("--out", type=command_line.folder, default=None, help="output folder (default: the plan's folder)")
    p.add_argument("--rate", type=_at_most(MAX_RATE_HZ, "Hz"), default=flight.FlightOptions().rate_hz,
                   help=f"simulation rate in Hz (default 240, at least 240, at most {MAX_RATE_HZ:g})")
    p.add_argument("--settle", type=_at_most(MAX_SETTLE_S, "s"), default=flight.FlightOptions().settle_s,
                   help=f"seconds the last waypoint is held after the plan (default 2, at most {MAX_SETTLE_S:g})")
    p.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    return p


def _fail(message) -> int:
    return command_line.fail(PROG, message)


def _read_json(path: str):
    """(the JSON document at path, None) or (None, why it cannot be read)."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f), None
    except (OSError, ValueError) as e:  # json.JSONDecodeError and UnicodeDecodeError are ValueErrors
        return None, str(e)


def _plan_problem(doc) -> Optional[str]:
    """What makes the document no plan to fly and write (plan_document.document_problem, then the fields the
    plan's summary in summary.txt reads), or None."""
    problem = flight.document_problem(doc)
    if problem:
        return problem
    try:
        plan_io.summary_text(doc)
    except KeyError as e:
        return f"{e.args[0]}: missing (summary.txt shows it)"
    except (TypeError, ValueError, AttributeError, IndexError) as e:
        return f"its summary (summary.txt) cannot be written: {type(e).__name__}: {e}"
    return None


def _tree_problem(tree) -> Optional[str]:
    """What makes a tree.json no tree of run.mcap (plan_io.TREE_FORMAT, its markers buildable), or None."""
    if not isinstance(tree, dict) or tree.get("format") != plan_io.TREE_FORMAT:
        found = tree.get("format") if isinstance(tree, dict) else tree
        return f"format: {found!r:.80}: not a tree document ({plan_io.TREE_FORMAT})"
    from . import messages
    try:
        messages.tree_messages(tree)
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
        return f"its nodes or path are malformed ({type(e).__name__}: {e})"
    return None


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``uav-manip-fly``; no traceback reaches the user (see the module docstring)."""
    return command_line.run(PROG, _main, argv)


def _main(argv: Optional[List[str]] = None) -> int:
    """Every input checked (the options, the plan, --out, tree.json), then the flight and its files."""
    args = build_parser().parse_args(argv)
    try:
        options = flight.FlightOptions(rate_hz=args.rate, settle_s=args.settle)
    except ValueError as e:  # its own lower limits: a rate of at least 240 Hz, a hold of 0 s or more
        return _fail(f"--rate {args.rate:g}, --settle {args.settle:g}: {e}")
    doc, why = _read_json(args.plan)
    problem = why or _plan_problem(doc)
    if problem:
        return _fail(f"{args.plan}: {problem}")
    folder = os.path.dirname(os.path.abspath(args.plan))
    out = args.out or folder
    try:
        files.check_writable_dir(out, "--out" if args.out else "--out (the plan's folder)")
    except ValueError as e:
        return _fail(e)
    tree = None
    tree_path = os.path.join(folder, "tree.json")
    if not args.no_mcap and os.path.isfile(tree_path):
        tree, why = _read_json(tree_path)
        problem = why or _tree_problem(tree)
        if problem:
            return _fail(f"{tree_path}: {problem} (it goes into run.mcap; --no-mcap flies without it)")
    from .recorder import RecorderError
    try:
        report = fly_and_write(doc, out, tree, record=not args.no_mcap, options=options)
    except (OSError, RecorderError) as e:  # the folder became unusable while flying
        return _fail(f"cannot write the results to {out}: {e}")
    print(f"flight {'passed' if report.success else 'failed'}: {report.reason}; max pose error "
          f"{report.max_pose_error:.3f}, final {report.final_pose_error:.3f}; results in {out}")
    return 0 if report.success else 1


if __name__ == "__main__":
    sys.exit(main())
