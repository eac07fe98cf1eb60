"""``uav-manip-plan``: plan a scenario variant from the command line and write its results.

Exit codes: 0 a plan was found, 1 no plan, 2 bad input.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import List, Optional

from . import api
from .planner import PLANNERS
from .scenario import ScenarioError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="uav-manip-plan", description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", help="scenario name (see --list) or path to a scenario YAML")
    p.add_argument("--list", action="store_true", help="print every 'SCENARIO VARIANT' pair and exit")
    p.add_argument("--variant", default="1", help="variant id (default 1)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--planner", default="default", choices=sorted(PLANNERS),
                   help="planner option set: default (with the report's chapter 6) or report (as written)")
    p.add_argument("--time-limit", type=float, default=300.0, help="wall-clock limit in s (default 300)")
    p.add_argument("--goal-radius", type=float, default=None, help="goal radius (default: the scenario's)")
    p.add_argument("--qp-backend", default=None, help="proxsuite (default) or qpsolvers:<solver>")
    p.add_argument("--out", default=None, help="output folder (default results/SCENARIO-VARIANT-PLANNER-SEED)")
    p.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    p.add_argument("--live", nargs="?", type=int, const=8765, default=None, metavar="PORT",
                   help="serve the run over the Foxglove WebSocket protocol on 127.0.0.1 (default port 8765)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    if args.list:
        for name, variant in api.list_variants():
            print(f"{name} {variant}")
        return 0
    if not args.scenario:
        print("uav-manip-plan: error: a scenario is required (or --list)", file=sys.stderr)
        return 2
    if args.time_limit is not None and not args.time_limit > 0:
        print(f"uav-manip-plan: error: --time-limit: {args.time_limit}: must be > 0", file=sys.stderr)
        return 2
    live = None
    try:
        sc = api.load_scenario(args.scenario, args.variant)
        if args.live is not None:
            from . import live as live_mod
            live = live_mod.LiveView(port=args.live)
            live.publish_scenario(sc)
            print(f"live view: ws://127.0.0.1:{live.port}", file=sys.stderr)

        def progress(nodes, sampled, best):
            if not args.quiet:
                print(f"\r  nodes {nodes:4d}  sampled {sampled:5d}  closest {best:.3f}", end="", file=sys.stderr,
                      flush=True)

        rrt_hook = None
        if live is not None:
            rrt_hook = live.progress_hook()

        def both(nodes, sampled, best):
            progress(nodes, sampled, best)
            if rrt_hook is not None:
                rrt_hook(nodes, sampled, best)

        result = api.plan(sc, planner=args.planner, seed=args.seed, time_limit=args.time_limit,
                          goal_radius=args.goal_radius, progress=both, qp_backend=args.qp_backend)
    except (ScenarioError, ValueError) as e:
        if live is not None:
            live.close()
        print(f"\nuav-manip-plan: error: {e}", file=sys.stderr)
        return 2
    if not args.quiet:
        print(file=sys.stderr)
    out = args.out or os.path.join("results", f"{sc.name}-{sc.variant}-{args.planner}-{args.seed}")
    status = 0 if result.success else 1
    try:
        api.write_outputs(result, out, record=not args.no_mcap)
    except api.OutputError as e:
        print(f"uav-manip-plan: warning: {e}", file=sys.stderr)
    if live is not None:
        live.publish_plan(result.document, result.tree)
    s = result.document["stats"]
    print(f"{'success' if result.success else 'no plan'}: {result.reason}; {s['planning_time_s']:.2f} s, "
          f"{s['tree_nodes']} nodes ({s['path_nodes']} in path); results in {out}")
    if live is not None:
        live.wait_and_close()
    return status


if __name__ == "__main__":
    sys.exit(main())
