"""Drone paths of a plan: how far they are from the shortest, their back-and-forth, and a smoothing pass.

Measures (per drone j, over the plan's waypoints):

- ``length``: the drone's polyline length;
- ``shortest``: the shortest polyline a drone on a cable of its length could
  fly past the same object poses with the same cable modes: each position
  cable_length from the attachment point at that waypoint's pose where the
  cable is strained, within it where it is loose (forces and limits ignored;
  the shortest near the plan's own path, by projected gradient);
- ``reversals``: direction reversals, consecutive moves of at least
  ``REVERSAL_MIN_MOVE`` whose directions differ by more than 90 degrees.

The smoothing pass (``smooth``) pulls each waypoint's drones towards the
midpoint of their neighbours' positions (a string pulled tight; the first
and the last waypoint, the start and the goal's hold, stay), keeping
every waypoint an equilibrium of the same contact modes: the forces are
re-solved within the waypoint's modes with each cable's force as close as
they allow to its tension before, pointing at the pulled position
(``forces_towards``, (3.21) with that objective and the constraints
(3.17)-(3.20); keeping the tensions keeps the environment's share of the
load, so a contact the plan presses stays pressed); the drones follow by
the inverse configuration (3.16) and thrust (3.15) within the limits of
3.2.3; a drone on a loose cable flies to the pulled position when it is
within cable length and free. A change is kept only when it shortens the
drones' two moves around the waypoint and the drones fly to and from it
clear of everything, none more than ``max_jump`` (Mechanics.flight_ok). Quasi-dynamic waypoints keep their forces.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from . import stability
from .mechanics import Mechanics, PoseState, Modes, cable_force_maps, force_constraints
from .se2 import rotation

REVERSAL_MIN_MOVE = 0.01
"""m: shorter moves neither count as a reversal nor separate two moves that reverse."""
SWEEPS = 4
SHORTEST_EPS = (0.1, 0.01, 0.001)
SHORTEST_ITERATIONS = 100
_GAIN = 1e-6


@dataclass
class DronePathStats:
    """Length, shortest length through the same object poses, and reversals of each drone's path."""
    length: List[float]
    shortest: List[float]
    reversals: List[int]

    def as_stats(self) -> Dict[str, float]:
        """The plan's stats entries: totals over the drones and the ratio of the totals (the last two
        only when the shortest lengths were computed)."""
        total = float(sum(self.length))
        out = {"drone_path_length": total, "drone_reversals": int(sum(self.reversals))}
        if self.shortest:
            best = float(sum(self.shortest))
            out.update(drone_path_shortest=best, drone_path_ratio=total / best if best > 1e-9 else 1.0)
        return out


def attachment_points(waypoints: List[dict], drones: List[dict]) -> np.ndarray:
    """(n_waypoints, n_drones, 2): each drone's attachment point in the world at every waypoint."""
    out = np.zeros((len(waypoints), len(drones), 2))
    for k, w in enumerate(waypoints):
        q = w["object_pose"]
        r = rotation(q[2])
        for j, d in enumerate(drones):
            out[k, j] = np.asarray(q[:2]) + r @ np.asarray(d["attachment"], float)
    return out


def reversals(path: np.ndarray, min_move: float = REVERSAL_MIN_MOVE) -> int:
    """Direction reversals of a polyline: consecutive moves (of at least min_move) turning by > 90 deg."""
    moves = [m for m in np.diff(np.asarray(path, float), axis=0) if np.linalg.norm(m) >= min_move]
    return int(sum(1 for a, b in zip(moves, moves[1:]) if float(a @ b) < 0.0))


def polyline_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(path, float), axis=0), axis=1).sum())


def shortest_through_discs(centres: np.ndarray, radius, guess: Optional[np.ndarray] = None,
                           on_circle: Optional[np.ndarray] = None):
    """Length of the shortest polyline p_0 -> ... -> p_{n-1} with |p_k - centre_k| <= radius, and
    = radius where ``on_circle[k]`` (a strained cable).

    Discs only: a convex problem; with circles the same method finds the shortest near the guess.
    Accelerated projected gradient (FISTA) on the lengths smoothed by eps,
    sum sqrt(|p_{k+1} - p_k|^2 + eps^2), whose gradient is 4 / eps Lipschitz, with eps going from
    0.1 m to 1 mm (each stage from the last); the projection onto a disc is exact. Returns the exact
    length of the polyline found (feasible, so never below the minimum; within a few mm of it),
    and never more than the guess's (points within their discs; default the centres).

    Several polylines at once (one per drone): centres (m, n, 2), radius one per polyline, guess
    and on_circle (m, n, ...) likewise; the lengths are then an array of m, each as alone."""
    c = np.asarray(centres, float)
    single = c.ndim == 2
    if single:
        c = c[None]
        guess = None if guess is None else np.asarray(guess, float)[None]
        on_circle = None if on_circle is None else np.asarray(on_circle, bool)[None]
    if c.shape[1] < 2:
        return 0.0 if single else np.zeros(len(c))
    r_max = np.broadcast_to(np.asarray(radius, float), (len(c),))[:, None]
    x = (np.asarray(guess, float) if guess is not None else c).copy()

    circle = None if on_circle is None else np.asarray(on_circle, bool)

    def project(p):
        r = p - c
        rx, ry = r[:, :, 0], r[:, :, 1]
        scale = r_max / np.maximum(np.sqrt(rx * rx + ry * ry), 1e-300)
        if circle is None:
            np.minimum(1.0, scale, out=scale)
        else:
            scale = np.where(circle, scale, np.minimum(1.0, scale))
        return c + r * scale[:, :, None]

    def exact(p):
        d = np.diff(p, axis=1)
        return np.sqrt((d * d).sum(axis=2)).sum(axis=1)

    best = exact(x)
    g = np.zeros_like(x)
    for eps in SHORTEST_EPS:
        step = eps / 4.0
        ee = eps * eps
        y, x_prev, t = x.copy(), x.copy(), 1.0
        for _ in range(SHORTEST_ITERATIONS):
            d = y[:, 1:] - y[:, :-1]
            dx, dy = d[:, :, 0], d[:, :, 1]
            u = d / np.sqrt(dx * dx + dy * dy + ee)[:, :, None]
            g[:, 0] = -u[:, 0]  # the gradient of the smoothed lengths: -u_k + u_(k-1) at point k
            g[:, 1:-1] = u[:, :-1] - u[:, 1:]
            g[:, -1] = u[:, -1]
            x = project(y - step * g)
            t_next = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * t * t))
            y = x + ((t - 1.0) / t_next) * (x - x_prev)
            x_prev, t = x, t_next
    out = np.minimum(best, exact(x))
    return float(out[0]) if single else out


def _cable_mode(w: dict, j: int) -> str:
    return next((c["mode"] for c in w["contacts"] if c["type"] == "attachment" and c["drone"] == j), "loose")


def measure(waypoints: List[dict], drones: List[dict], shortest: Optional[List[float]] = None,
            with_shortest: bool = True) -> DronePathStats:
    """DronePathStats of a plan's waypoints (``drones``: the plan document's drone entries); ``shortest``
    when known (it depends only on the object poses and cable modes); without ``with_shortest`` the
    shortest lengths are not computed (an empty list)."""
    if not waypoints:
        return DronePathStats([], [], [])
    pos = np.array([w["drone_positions"] for w in waypoints], float)
    att = attachment_points(waypoints, drones)
    lengths = [polyline_length(pos[:, j]) for j in range(len(drones))]
    rev = [reversals(pos[:, j]) for j in range(len(drones))]
    if not with_shortest:
        return DronePathStats(lengths, [], rev)
    if shortest is not None:
        return DronePathStats(lengths, [shortest[j] for j in range(len(drones))], rev)
    strained = np.array([[_cable_mode(w, j) == "strained" for w in waypoints] for j in range(len(drones))])
    tight = shortest_through_discs(att.transpose(1, 0, 2), [d["cable_length"] for d in drones],
                                   guess=pos.transpose(1, 0, 2), on_circle=strained)
    return DronePathStats(lengths, [min(a, float(b)) for a, b in zip(lengths, tight)], rev)


def forces_towards(mech: Mechanics, state: PoseState, modes: Modes, targets: np.ndarray,
                   eps: float = 1e-6, reserve: float = 0.0) -> Optional[np.ndarray]:
    """(3.21) with the cable forces as close as the modes allow to the given world forces, one per
    drone (a loose cable's is zero by its mode): min sum_j |f_j - c_j|^2 + eps |lambda|^2 under the
    constraints (3.17)-(3.20) of the modes, f_j = S_j lambda the cable force of drone j; fixed
    contacts within (1 - reserve) mu."""
    A, b, C, l = force_constraints(state, modes, reserve)
    n = A.shape[1]
    H = 2.0 * eps * np.eye(n)
    g = np.zeros(n)
    for S, c in zip(cable_force_maps(state), targets):
        H += 2.0 * S.T @ S
        g -= 2.0 * S.T @ np.asarray(c, float)
    return mech.solver.solve(H, g, A, b, C, l)


def waypoint_friction_use(w: dict) -> float:
    """The largest |f_t| / (mu f_n) over a waypoint's fixed environment contacts (world forces and
    normals of the document), 0 without any."""
    use = 0.0
    for c in w["contacts"]:
        if c["type"] == "environment" and c["mode"] == "fixed":
            (fx, fy), (nx, ny) = c["force"], c["normal"]
            use = max(use, abs(fx * ny - fy * nx) / max(c["mu"] * (fx * nx + fy * ny), 1e-12))
    return use


def _local_length(pos: np.ndarray, k: int, p: np.ndarray) -> float:
    """The drones' summed moves into and out of waypoint k if they were at p there."""
    total = 0.0
    if k > 0:
        total += float(np.linalg.norm(p - pos[k - 1], axis=1).sum())
    if k + 1 < len(pos):
        total += float(np.linalg.norm(pos[k + 1] - p, axis=1).sum())
    return total


def smooth(mech: Mechanics, waypoints: List[dict], waypoint_dict, max_jump: float = math.inf,
           sweeps: int = SWEEPS, deadline: float = math.inf, friction_reserve: float = 0.0,
           stable_slides: bool = False) -> List[dict]:
    """The waypoints with the drones' paths pulled tight (module docstring); a new list, whose
    unchanged waypoints are the given dicts themselves (the changed ones are new). A waypoint's
    fixed contacts use no more of their friction than before or than 1 - ``friction_reserve``,
    whichever is more (the planner's friction reserve is kept); with ``stable_slides`` a slide's
    new forces keep it stable (stability.slide_holds), as the planner's own.

    ``waypoint_dict(mech, state, modes, lam, drone_state)`` builds a waypoint
    (plan_io.waypoint_dict). No waypoint is changed after ``deadline`` (time.perf_counter())."""
    out = list(waypoints)
    n = len(out)
    if n < 2:
        return out
    pos = np.array([w["drone_positions"] for w in out], float)
    moves = [0] * n  # changes of each waypoint so far
    seen: Dict[int, tuple] = {}  # per waypoint: the changes of it and its neighbours when last tried
    for _ in range(sweeps):
        changed = False
        for k in range(1, n - 1):  # the start and the goal's hold stay as planned
            if time.perf_counter() > deadline:
                return out
            around = (moves[k - 1], moves[k], moves[k + 1])
            if seen.get(k) == around:
                continue  # tried as it is, with these very neighbours, and left: the same outcome
            seen[k] = around
            w = out[k]
            if "quasi_dynamic" in w:
                continue
            target = 0.5 * (pos[k - 1] + pos[k + 1])
            st = mech.state(np.asarray(w["object_pose"], float))
            modes = tuple(c["mode"] for c in w["contacts"])
            if len(modes) != len(st.env) + len(st.att):
                continue  # the contacts at this pose are not those the waypoint lists
            q = st.q
            attach = [q[:2] + rotation(q[2]) @ c.point for c in st.att]
            tension = [float(np.linalg.norm(c["force"])) for c in w["contacts"] if c["type"] == "attachment"]
            wanted = np.array([f * (t - a) / max(1e-12, float(np.linalg.norm(t - a)))
                               for f, t, a in zip(tension, target, attach)])
            reserve = 1.0 - min(1.0, max(waypoint_friction_use(w), 1.0 - friction_reserve))
            lam = forces_towards(mech, st, modes, wanted, reserve=reserve)
            if lam is None:
                continue
            ds = mech.drones(st, modes, lam, target)
            if not ds.valid:
                continue
            if stable_slides and not stability.slide_holds(mech.scenario, st, modes, lam, ds.positions):
                continue
            poses = [np.asarray(out[i]["object_pose"], float) for i in (k - 1, k + 1)]
            if not (mech.flight_ok(pos[k - 1], ds.positions, max_jump, poses[0], q) and
                    mech.flight_ok(ds.positions, pos[k + 1], max_jump, q, poses[1])):
                continue
            if _local_length(pos, k, ds.positions) < _local_length(pos, k, pos[k]) - _GAIN:
                new = waypoint_dict(mech, st, modes, lam, ds)
                for key, value in w.items():
                    new.setdefault(key, value)
                out[k] = new
                pos[k] = ds.positions
                moves[k] += 1
                changed = True
        if not changed:
            break
    return out
