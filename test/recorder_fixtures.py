"""Plan documents for the recorder and live-view tests.

``handmade_document()`` builds a small, physically consistent plan document
(DESIGN.md contract) by hand: a 1 m x 1 m square of 1 kg on a table, two
drones on 1 m cables at its top corners, three waypoints. The first two slide
the square to the right (both ground contacts ``right-slide`` on the edge of
their friction cones, both cables strained); the last rests it (contacts
``fixed``), drone_0's cable ``loose``. Every waypoint's forces are solved so
that force and moment balance hold exactly (checked by ``equilibrium_residual``).

``planner_document()`` returns the real planner's document when
``uav_manip_planner.api.plan`` exists, else None.
"""
from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

G = 9.81
MASS = 1.0
MU_OBJ = 1.0
MU_ENV = 0.5
MU = MU_OBJ * MU_ENV
DRONE_MASS = 0.5
CABLE = 1.0
HALF = 0.5
ATTACH = [np.array([-HALF, HALF]), np.array([HALF, HALF])]     # body frame
CORNERS = [np.array([-HALF, -HALF]), np.array([HALF, -HALF])]  # body frame, bottom corners


def _rot(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def _cross(r: np.ndarray, f: np.ndarray) -> float:
    return float(r[0] * f[1] - r[1] * f[0])


def _sliding_waypoint(x: float, tilt: float) -> Dict[str, Any]:
    """Square at (x, 0.5, 0) sliding right; cables tilted by ``tilt`` (rad) toward +x.

    Unknowns: cable tensions T0, T1 and normal forces N0, N1 (friction
    -MU*N at each contact, the cone's edge opposing the motion); three balance
    equations plus N0 = N1.
    """
    q = np.array([x, HALF, 0.0])
    u = np.array([math.sin(tilt), math.cos(tilt)])
    centre = q[:2]
    attach_w = [centre + a for a in ATTACH]
    corner_w = [centre + c for c in CORNERS]
    cone = np.array([-MU, 1.0])
    a_mat = np.zeros((4, 4))
    b = np.zeros(4)
    for j, (pt, f) in enumerate([(attach_w[0], u), (attach_w[1], u), (corner_w[0], cone), (corner_w[1], cone)]):
        a_mat[0, j] = f[0]
        a_mat[1, j] = f[1]
        a_mat[2, j] = _cross(pt - centre, f)
    a_mat[3, 2], a_mat[3, 3] = 1.0, -1.0
    b[1] = MASS * G
    t0, t1, n0, n1 = np.linalg.solve(a_mat, b)
    assert min(t0, t1, n0, n1) > 0.0, (t0, t1, n0, n1)
    drones = [attach_w[0] + CABLE * u, attach_w[1] + CABLE * u]
    cable_forces = [t0 * u, t1 * u]
    return _waypoint(q, drones, cable_forces, ["strained", "strained"],
                     [(corner_w[0], n0 * cone, "right-slide"), (corner_w[1], n1 * cone, "right-slide")])


def _resting_waypoint(x: float, tension: float) -> Dict[str, Any]:
    """Square at rest at (x, 0.5, 0): drone_0 loose, drone_1 holds ``tension`` N straight up."""
    q = np.array([x, HALF, 0.0])
    centre = q[:2]
    attach_w = [centre + a for a in ATTACH]
    corner_w = [centre + c for c in CORNERS]
    up = np.array([0.0, 1.0])
    # N0 + N1 = m g - T;  moment: -0.5 N0 + 0.5 N1 + 0.5 T = 0
    total = MASS * G - tension
    n1 = 0.5 * (total - tension)
    n0 = total - n1
    assert n0 > 0 and n1 > 0
    drones = [attach_w[0] + np.array([0.1, 0.6]), attach_w[1] + CABLE * up]
    return _waypoint(q, drones, [np.zeros(2), tension * up], ["loose", "strained"],
                     [(corner_w[0], n0 * up, "fixed"), (corner_w[1], n1 * up, "fixed")])


def _waypoint(q: np.ndarray, drones: List[np.ndarray], cable_forces: List[np.ndarray], cable_modes: List[str],
              env: List[Tuple[np.ndarray, np.ndarray, str]]) -> Dict[str, Any]:
    contacts: List[Dict[str, Any]] = []
    for point, force, mode in env:
        contacts.append({"type": "environment", "point": point.tolist(), "normal": [0.0, 1.0],
                         "mode": mode, "mu": MU, "force": force.tolist()})
    attach_w = [q[:2] + _rot(q[2]) @ a for a in ATTACH]
    for i, (f, mode) in enumerate(zip(cable_forces, cable_modes)):
        contacts.append({"type": "attachment", "drone": i, "point": attach_w[i].tolist(),
                         "mode": mode, "force": f.tolist()})
    thrusts = [(f + np.array([0.0, DRONE_MASS * G])).tolist() for f in cable_forces]
    return {"object_pose": q.tolist(), "drone_positions": [d.tolist() for d in drones],
            "thrusts": thrusts, "contacts": contacts}


def handmade_document() -> Dict[str, Any]:
    """A 2-drone, 3-waypoint plan document with environment and attachment contacts."""
    waypoints = [_sliding_waypoint(0.0, 0.25), _sliding_waypoint(0.1, 0.3), _resting_waypoint(0.2, 2.0)]
    return {
        "format": "uav_manip_planner/plan", "version": 1,
        "scenario": "square_on_surface", "variant": 1,
        "request": {"start": [0.0, 0.5, 0.0], "goal": [0.2, 0.5, 0.0], "goal_radius": 0.2, "w_r": 1.0, "seed": 0},
        "success": True, "reason": "goal reached",
        "stats": {"planning_time_s": 0.12, "tree_nodes": 5, "sampled_nodes": 9, "path_nodes": 3,
                  "min_goal_distance": 0.0, "qp_solves": 42},
        "gravity": G,
        "max_penetration": 0.01,
        "object": {"mass": MASS, "com": [0.0, 0.0], "friction": MU_OBJ,
                   "polygons": [[[-HALF, -HALF], [HALF, -HALF], [HALF, HALF], [-HALF, HALF]]]},
        "drones": [{"name": f"drone_{i}", "mass": DRONE_MASS, "max_thrust": 20.0, "max_tilt": 0.7,
                    "cable_length": CABLE, "attachment": ATTACH[i].tolist()} for i in range(2)],
        "environment": [{"name": "ground", "friction": MU_ENV,
                         "vertices": [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]},
                        {"name": "bump", "friction": 0.8,
                         "vertices": [[2.0, 0.0], [2.3, 0.0], [2.3, 0.2], [2.0, 0.2]]}],
        "waypoints": waypoints,
    }


def handmade_tree() -> Dict[str, Any]:
    """A tree JSON of 5 nodes whose path (0, 2, 4) is the handmade document's waypoints."""
    doc = handmade_document()
    poses = [wp["object_pose"] for wp in doc["waypoints"]]
    drones = [wp["drone_positions"] for wp in doc["waypoints"]]
    nodes = [
        {"id": 0, "pose": poses[0], "parent": None, "modes": None, "drone_positions": drones[0]},
        {"id": 1, "pose": [-0.1, 0.5, 0.0], "parent": 0, "modes": ["left-slide", "left-slide", "strained", "strained"],
         "drone_positions": drones[0]},
        {"id": 2, "pose": poses[1], "parent": 0, "modes": ["right-slide", "right-slide", "strained", "strained"],
         "drone_positions": drones[1]},
        {"id": 3, "pose": [0.1, 0.7, 0.1], "parent": 2, "modes": ["separate", "separate", "strained", "strained"],
         "drone_positions": drones[1]},
        {"id": 4, "pose": poses[2], "parent": 2, "modes": ["right-slide", "right-slide", "strained", "strained"],
         "drone_positions": drones[2]},
    ]
    return {"format": "uav_manip_planner/tree", "version": 1, "scenario": "square_on_surface", "variant": "1",
            "nodes": nodes, "path": [0, 2, 4]}


def equilibrium_residual(doc: Dict[str, Any], k: int) -> float:
    """Largest |force| or |moment| residual of waypoint k (forces on the object + weight)."""
    wp = doc["waypoints"][k]
    q = np.asarray(wp["object_pose"], dtype=float)
    com = q[:2] + _rot(q[2]) @ np.asarray(doc["object"]["com"], dtype=float)
    weight = np.array([0.0, -doc["object"]["mass"] * doc["gravity"]])
    total_f = weight.copy()
    total_m = 0.0
    for c in wp["contacts"]:
        f = np.asarray(c["force"], dtype=float)
        total_f += f
        total_m += _cross(np.asarray(c["point"], dtype=float) - q[:2], f)
    total_m += _cross(com - q[:2], weight)
    return float(max(np.max(np.abs(total_f)), abs(total_m)))


def planner_document() -> Optional[Tuple[Dict[str, Any], Dict[str, Any]]]:
    """(document, tree) from the real planner, or None while ``api.plan`` does not exist yet."""
    try:
        from uav_manip_planner import api
    except ImportError:
        return None
    plan = getattr(api, "plan", None)
    if plan is None:
        return None
    try:
        result = plan("square_on_surface", "1", planner="report", seed=0, time_limit=10.0)
    except NotImplementedError:
        return None
    return result.document, result.tree
