"""The plan JSON document (DESIGN.md, "Plan document"), the tree JSON and the text summary.

The plan document is a stable contract read by other tools; version 1.
Waypoint k carries the object pose, the drones' positions and thrusts and
every contact's mode and force (world frame) of the motion from waypoint k
to k + 1. The last waypoint has no motion after it: it carries a static
equilibrium (fixed or separate environment contacts, strained or loose
cables) that respects the drone limits.

Version 2 (plans of the quasi-dynamic option, 6.5) adds to a waypoint whose
forces do not balance the weight ``"quasi_dynamic": {"velocity": v_o,
"time_step": h}``: starting at rest, the unbalanced wrench gives the object
the body twist v_o, M v_o / h = G lambda + F_e, and the object moves
q_{k+1} = q_k exp(tau v_o) for some 0 < tau <= h (a step ends early at a
contact event). Waypoints without the key are static as in version 1, and a
plan without any such waypoint is written as version 1.
"""
from __future__ import annotations

import json
from typing import Any, Dict, List, Optional

import numpy as np

from . import timing
from .files import atomic_write  # noqa: F401 - part of this module's API
from .mechanics import Mechanics, Modes, PoseState
from .se2 import rotation
from .plan_document import FORMAT, VERSION, VERSION_QUASI_DYNAMIC  # noqa: F401 - the writer's
from .planner import TreeResult
from .scenario import Scenario

TREE_FORMAT = "uav_manip_planner/tree"


def _r(x, nd=12):
    return np.round(np.asarray(x, float), nd).tolist()


def waypoint_dict(mech: Mechanics, st: PoseState, modes: Modes, lam: np.ndarray, drones,
                  motion=None) -> Dict[str, Any]:
    """One waypoint of the plan document (``motion``: (v_o, h) of a quasi-dynamic step)."""
    q = st.q
    r = rotation(q[2])
    forces = mech.world_forces(st, lam)
    contacts = []
    n_env = len(st.env)
    for i, c in enumerate(st.env):
        contacts.append({"type": "environment", "point": _r(q[:2] + r @ c.point), "normal": _r(r @ c.normal),
                         "mode": modes[i], "mu": float(c.mu), "force": _r(forces[i])})
    for j, c in enumerate(st.att):
        f = forces[n_env + j] if modes[n_env + j] == "strained" else np.zeros(2)
        contacts.append({"type": "attachment", "drone": j, "point": _r(q[:2] + r @ c.point),
                         "mode": modes[n_env + j], "force": _r(f)})
    out = {"object_pose": _r(q), "drone_positions": _r(drones.positions), "thrusts": _r(drones.thrusts),
           "contacts": contacts}
    if motion is not None:
        out["quasi_dynamic"] = {"velocity": _r(motion[0]), "time_step": float(motion[1])}
    return out


def build_waypoints(mech: Mechanics, result: TreeResult) -> List[Dict[str, Any]]:
    """The plan's waypoints along result.path (empty for a failed run)."""
    nodes, path = result.nodes, result.path
    out = []
    previous = previous_pose = previous_modes = None
    for k, idx in enumerate(path):
        st = mech.state(nodes[idx].pose)
        if k + 1 < len(path):
            child = nodes[path[k + 1]]
            out.append(waypoint_dict(mech, st, child.modes, child.forces, child.drones, child.motion))
            previous, previous_pose, previous_modes = child.drones.positions, st.q, child.modes
            continue
        hold = mech.end_hold(st, previous_modes, previous, previous_pose, result.max_drone_jump)
        if hold is None:
            raise RuntimeError(f"goal node {nodes[idx].pose.tolist()} has no static equilibrium within the limits")
        out.append(waypoint_dict(mech, st, *hold))
    return out


def build_document(scenario: Scenario, result: TreeResult, mech: Mechanics, planner: str, request: Dict[str, Any],
                   waypoints: Optional[List[Dict[str, Any]]] = None, extra_stats: Optional[dict] = None,
                   object_limits: timing.ObjectLimits = timing.ObjectLimits()) -> dict:
    """The plan document of one run (also for a failed run: success false, no waypoints).

    Every waypoint gets its ``time`` (timing.py) from the drones' speed and acceleration limits and
    the object's quasi-static limits ``object_limits``, which the request records as ``timing``."""
    st = result.stats
    stats = {"planning_time_s": st.planning_time_s, "tree_nodes": st.tree_nodes, "sampled_nodes": st.sampled_nodes,
             "path_nodes": st.path_nodes, "min_goal_distance": st.min_goal_distance, "qp_solves": st.qp_solves,
             "qp_time_s": st.qp_seconds}
    stats.update(extra_stats or {})
    if waypoints is None:
        waypoints = build_waypoints(mech, result)
    dynamic = any("quasi_dynamic" in w for w in waypoints)
    doc = {
        "format": FORMAT, "version": VERSION_QUASI_DYNAMIC if dynamic else VERSION,
        "scenario": scenario.name, "variant": scenario.variant, "planner": planner,
        "request": {"start": _r(result.start), "goal": _r(result.goal), "goal_radius": result.goal_radius,
                    **request, "timing": object_limits.as_dict()},
        "success": bool(result.success), "reason": result.reason,
        "stats": stats,
        "gravity": scenario.gravity,
        "max_penetration": scenario.max_penetration,
        "object": {"mass": scenario.obj.mass, "com": _r(scenario.obj.com), "inertia": scenario.obj.inertia,
                   "friction": scenario.obj.friction,
                   "polygons": [_r(p) for p in scenario.obj.polygons]},
        "drones": drone_entries(scenario),
        "environment": [{"name": s.name, "friction": s.friction, "vertices": _r(s.vertices)}
                        for s in scenario.environment],
        "waypoints": waypoints,
    }
    timing.assign_times(doc, object_limits)
    if waypoints:
        stats["duration_s"] = waypoints[-1]["time"]
    return doc


def drone_entries(scenario: Scenario) -> List[Dict[str, Any]]:
    """The plan document's ``drones``: each drone model and its attachment (body frame)."""
    return [{"name": d.name, "mass": d.mass, "max_thrust": d.max_thrust, "max_tilt": d.max_tilt,
             "cable_length": d.cable_length, "attachment": _r(d.attachment), "radius": d.radius,
             "max_speed": d.max_speed, "max_acceleration": d.max_acceleration} for d in scenario.drones]


def tree_document(scenario: Scenario, result: TreeResult) -> dict:
    """The explored tree (docs/api.md, "Tree JSON")."""
    nodes = []
    for i, n in enumerate(result.nodes):
        nodes.append({"id": i, "pose": _r(n.pose), "parent": n.parent,
                      "modes": list(n.modes) if n.modes is not None else None,
                      "drone_positions": _r(n.drones.positions) if n.drones is not None else None})
    return {"format": TREE_FORMAT, "version": 1, "scenario": scenario.name, "variant": scenario.variant,
            "nodes": nodes, "path": list(result.path)}


def summary_text(doc: dict) -> str:
    """The report's tree_info.txt: the run's request, outcome and statistics."""
    s = doc["stats"]
    lines = [
        f"scenario: {doc['scenario']}  variant: {doc['variant']}  planner: {doc.get('planner', '')}",
        f"start: {doc['request']['start']}",
        f"goal: {doc['request']['goal']}  goal radius: {doc['request']['goal_radius']}",
        f"seed: {doc['request'].get('seed')}",
        *(f"note: {n}" for n in doc["request"].get("notes", [])),
        f"success: {doc['success']}  ({doc['reason']})",
        f"planning time: {s['planning_time_s']:.3f} s",
        f"nodes in tree: {s['tree_nodes']}",
        f"nodes in path: {s['path_nodes']}",
        f"sampled nodes: {s['sampled_nodes']}",
        f"min distance to goal: {s['min_goal_distance']:.4f}  (the tree's closest node)",
        f"QP solves: {s['qp_solves']}"
        + (f"  ({1e6 * s['qp_time_s'] / s['qp_solves']:.1f} us each)" if s.get("qp_solves") else ""),
    ]
    if "end_goal_distance" in s:
        lines.append(f"distance to goal at the end: {s['end_goal_distance']:.4f}  (the last waypoint)")
    for k in ("effort", "drone_path_length", "drone_path_shortest", "drone_path_ratio", "drone_reversals",
              "drone_path_length_unsmoothed", "drone_reversals_unsmoothed", "max_drone_jump", "duration_s"):
        if k in s:
            lines.append(f"{k.replace('_', ' ')}: {s[k]:.4f}" if isinstance(s[k], float) else
                         f"{k.replace('_', ' ')}: {s[k]}")
    if "drone_smoothing" in s:
        lines.append(f"drone smoothing: {s['drone_smoothing']}")
    if doc["waypoints"]:
        lines.append("waypoints (time | object pose | modes):")
        for k, w in enumerate(doc["waypoints"]):
            modes = " ".join(c["mode"] for c in w["contacts"])
            lines.append(f"  {k:3d} {w.get('time', 0.0):7.2f} s {np.round(w['object_pose'], 4).tolist()} | {modes}")
    return "\n".join(lines) + "\n"


def write_json(path: str, obj: Any) -> None:
    atomic_write(path, (json.dumps(obj, indent=1, allow_nan=True) + "\n").encode())
