"""``uav-manip-bench``: run scenario variants over seeds and planners; the report's tables side by side.

Every run's plan is written to ``OUT/plans/`` and re-checked against the plan
contract (``check.check_plan``). ``summary.json`` has a row per run,
``summary.md`` a table per variant with the report's columns (successes,
runtime, nodes in tree, nodes in path, sampled nodes, min distance to goal)
beside the report's own numbers, and, when several planners ran, their
comparison (median and 90th-percentile time, QP solves and microseconds per
QP, speed-up on seeds both solve, drone effort and path length), and the
plans' speed in bare QP solves (:mod:`qp_unit`: each run's CPU time of
``api.plan`` over the CPU time of one bare DAQP solve in the same worker
process); ``summary.png`` charts it. The runs go to a local process pool or,
with ``--backend ray``, to Ray (:mod:`sweep`, docs/benchmark.md).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from typing import Dict, List, Optional

import numpy as np

from . import files
from .errors import InputError
from .qp_unit import process_unit
from .sweep import BACKENDS, JobError, ProgressBar, check_address, run_jobs

# The report's tables 5.1-5.11 (averages over 5 runs). None: not given.
# (successes, runtime_s, tree_nodes, path_nodes, sampled_nodes, min_goal_distance)
REPORT = {
    ("square_on_surface", "1"): ("5/5", 6.572, 97, 25, 77, 0.191),
    ("square_on_surface", "2"): ("0/5", None, None, None, None, 0.275),
    ("square_on_surface", "2-on-surface"): ("4/5", 8.879, 95, 29, 64, 0.151),
    ("square_on_surface", "3"): ("5/5", 5.415, 88, 27, 80, 0.188),
    ("square_over_hill", "1"): ("5/5", 88.53, 306, 62, 403, 0.190),
    ("square_over_bump", "1"): ("2/5", 140.21, 490, 40, 415, 0.315),
    ("slide_square_on_rugged_surface", "1"): ("solved (lifted), no table", None, None, None, None, None),
    ("slide_square_on_rugged_surface", "1-on-surface"): ("5/5", 57.33, 57, 21, 96, 0.135),
    ("square_with_single_drone", "1"): ("5/5", 14.54, 163, 14, 77, 0.159),
    ("square_with_single_drone", "2"): ("4/5", 6.853, 113, 22, 57, 0.106),
    ("square_with_single_drone", "3"): ("0/5", 37.39, 501, None, 318, 1.669),
    ("square_with_single_drone", "4"): ("5/5", 4.443, 30, 30, 167, 0.192),
    ("square_with_single_drone", "5"): ("0/5", float("inf"), 1, None, float("inf"), 5.565),
}


#: The untimed plan a worker process makes before it times anything (:func:`warm_up`).
WARM_UP = ("square_on_surface", "1")
_warm = False


def warm_up() -> None:
    """Once per worker process, before the unit of speed and the first run are timed: one small
    untimed plan. A forked worker pays for its first touches of the memory it shares with its
    parent (copy-on-write) and for first calls: without it, the first runs of a ``--jobs 1`` sweep
    took up to twice the CPU time of the same runs later (slide_square_on_rugged_surface 1: 0.151 s
    against 0.077 s in a plain loop) and the bare solve 6.94 us against 4.74 us."""
    global _warm
    if not _warm:
        _warm = True
        from . import api
        api.plan(*WARM_UP, seed=0, time_limit=30.0)


def run_one(job: dict) -> dict:
    """One planning run (in a worker process): plan, write and check the plan, return the row."""
    from . import api
    from .check import check_plan
    from .plan_io import write_json
    warm_up()
    unit = process_unit()
    c0, t0 = time.process_time(), time.perf_counter()
    sc = api.load_scenario(job["scenario"], job["variant"])
    expect = sc.expect
    try:
        r = api.plan(sc, planner=job["planner"], seed=job["seed"], time_limit=job["time_limit"])
    except InputError as e:  # refused before any search: no plan document
        return {"scenario": job["scenario"], "variant": job["variant"], "planner": job["planner"],
                "seed": job["seed"], "expect": expect, "refused": True, "success": False, "reason": str(e),
                "planning_time_s": time.perf_counter() - t0, "wall_time_s": time.perf_counter() - t0,
                "tree_nodes": 0, "path_nodes": 0, "sampled_nodes": 0, "min_goal_distance": None, "qp_solves": 0,
                "qp_time_s": 0.0, "valid": True, "violations": [], "plan_file": None,
                "cpu_time_s": time.process_time() - c0, "bare_qp_s": unit}
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    path = os.path.join(job["out"], "plans",
                        files.name_part(f"{job['scenario']}-{job['variant']}-{job['planner']}-{job['seed']}") + ".json")
    write_json(path, r.document)
    s = r.document["stats"]
    violations = check_plan(r.document)
    flown = {}
    if r.success and job.get("fly", True):
        from .flight import fly
        f = fly(r.document)
        flown = {"flight_success": f.success, "flight_goal_reached": f.goal_reached,
                 "flight_max_pose_error": f.max_pose_error, "flight_final_pose_error": f.final_pose_error,
                 "flight_max_drone_error": f.max_drone_error, "flight_slack_events": f.slack_events,
                 "flight_unplanned_contacts": f.unplanned_contacts, "flight_cpu_s": f.cpu_time_s,
                 "flight_reason": f.reason}
    return {**flown, "scenario": job["scenario"], "variant": job["variant"], "planner": job["planner"], "seed": job["seed"],
            "expect": expect, "refused": False, "success": r.success, "reason": r.reason, "planning_time_s": s["planning_time_s"], "wall_time_s": wall,
            "tree_nodes": s["tree_nodes"], "path_nodes": s["path_nodes"], "sampled_nodes": s["sampled_nodes"],
            "min_goal_distance": s["min_goal_distance"], "qp_solves": s["qp_solves"], "qp_time_s": s["qp_time_s"],
            "effort": s.get("effort"), "drone_path_length": s.get("drone_path_length"),
            "max_drone_jump": s.get("max_drone_jump"), "drone_path_shortest": s.get("drone_path_shortest"),
            "drone_path_ratio": s.get("drone_path_ratio"), "drone_reversals": s.get("drone_reversals"),
            "drone_reversals_unsmoothed": s.get("drone_reversals_unsmoothed"),
            "drone_path_length_unsmoothed": s.get("drone_path_length_unsmoothed"), "duration_s": s.get("duration_s"),
            "valid": not violations,
            "violations": violations[:5], "plan_file": os.path.relpath(path, job["out"]),
            "cpu_time_s": cpu, "bare_qp_s": unit}


def _fmt(x, nd=3):
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, float) and not np.isfinite(x):
        return "Inf"
    return f"{x:.{nd}g}" if isinstance(x, float) else str(x)


def _mean(rows, key, only_success=False):
    vals = [r[key] for r in rows if r.get(key) is not None and (r["success"] or not only_success)]
    return statistics.fmean(vals) if vals else None


def _pct(rows, key, p):
    vals = [r[key] for r in rows if r["success"]]
    return float(np.percentile(vals, p)) if vals else None


def _file_named(reason: str) -> str:
    """A refusal that starts with its scenario file's path, with the file's name alone (the table is
    the same wherever the package lies; summary.json keeps the whole path)."""
    head, sep, rest = reason.partition(".yaml: ")
    return os.path.basename(head) + sep + rest if sep and os.sep in head and " " not in head else reason


def refusals(rows: List[dict]) -> str:
    """The table of the variants that expect a refusal (``expect: refused``): refused in how many runs,
    the slowest answer, the reason."""
    keys = list(dict.fromkeys((r["scenario"], r["variant"]) for r in rows if r.get("expect") == "refused"))
    if not keys:
        return ""
    out = ["", "## Impossible requests", "",
           "Variants that no plan can meet (`expect: refused`): refused before any search, how fast, and why.", "",
           "| scenario | variant | planner | refused | slowest answer [s] | reason |", "|---|---|---|---|---|---|"]
    for k in keys:
        for p in dict.fromkeys(r["planner"] for r in rows):
            rs = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p]
            if rs:
                reason = _file_named(next((r["reason"] for r in rs if r.get("refused")), rs[0]["reason"]))
                out.append(f"| {k[0]} | {k[1]} | {p} | {sum(bool(r.get('refused')) for r in rs)}/{len(rs)} | "
                           f"{_fmt(max(r['wall_time_s'] for r in rs))} | {reason.replace('|', '/')} |")
    return "\n".join(out) + "\n"


def summarize(rows: List[dict], planners: List[str]) -> str:
    """The markdown tables of summary.md."""
    keys = []
    for r in rows:
        k = (r["scenario"], r["variant"])
        if k not in keys and r.get("expect", "plan") == "plan":
            keys.append(k)
    out = ["# Benchmark", "",
           "Averages over the seeds as in the report's tables 5.1-5.11: runtime, nodes in path and min distance",
           "over the successful runs (all runs where none succeeded); nodes in tree and sampled nodes over all runs.",
           "'report (paper)' rows are the report's own numbers (5 runs, its machine and its geometry).", ""]
    out.append("| scenario | variant | planner | successes | runtime [s] | nodes in tree | nodes in path | "
               "sampled nodes | min distance to goal | valid plans |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for k in keys:
        rep = REPORT.get(k)
        if rep:
            out.append(f"| {k[0]} | {k[1]} | report (paper) | {rep[0]} | " + " | ".join(_fmt(x) for x in rep[1:])
                       + " | - |")
        for p in planners:
            rs = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p]
            if not rs:
                continue
            ok = [r for r in rs if r["success"]]
            base = ok or rs
            out.append(f"| {k[0]} | {k[1]} | {p} | {len(ok)}/{len(rs)} | {_fmt(_mean(base, 'planning_time_s'))} | "
                       f"{_fmt(_mean(rs, 'tree_nodes'))} | {_fmt(_mean(ok, 'path_nodes')) if ok else '-'} | "
                       f"{_fmt(_mean(rs, 'sampled_nodes'))} | {_fmt(_mean(base, 'min_goal_distance'))} | "
                       f"{sum(r['valid'] for r in rs)}/{len(rs)} |")
    out += ["", "## Planners compared", "",
            "Median and 90th percentile of planning time over successful runs; QP solves per run and microseconds",
            "per QP over all runs; effort (integral of thrust norm along the path) and drone path length over",
            "successful runs. Speed-up: median over the seeds both planners solve of (time of the first planner /",
            "time of this one), measured in the same benchmark run. Effort change: mean effort over the seeds both",
            "solve against the first planner's mean over the same seeds.", ""]
    out.append("| scenario | variant | planner | successes | median time [s] | p90 time [s] | QP solves | us per QP | "
               "speed-up | effort | effort change | drone path length [m] |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    base_p = planners[0]
    for k in keys:
        for p in planners:
            rs = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p]
            if not rs:
                continue
            ok = [r for r in rs if r["success"]]
            qps = sum(r["qp_solves"] for r in rs)
            us = 1e6 * sum(r["qp_time_s"] for r in rs) / qps if qps else None
            speed = change = "-"
            if p != base_p:
                base = {r["seed"]: r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == base_p}
                both = [(base[r["seed"]], r) for r in ok if r["seed"] in base and base[r["seed"]]["success"]]
                ratios = [b["planning_time_s"] / r["planning_time_s"] for b, r in both if r["planning_time_s"] > 0]
                speed = f"{statistics.median(ratios):.1f}x ({len(ratios)})" if ratios else "-"
                efforts = [(b["effort"], r["effort"]) for b, r in both
                           if b.get("effort") is not None and r.get("effort") is not None]
                if efforts and sum(b for b, _ in efforts) > 0:
                    rel = sum(r for _, r in efforts) / sum(b for b, _ in efforts) - 1.0
                    change = f"{100 * rel:+.0f}% ({len(efforts)})"
            out.append(f"| {k[0]} | {k[1]} | {p} | {len(ok)}/{len(rs)} | {_fmt(_pct(rs, 'planning_time_s', 50))} | "
                       f"{_fmt(_pct(rs, 'planning_time_s', 90))} | {_fmt(qps / len(rs), 4)} | {_fmt(us)} | {speed} | "
                       f"{_fmt(_mean(ok, 'effort'))} | {change} | {_fmt(_mean(ok, 'drone_path_length'))} |")
    out += ["", "## Drone paths and flight", "",
            "Over successful runs: drone path length (sum over drones) before and after the smoothing pass, the",
            "shortest through the same object poses (docs/decisions.md), their ratio, direction reversals before and",
            "after; the timed plan's duration; the flight check (docs/flight.md): plans flown to within the goal",
            "radius, plans that pass it (also within the tracking and thrust-correction limits), median max and",
            "final object pose error (3.9), mean slack events and contacts the plan did not have, mean CPU per flight.",
            ""]
    out.append("| scenario | variant | planner | drone path [m] (unsmoothed) | shortest [m] | ratio | reversals "
               "(unsmoothed) | duration [s] | flown to goal | flight passed | max pose error | final pose error | "
               "slack events | unplanned contacts | flight CPU [s] |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k in keys:
        for p in planners:
            ok = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p and r["success"]]
            if not ok:
                continue
            fl = [r for r in ok if r.get("flight_success") is not None]
            med = lambda key: _fmt(statistics.median([r[key] for r in fl])) if fl else "-"  # noqa: E731
            out.append(f"| {k[0]} | {k[1]} | {p} | {_fmt(_mean(ok, 'drone_path_length'))} "
                       f"({_fmt(_mean(ok, 'drone_path_length_unsmoothed'))}) | {_fmt(_mean(ok, 'drone_path_shortest'))} | "
                       f"{_fmt(_mean(ok, 'drone_path_ratio'))} | {_fmt(_mean(ok, 'drone_reversals'))} "
                       f"({_fmt(_mean(ok, 'drone_reversals_unsmoothed'))}) | {_fmt(_mean(ok, 'duration_s'))} | "
                       f"{sum(bool(r['flight_goal_reached']) for r in fl)}/{len(fl)} | "
                       f"{sum(bool(r['flight_success']) for r in fl)}/{len(fl)} | {med('flight_max_pose_error')} | "
                       f"{med('flight_final_pose_error')} | {_fmt(_mean(fl, 'flight_slack_events')) if fl else '-'} | "
                       f"{_fmt(_mean(fl, 'flight_unplanned_contacts')) if fl else '-'} | "
                       f"{_fmt(_mean(fl, 'flight_cpu_s')) if fl else '-'} |")
    return "\n".join(out) + "\n" + refusals(rows)


def _variants(rows: List[dict]) -> List[tuple]:
    """The (scenario, variant) pairs of the rows, in their order."""
    keys = []
    for r in rows:
        k = (r["scenario"], r["variant"])
        if k not in keys:
            keys.append(k)
    return keys


def _median(vals):
    return statistics.median(vals) if vals else None


def speed_summary(rows: List[dict], planners: List[str]) -> List[dict]:
    """Per variant and planner, the plans' speed in the unit of :mod:`qp_unit` (summary.json
    ``speed``): over all runs (successful or not) the median CPU time of ``api.plan``, the median
    of each run's CPU time over its own process's bare-solve unit (``bare_qp_units``), and the
    median of each run's CPU time over (its QP solves x that unit) (``per_qp_solve``)."""
    out = []
    for k in _variants(rows):
        for p in planners:
            rs = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p
                  and r.get("cpu_time_s") is not None and r.get("bare_qp_s")]
            if not rs:
                continue
            out.append({"scenario": k[0], "variant": k[1], "planner": p, "runs": len(rs),
                        "successes": sum(bool(r["success"]) for r in rs),
                        "bare_qp_us": 1e6 * _median([r["bare_qp_s"] for r in rs]),
                        "median_cpu_time_s": _median([r["cpu_time_s"] for r in rs]),
                        "median_qp_solves": _median([r["qp_solves"] for r in rs]),
                        "bare_qp_units": _median([r["cpu_time_s"] / r["bare_qp_s"] for r in rs]),
                        "per_qp_solve": _median([r["cpu_time_s"] / (r["qp_solves"] * r["bare_qp_s"])
                                                 for r in rs if r["qp_solves"]])})
    return out


def speed_table(speed: List[dict]) -> str:
    """The markdown section of :func:`speed_summary` (appended to summary.md)."""
    units = [s["bare_qp_us"] for s in speed]
    out = ["## Speed in bare QP solves", "",
           "CPU time of `api.plan` in the worker (`time.process_time`), divided by the CPU time of one bare",
           "DAQP solve (8 variables, 3 equalities, 5 bounds; the least of 5 batches of 2000 solves) measured",
           "in the same worker process (`uav_manip_planner/qp_unit.py`). Medians over all runs of the",
           "variant. 'per QP solve': a run's CPU time over (its QP solves x one bare solve).", ""]
    if units:
        out += [f"Bare solve: {min(units):.2f} to {max(units):.2f} us (median per variant).", ""]
    out.append("| scenario | variant | planner | successes | bare solve [us] | median CPU time [s] | "
               "median QP solves | median [bare solves] | median per QP solve |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for s in speed:
        out.append(f"| {s['scenario']} | {s['variant']} | {s['planner']} | {s['successes']}/{s['runs']} | "
                   f"{s['bare_qp_us']:.2f} | {_fmt(s['median_cpu_time_s'])} | {_fmt(s['median_qp_solves'], 4)} | "
                   f"{s['bare_qp_units']:.0f} | {_fmt(s['per_qp_solve'])} |")
    return "\n".join(out) + "\n"


def chart(rows: List[dict], planners: List[str], path: str) -> None:
    """A PNG of the comparison: successes, median planning time and mean drone effort per variant
    and planner."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = []
    for r in rows:
        k = (r["scenario"], r["variant"])
        if k not in keys:
            keys.append(k)
    fig, axes = plt.subplots(3, 1, figsize=(12, 9), sharex=True)
    width = 0.8 / max(1, len(planners))
    x = np.arange(len(keys))
    for i, p in enumerate(planners):
        succ, med, effort = [], [], []
        for k in keys:
            rs = [r for r in rows if (r["scenario"], r["variant"]) == k and r["planner"] == p]
            succ.append(100.0 * sum(r["success"] for r in rs) / len(rs) if rs else 0)
            med.append(_pct(rs, "planning_time_s", 50) or np.nan)
            effort.append(_mean(rs, "effort", only_success=True) or np.nan)
        for ax, values in zip(axes, (succ, med, effort)):
            ax.bar(x + i * width, values, width, label=p)
    axes[0].set_ylabel("success [%]")
    axes[1].set_ylabel("median planning time [s]")
    axes[1].set_yscale("log")
    axes[2].set_ylabel("mean effort [N x (3.9)]")
    axes[2].set_xticks(x + width * (len(planners) - 1) / 2)
    axes[2].set_xticklabels([f"{k[0]}\n{k[1]}" for k in keys], rotation=60, ha="right", fontsize=7)
    axes[0].legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(planners), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def choose_variants(items: Optional[List[str]], every: List[tuple]) -> List[tuple]:
    """The (scenario, variant) pairs named by ``--variants`` items (``SCENARIO`` for all its variants,
    ``SCENARIO:VARIANT`` for one), in the order named and without repeats; every pair of ``every``
    when there are none. ValueError names an item that matches nothing."""
    if not items:
        return list(every)
    chosen = []
    for item in items:
        name, _, var = item.partition(":")
        match = [kv for kv in every if kv[0] == name and (not var or kv[1] == var)]
        if not match:
            raise ValueError(f"--variants {item!r}: no such scenario/variant")
        chosen += [m for m in match if m not in chosen]
    return chosen


def main(argv: Optional[List[str]] = None) -> int:
    from . import api
    from .planner import PLANNERS
    p = argparse.ArgumentParser(prog="uav-manip-bench", description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    p.add_argument("--planner", default="report", help=f"comma-separated planners ({', '.join(PLANNERS)})")
    p.add_argument("--variants", nargs="*", default=None,
                   help="SCENARIO or SCENARIO:VARIANT items (default: every variant of the suite)")
    p.add_argument("--suite", default="report", choices=["report", "worlds", "all"],
                   help="which scenario files: the report's (default), the worlds beyond it, or all")
    p.add_argument("--time-limit", type=float, default=60.0, help="per run, s (default 60)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: all cores)")
    p.add_argument("--out", default="results/bench", help="output folder")
    p.add_argument("--backend", choices=BACKENDS, default="pool",
                   help="pool: local worker processes (default); ray: Ray tasks (docs/benchmark.md)")
    p.add_argument("--address", default=None,
                   help="with --backend ray: an existing Ray cluster's address (HOST:PORT or ray://HOST:PORT); "
                        "default: a local Ray of its own with --jobs CPUs")
    args = p.parse_args(argv)
    planners = [x for x in args.planner.split(",") if x]
    bad = [x for x in planners if x not in PLANNERS]
    if bad or args.seeds < 1:
        print(f"uav-manip-bench: error: --planner {bad}: unknown (known: {', '.join(PLANNERS)})" if bad else
              "uav-manip-bench: error: --seeds must be >= 1", file=sys.stderr)
        return 2
    if args.address and args.backend != "ray":
        print(f"uav-manip-bench: error: --address {args.address!r}: needs --backend ray", file=sys.stderr)
        return 2
    if args.address:
        try:
            check_address(args.address)
        except (ValueError, ConnectionError) as e:
            print(f"uav-manip-bench: error: --address: {e}", file=sys.stderr)
            return 2
    try:
        chosen = choose_variants(args.variants,
                                 api.list_variants(None if args.suite == "all" or args.variants else args.suite))
    except ValueError as e:
        print(f"uav-manip-bench: error: {e}", file=sys.stderr)
        return 2
    jobs = [{"scenario": s, "variant": v, "planner": pl, "seed": seed, "time_limit": args.time_limit,
             "out": args.out} for (s, v) in chosen for pl in planners for seed in range(args.seeds)]
    os.makedirs(os.path.join(args.out, "plans"), exist_ok=True)
    rows: List[dict] = []
    bar = ProgressBar(len(jobs))
    try:
        for j, r in run_jobs(run_one, jobs, backend=args.backend, processes=args.jobs, address=args.address):
            rows.append(r)
            bar.advance(f"{j['scenario']} {j['variant']} {j['planner']} seed {j['seed']}: "
                        f"{'ok' if r['success'] else 'refused' if r.get('refused') else 'no plan'} "
                        f"{r['planning_time_s']:.2f} s",
                        warning="" if r["valid"] else f"INVALID PLAN: {r['plan_file']}")
    except JobError as e:
        print(f"uav-manip-bench: error: {e}", file=sys.stderr)
        return 1
    order = {(s, v): i for i, (s, v) in enumerate(chosen)}
    rows.sort(key=lambda r: (order[(r["scenario"], r["variant"])], planners.index(r["planner"]), r["seed"]))
    speed = speed_summary(rows, planners)
    with open(os.path.join(args.out, "summary.json"), "w", encoding="utf-8") as f:
        json.dump({"seeds": args.seeds, "planners": planners, "time_limit": args.time_limit,
                   "backend": args.backend, "rows": rows, "speed": speed}, f, indent=1)
    md = summarize(rows, planners) + "\n" + speed_table(speed)
    with open(os.path.join(args.out, "summary.md"), "w", encoding="utf-8") as f:
        f.write(md)
    chart(rows, planners, os.path.join(args.out, "summary.png"))
    print(md)
    print(f"results in {args.out}: summary.md, summary.json, summary.png, plans/", file=sys.stderr)
    return 0 if all(r["valid"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
