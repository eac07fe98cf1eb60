"""The Python API: plan a scenario without ROS (docs/api.md)."""
from __future__ import annotations

import math
import numbers
import os
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import drone_paths, feasibility, plan_io, se2
from .errors import InputError
from .mechanics import Mechanics, total_thrust
from .planner import PLANNERS, PlannerOptions, ProgressFn, TreeResult, make_planner, mechanics_for
from .scenario import MAX_GOAL_RADIUS, Scenario, ScenarioError, angle_problem, list_variants, load_scenario

SMOOTH_BUDGET = 0.4
"""Share of the time limit that must be left after the search for the drone smoothing and its re-check."""
SMOOTH_MIN_S = 0.3
"""s: at least this long must be left for them."""

__all__ = ["plan", "PlanResult", "check_request", "write_outputs", "load_scenario", "list_variants",
           "planner_options", "ScenarioError", "InputError"]


@dataclass
class PlanResult:
    """One planning run: the plan document, the tree document and the objects behind them."""
    scenario: Scenario
    success: bool
    reason: str
    document: dict
    tree: dict
    tree_result: Optional[TreeResult] = None


def planner_options(name: str, **overrides) -> PlannerOptions:
    """A named option set (``report``, ``default``) with overrides."""
    if name not in PLANNERS:
        raise InputError(f"planner {name!r}: unknown (known: {', '.join(PLANNERS)})")
    return PLANNERS[name].with_overrides(**overrides) if overrides else PLANNERS[name]


def options_for(scenario: Scenario, options: PlannerOptions) -> PlannerOptions:
    """The planner options with the variant's own overrides (its ``options`` field); ScenarioError
    naming the file and the variant's field for an unknown option or a value of the wrong kind."""
    if not scenario.options:
        return options
    try:
        return options.with_overrides(**scenario.options)
    except InputError as e:
        raise ScenarioError(f"{scenario.source}: variants.{scenario.variant}.options: {e}") from None


MAX_SEED = 2 ** 32 - 1


def _check_arguments(seed, time_limit, goal_radius=None, options=None) -> None:
    """ValueError naming the argument, its value and why, for a seed that is not a whole number in
    0..MAX_SEED, a time limit that is not a finite number of seconds > 0, a goal radius that is not a
    number in (0, MAX_GOAL_RADIUS] or options that are not PlannerOptions (each may be None)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed: {seed!r}: must be a whole number in 0..{MAX_SEED}")
    if time_limit is not None and (isinstance(time_limit, bool) or not isinstance(time_limit, numbers.Real)
                                   or not math.isfinite(time_limit) or time_limit <= 0):
        raise InputError(f"time_limit: {time_limit!r}: must be a finite number of seconds > 0, or None")
    if goal_radius is not None and (isinstance(goal_radius, bool) or not isinstance(goal_radius, numbers.Real)
                                    or not 0 < goal_radius <= MAX_GOAL_RADIUS):
        raise InputError(f"goal_radius: {goal_radius!r}: must be a number in (0, {MAX_GOAL_RADIUS:g}], or None "
                         f"(the scenario's)")
    if options is not None and not isinstance(options, PlannerOptions):
        raise InputError(f"options: {options!r}: must be planner options, as api.planner_options('default', "
                         f"step=0.1) makes them")


def _pose(value, field: str) -> np.ndarray:
    """Three numbers (x, y, theta) as a pose, theta wrapped into [-pi, pi); ValueError naming the field
    for anything else: nested lists, strings and booleans are not numbers here (the scenario file
    refuses them too)."""
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else None
    if items is None or len(items) != 3 or \
            any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) for v in items):
        raise InputError(f"{field}: {value!r}: must be three numbers (x, y, theta)")
    q = np.array(items, dtype=float)
    if not np.all(np.isfinite(q)):
        raise InputError(f"{field}: {q.tolist()!r}: must be finite")
    problem = angle_problem(q[2])
    if problem:
        raise InputError(f"{field}: {q.tolist()!r}: {problem}")
    q[2] = (q[2] + math.pi) % (2 * math.pi) - math.pi
    return q


#: Time the checks before a search may take (s; at most CHECK_SHARE of the request's time limit): a check
#: that has not decided by then refuses nothing and leaves the request to the search.
CHECK_BUDGET = 1.0
CHECK_SHARE = 0.25


def check_request(scenario: Scenario, start, goal, goal_radius: float, mechanics: Optional[Mechanics] = None,
                  options: Optional[PlannerOptions] = None, time_limit: Optional[float] = None,
                  names: Optional[Dict[str, str]] = None) -> List[str]:
    """Raise ValueError naming the field, the value and the reason when a request cannot be planned,
    before any search (feasibility.py): start and goal finite, in the bounds, no overlap, each held
    motionless by some contact mode within the drone limits (the goal: some pose within the goal
    radius), the drones able to hover, and some motion of the planner (``options``, default: the
    default planner) leaving the start. Goal radius: finite and > 0. ``names``: what the messages
    call the start and the goal (default "start" and "goal"). Returns notes on a request that can
    be planned (a goal no plan can end at itself, where poses within its radius are held).
    """
    start, goal = _pose(start, "start"), _pose(goal, "goal")
    if not (isinstance(goal_radius, (int, float)) and math.isfinite(goal_radius) and goal_radius > 0):
        raise InputError(f"goal_radius: {goal_radius!r}: must be a finite number > 0")
    opts = options or PLANNERS["default"]
    mech = mechanics or mechanics_for(scenario, opts)
    end = time.perf_counter() + (CHECK_BUDGET if time_limit is None else min(CHECK_BUDGET, CHECK_SHARE * time_limit))

    def out_of_time() -> bool:
        return time.perf_counter() > end
    notes = feasibility.check(scenario, mech, start, goal, goal_radius, opts.w_r, out_of_time, names)
    # one step of each motion tells whether it leaves the start; the search goes further itself
    one_step = {"max_extension": opts.step, "goal_extension": opts.step} if opts.algorithm == "manifold" else {}
    probe = make_planner(scenario, opts.with_overrides(**one_step), start, goal, goal_radius, 0, mech)
    probe.deadline = out_of_time
    problem = feasibility.motion_problem(probe, start, goal)
    if problem:
        raise feasibility.Infeasible(f"{(names or {}).get('start', 'start')}: {start.round(4).tolist()}: {problem}")
    return notes


def scenario_names(sc: Scenario, start_from_file: bool, goal_from_file: bool) -> Dict[str, str]:
    """What a refusal calls a start or goal taken from the scenario file: the file and the field,
    e.g. "scenarios/x.yaml: variants.1.start" (a pose given with the request stays "start")."""
    where = f"{sc.source}: variants.{sc.variant}." if sc.source else f"variants.{sc.variant}."
    return {k: where + k for k, from_file in (("start", start_from_file), ("goal", goal_from_file)) if from_file}


def plan(scenario, variant: str = "1", *, planner: str = "default", seed: int = 0,
         time_limit: Optional[float] = None, start=None, goal=None, goal_radius: Optional[float] = None,
         progress: Optional[ProgressFn] = None, should_stop: Optional[Callable[[], bool]] = None,
         qp_backend: Optional[str] = None, options: Optional[PlannerOptions] = None,
         smooth_drones: bool = True) -> PlanResult:
    """Plan one scenario variant (a name, a path or a Scenario) and return the documents.

    With ``smooth_drones`` the drones' paths are pulled tight (drone_paths.smooth) where every
    waypoint stays valid; the plan is re-checked (check.check_plan) and kept unsmoothed if the
    smoothed one is not valid. With a time limit, the smoothing and its re-check need SMOOTH_BUDGET
    of it (at least SMOOTH_MIN_S) left after the search, else they are skipped
    (``stats.drone_smoothing``), and stop changing waypoints when that share is all that is left.

    Raises ScenarioError / ValueError for bad input (unknown scenario or
    planner, bad poses, a seed outside 0..MAX_SEED, a time limit that is not
    a finite number of seconds > 0) and for a request refused before any search
    (check_request); a search that finds no plan is a result with ``success``
    False and the reason. ``time_limit`` bounds the whole call, the checks
    and the plan's documents included.
    """
    started = time.perf_counter()
    _check_arguments(seed, time_limit, goal_radius, options)
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, str(variant))
    opts = options_for(sc, options or planner_options(planner))
    if qp_backend:
        opts = opts.with_overrides(qp_backend=qp_backend)
    q0 = sc.start if start is None else _pose(start, "start")
    q1 = sc.goal if goal is None else _pose(goal, "goal")
    radius = sc.goal_radius if goal_radius is None else float(goal_radius)
    mech = mechanics_for(sc, opts)
    notes = check_request(sc, q0, q1, radius, mech, opts, time_limit, scenario_names(sc, start is None, goal is None))
    rrt = make_planner(sc, opts, q0, q1, radius, int(seed), mech)
    result = rrt.run(time_limit=time_limit, progress=progress, should_stop=should_stop, started=started)
    waypoints = plan_io.build_waypoints(mech, result)
    request = {"w_r": opts.w_r, "seed": int(seed), "time_limit": time_limit, **({"notes": notes} if notes else {})}

    def document(wps, extra):
        end = {"end_goal_distance": se2.distance(wps[-1]["object_pose"], q1, opts.w_r)} if wps else {}
        return plan_io.build_document(sc, result, mech, opts.name, request, wps,
                                      extra_stats={**path_metrics(wps, sc), **end, **extra})
    deadline = math.inf if time_limit is None else started + float(time_limit)
    if not waypoints:
        doc = document(waypoints, {})
    elif deadline - time.perf_counter() < max(SMOOTH_BUDGET * float(time_limit or 0.0), SMOOTH_MIN_S):
        # too little of the time limit left to smooth and re-check: the planner's drone paths
        measured = drone_paths.measure(waypoints, plan_io.drone_entries(sc), with_shortest=False)
        doc = document(waypoints, {**measured.as_stats(),
                                   **({"drone_smoothing": "skipped (time limit)"} if smooth_drones else {})})
    else:
        drones = plan_io.drone_entries(sc)
        before = drone_paths.measure(waypoints, drones)
        extra = {"drone_path_length_unsmoothed": float(sum(before.length)),
                 "drone_reversals_unsmoothed": int(sum(before.reversals))}
        doc = None
        if smooth_drones:
            from .check import check_plan
            smoothed = drone_paths.smooth(mech, waypoints, plan_io.waypoint_dict, result.max_drone_jump,
                                          friction_reserve=opts.friction_reserve,
                                          stable_slides=opts.stable_slides,
                                          deadline=deadline - SMOOTH_BUDGET * float(time_limit or 0.0))
            moved = any(a is not b for a, b in zip(smoothed, waypoints))
            after = drone_paths.measure(smoothed, drones, before.shortest)
            doc = document(smoothed, {**after.as_stats(), **extra, "drone_smoothing": "smoothed"})
            if moved and check_plan(doc):
                doc = None
                extra["drone_smoothing"] = "kept unsmoothed (the smoothed plan did not pass the check)"
        if doc is None:
            doc = document(waypoints, {**before.as_stats(), **extra})
    return PlanResult(sc, result.success, result.reason, doc, plan_io.tree_document(sc, result), result)


def path_metrics(waypoints: List[dict], scenario: Scenario) -> dict:
    """Drone effort (integral of thrust norm along the object path, per unit of (3.9) motion),
    drone path length and the largest drone jump between consecutive waypoints."""
    if not waypoints:
        return {}
    effort = length = jump = 0.0
    for a, b in zip(waypoints, waypoints[1:]):
        ds = se2.distance(a["object_pose"], b["object_pose"])
        effort += ds * total_thrust(a["thrusts"])
        steps = np.linalg.norm(np.asarray(b["drone_positions"]) - np.asarray(a["drone_positions"]), axis=1)
        length += float(steps.sum())
        jump = max(jump, float(steps.max()))
    return {"effort": effort, "drone_path_length": length, "max_drone_jump": jump}


#: The files of one run in an output folder, in the order they are written.
OUTPUT_FILES = ("plan.json", "tree.json", "summary.txt", "plan.png", "run.mcap", "metadata.yaml")
#: Present in an output folder while a run writes it, and after a run that could not write every file.
INCOMPLETE_MARKER = "INCOMPLETE"


def write_outputs(result: PlanResult, out_dir: str, record: bool = True, png: bool = True) -> List[str]:
    """Write plan.json, tree.json, summary.txt, plan.png and run.mcap into out_dir; return the paths.

    The folder holds one run's complete set or says it is incomplete: the
    file ``INCOMPLETE`` is written first, then the previous run's files are
    removed, then each file is written atomically (``files.atomic_write``),
    and ``INCOMPLETE`` is removed last. A process killed at any moment
    leaves either a complete set, or ``INCOMPLETE`` beside files of this run
    only. Stale ``.part`` files of killed writers are removed. plan.json is
    written first; a failure of the picture or the log is reported (raised
    after the others are written, ``INCOMPLETE`` then lists it) but never
    loses the plan. An unusable folder raises ValueError before anything is
    written (``files.check_writable_dir``).

    With run.mcap comes its rosbag2 metadata.yaml, so out_dir is a bag folder
    (``ros2 bag play out_dir``).
    """
    from . import files
    out_dir = files.check_writable_dir(out_dir, "output folder")
    files.remove_stale_parts(out_dir)
    marker = os.path.join(out_dir, INCOMPLETE_MARKER)
    files.atomic_write(marker, b"a run is writing this folder; if this file stays, the set of files is "
                               b"incomplete (the run was killed or failed)\n")
    for name in OUTPUT_FILES:
        try:
            os.remove(os.path.join(out_dir, name))
        except FileNotFoundError:
            pass
    files.fsync_dir(out_dir)
    written, errors = [], []
    for name, obj in (("plan.json", result.document), ("tree.json", result.tree)):
        path = os.path.join(out_dir, name)
        plan_io.write_json(path, obj)
        written.append(path)
    path = os.path.join(out_dir, "summary.txt")
    plan_io.atomic_write(path, plan_io.summary_text(result.document).encode())
    written.append(path)
    if png:
        try:
            from . import plot
            path = os.path.join(out_dir, "plan.png")
            plot.plot_plan(result.document, result.tree, path)
            written.append(path)
        except Exception as e:  # noqa: BLE001 - reported below, the plan is kept
            errors.append(f"plan.png: {e}")
    if record:
        try:
            from . import recorder
            path = os.path.join(out_dir, "run.mcap")
            recorder.record_run(path, result.document, result.tree)
            written += [path, os.path.join(out_dir, recorder.METADATA_FILE)]
        except Exception as e:  # noqa: BLE001
            errors.append(f"run.mcap: {e}")
    if errors:
        files.atomic_write(marker, ("incomplete: " + "; ".join(errors) + "\n").encode())
        raise OutputError(written, errors)
    os.remove(marker)
    files.fsync_dir(out_dir)
    return written


class OutputError(RuntimeError):
    """Some outputs could not be written; ``written`` lists the ones that were."""

    def __init__(self, written: List[str], errors: List[str]):
        super().__init__("; ".join(errors))
        self.written = written
        self.errors = errors
