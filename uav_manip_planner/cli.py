"""``uav-manip-plan``: plan a scenario variant from the command line and write its results.

Exit codes: 0 a plan was found, 1 no plan, 2 bad input (one line on stderr naming the option or
file, the value and why, before any planning work), 3 an internal error (one line;
``UAV_MANIP_TRACEBACK=1`` prints the traceback too), 130 interrupted (Ctrl-C).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from typing import List, Optional

from . import command_line, files, scenario as scenario_mod
from .errors import InputError
from .scenario import MAX_GOAL_RADIUS, ScenarioError

# The planner core (api: scipy, pymunk, the QP solvers) is imported after the arguments and the
# scenario file are checked: a bad input is refused in about half the time.

PROG = "uav-manip-plan"
MAX_SEED = 2 ** 32 - 1  # api.MAX_SEED (a test keeps them equal): bad arguments are refused before the planner loads


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer in 0..{MAX_SEED}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"{value}: must be an integer in 0..{MAX_SEED} (a random seed)")
    return value


def _number(lo: float, hi: float, what: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: must be a number") from None
        if not (math.isfinite(value) and lo < value <= hi):
            raise argparse.ArgumentTypeError(f"{text}: must be {what} in ({lo:g}, {hi:g}]")
        return value
    return parse


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a TCP port, an integer in 0..65535") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{value}: must be a TCP port in 0..65535 (0: any free port)")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = command_line.Parser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", help="scenario name (see --list) or path to a scenario YAML")
    p.add_argument("--list", action="store_true", help="print every 'SCENARIO VARIANT' pair and exit")
    p.add_argument("--variant", default="1", help="variant id (default 1)")
    p.add_argument("--seed", type=_seed, default=0, help=f"random seed in 0..{MAX_SEED} (default 0)")
    p.add_argument("--planner", default="default",
                   help="planner option set: default (with the report's chapter 6), report (as written) or "
                        "quasidynamic")
    p.add_argument("--time-limit", type=_number(0.0, 1e6, "seconds"), default=300.0,
                   help="wall-clock limit in s of the plan: the checks, the search and the plan's "
                        "documents (default 300); writing the files comes after it (a picture of a "
                        "tree of 8000 nodes about 2 s)")
    p.add_argument("--goal-radius", type=_number(0.0, MAX_GOAL_RADIUS, "a goal radius"), default=None,
                   help="goal radius (default: the scenario's)")
    p.add_argument("--qp-backend", default=None,
                   help="daqp (the default), proxsuite or qpsolvers:<solver>")
    p.add_argument("--out", type=command_line.folder, default=None,
                   help="output folder (default results/SCENARIO-VARIANT-PLANNER-SEED)")
    p.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    p.add_argument("--live", nargs="?", type=_port, const=8765, default=None, metavar="PORT",
                   help="serve the run over the Foxglove WebSocket protocol on 127.0.0.1 (default port 8765)")
    p.add_argument("--fly", action="store_true",
                   help="fly the plan in the physics flight check (as uav-manip-fly; docs/flight.md)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _fail(message) -> int:
    return command_line.fail(PROG, message)


def _list() -> int:
    try:
        for name, variant in scenario_mod.list_variants():
            print(f"{name} {variant}")
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `--list | head`: the reader has gone, which is fine
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except ScenarioError as e:
        return _fail(e)
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``uav-manip-plan``; no traceback reaches the user (see the module docstring)."""
    return command_line.run(PROG, _main, argv)


def _main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    if args.list:
        return _list()
    if not args.scenario:
        return _fail("a scenario is required (or --list)")
    live = None
    try:
        sc = scenario_mod.load_scenario(args.scenario, args.variant)
        out = args.out or os.path.join("results",
                                       files.name_part(f"{sc.name}-{sc.variant}-{args.planner}-{args.seed}"))
        if args.live is not None:
            from . import live as live_mod
            live_mod.check_port(args.live)
        from . import api
        from .qp import QPSolver
        for option, check in (("--planner", lambda: api.planner_options(args.planner)),
                              ("--qp-backend", lambda: args.qp_backend and QPSolver(args.qp_backend))):
            try:
                check()
            except ValueError as e:
                raise ValueError(f"{option}: {e}") from None
        created = not os.path.exists(out)
        files.check_writable_dir(out, "--out")
        files.remove_stale_parts(out)
        if args.live is not None:
            live = live_mod.LiveView(port=args.live)
            live.publish_scenario(sc)
            print(f"live view: ws://127.0.0.1:{live.port}", file=sys.stderr)
    except (ScenarioError, ValueError) as e:  # LivePortError is a ValueError
        return _fail(e)

    shown = [False]

    def progress(nodes, sampled, best):
        if not args.quiet:
            shown[0] = True
            print(f"\r  nodes {nodes:4d}  sampled {sampled:5d}  closest {best:.3f}", end="", file=sys.stderr,
                  flush=True)

    rrt_hook = live.progress_hook() if live is not None else None

    def both(nodes, sampled, best):
        progress(nodes, sampled, best)
        if rrt_hook is not None:
            rrt_hook(nodes, sampled, best)

    try:
        result = api.plan(sc, planner=args.planner, seed=args.seed, time_limit=args.time_limit,
                          goal_radius=args.goal_radius, progress=both, qp_backend=args.qp_backend)
    except InputError as e:  # refused before any search: nothing to write (any other error is a bug: main)
        if live is not None:
            live.close()
        if shown[0]:
            print(file=sys.stderr)
        if created:
            try:
                os.rmdir(out)  # the folder this run made for its results, still empty
            except OSError:
                pass
        return _fail(e)
    if shown[0]:
        print(file=sys.stderr)
    for note in result.document["request"].get("notes", []):
        print(f"{PROG}: note: {note}", file=sys.stderr)
    status = 0 if result.success else 1
    try:
        api.write_outputs(result, out, record=not args.no_mcap)
    except api.OutputError as e:
        print(f"{PROG}: warning: {e}", file=sys.stderr)
    except (OSError, ValueError) as e:  # the folder became unusable while planning
        print(f"{PROG}: error: cannot write the results to {out}: {e}", file=sys.stderr)
        status = 2
    if args.fly and result.success and status != 2:
        from .fly_cli import fly_and_write
        flown = fly_and_write(result.document, out, result.tree, record=not args.no_mcap)
        where = "ends within the goal radius" if flown.goal_reached else "misses the goal"
        print(f"flight {'passed' if flown.success else 'failed'} (the object {where}): {flown.reason}",
              file=sys.stderr)
    if live is not None:
        live.publish_plan(result.document, result.tree)
    s = result.document["stats"]
    ends = f", ends {s['end_goal_distance']:.3f} from the goal" if "end_goal_distance" in s else ""
    print(f"{'success' if result.success else 'no plan'}: {result.reason}; {s['planning_time_s']:.2f} s, "
          f"{s['tree_nodes']} nodes ({s['path_nodes']} in path){ends}; results in {out}")
    if live is not None:
        live.wait_and_close()
    return status


if __name__ == "__main__":
    sys.exit(main())
