"""``uav-manip-fly PLAN.json``: fly a plan in the physics flight check and write what it measured.

Writes into ``--out`` (default: the plan's folder) ``flight.json`` (the
numbers and events), ``flight.png``, ``summary.txt`` (the plan's summary and
the flight's) and ``run.mcap`` (the plan's topics and the flight's ``/sim/...``
topics; with the folder's ``tree.json`` when there is one).
Exit codes: 0 the flight passed, 1 it failed, 2 bad input.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import List, Optional

from . import flight, plan_io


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


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="uav-manip-fly", description=__doc__.splitlines()[0])
    p.add_argument("plan", help="a plan.json (the plan document)")
    p.add_argument("--out", default=None, help="output folder (default: the plan's folder)")
    p.add_argument("--rate", type=float, default=flight.FlightOptions().rate_hz,
                   help="simulation rate in Hz (default 240, at least 240)")
    p.add_argument("--settle", type=float, default=flight.FlightOptions().settle_s,
                   help="seconds the last waypoint is held after the plan (default 2)")
    p.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    args = p.parse_args(argv)
    try:
        with open(args.plan, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        print(f"uav-manip-fly: error: {args.plan}: {e}", file=sys.stderr)
        return 2
    out = args.out or os.path.dirname(os.path.abspath(args.plan))
    tree = None
    tree_path = os.path.join(os.path.dirname(os.path.abspath(args.plan)), "tree.json")
    if os.path.isfile(tree_path):
        with open(tree_path, encoding="utf-8") as f:
            tree = json.load(f)
    try:
        options = flight.FlightOptions(rate_hz=args.rate, settle_s=args.settle)
        report = fly_and_write(doc, out, tree, record=not args.no_mcap, options=options)
    except (ValueError, KeyError, TypeError) as e:
        print(f"uav-manip-fly: error: {args.plan}: {e}", file=sys.stderr)
        return 2
    print(f"flight {'passed' if report.success else 'failed'}: {report.reason}; max pose error "
          f"{report.max_pose_error:.3f}, final {report.final_pose_error:.3f}; results in {out}")
    return 0 if report.success else 1


if __name__ == "__main__":
    sys.exit(main())
