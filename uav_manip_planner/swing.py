"""How a load hanging from its cables swings: the period of its slowest swing about a waypoint.

A waypoint in the air holds the object on its strained cables, each drone
held in place: the object is a rigid body (mass m, moment of inertia I about
its centre of mass) on rods from fixed points. Linearised about the waypoint
(Lagrange: potential U = m g y_com, constraints phi_j(q) = |d_j - a_j(q)| for
the taut cables from drone d_j to attachment a_j, q = (x, y, theta)), the
small swings solve

    M_r x'' + K_r x = 0,   K_r = N^T (hess U + sum_j lambda_j hess phi_j) N,
                           M_r = N^T M N,

with N a basis of the motions the cables allow (the null space of the
constraint Jacobian J), lambda the cable tensions of the equilibrium
(J^T lambda = -grad U) and M the object's mass matrix in q. The slowest
mode's period 2 pi / sqrt(min eig(M_r^-1 K_r)) is what timing.py shapes a
run in the air to: a drone motion whose acceleration and deceleration each
last one period leaves the pendulum at rest after each (zero residual
vibration), whereas the rest-to-rest profiles of one short segment after
another can pump the swing up. The tensions lambda are the plan's own
cable forces where the waypoint lists them (with three or more cables the
geometry alone does not say how they share the weight).

stability.restoring_rate linearises the same constrained dynamics (and
contacts too) from the mechanics' state, by differences of accelerations;
this module needs only the plan document, as timing.py and the flight check
do. In the air the two agree (tested): the period is 2 pi / sqrt(rate).
"""
from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np

from .se2 import rotation


#: Cables closer than this to constraining a motion (a singular value of the constraint Jacobian
#: below this share of the largest: cables within about 3 degrees of parallel or of meeting in one
#: point) leave it free: the drones that hold them are not fixed points but give under a tracking
#: controller, and such a near-mechanism swings as the mechanism it nearly is.
RIGID_TOL = 0.05


def _turned(th: float) -> np.ndarray:
    """d/dtheta of the rotation matrix."""
    c, s = math.cos(th), math.sin(th)
    return np.array([[-s, -c], [c, -s]])


def period(mass: float, inertia: float, com_body, gravity: float, pose,
           cables: Sequence[Tuple[Sequence[float], Sequence[float]]],
           tensions: Optional[Sequence[float]] = None) -> Optional[float]:
    """The slowest swing's period (s) of the object at ``pose`` hanging from ``cables``, each
    (attachment in the body frame, drone position in the world), the drones held, with the cables'
    ``tensions`` (N; default the least-norm ones that hold it: more than two cables share the
    weight as the forces of the plan say, not by geometry alone); None where the cables alone do
    not hold it there (no equilibrium with pulling cables), where they leave it no motion (three
    or more cables not all parallel nor all through one point, to within RIGID_TOL), or where it
    hangs unstably."""
    q0 = np.asarray(pose, float)
    com_body = np.asarray(com_body, float)
    if not cables or mass <= 0:
        return None
    R, dR = rotation(q0[2]), _turned(q0[2])
    c = R @ com_body
    grad_u = np.array([0.0, mass * gravity, mass * gravity * (dR @ com_body)[1]])
    hess_u = np.zeros((3, 3))
    hess_u[2, 2] = -mass * gravity * c[1]
    rows, hessians = [], []
    for r, d in cables:  # phi = |d - a(q)|, a = p + R r: its gradient and Hessian in q
        r, d = np.asarray(r, float), np.asarray(d, float)
        e = d - (q0[:2] + R @ r)
        n = float(np.linalg.norm(e))
        if n < 1e-9:
            return None
        u = e / n
        Ja = np.column_stack([np.eye(2), dR @ r])
        rows.append(-u @ Ja)
        h = Ja.T @ (np.eye(2) - np.outer(u, u)) @ Ja / n
        h[2, 2] += float(u @ (R @ r))
        hessians.append(h)
    J = np.array(rows)
    if tensions is None:
        lam = np.linalg.lstsq(J.T, -grad_u, rcond=RIGID_TOL)[0]
    else:
        lam = np.asarray(tensions, float)
    weight = mass * gravity
    if np.linalg.norm(J.T @ lam + grad_u) > 1e-6 * max(1.0, weight) or np.any(lam < -1e-9 * max(1.0, weight)):
        return None  # the cables alone do not hold it here
    _, sv, vt = np.linalg.svd(J)
    rank = int(np.count_nonzero(sv > RIGID_TOL * sv[0]))
    N = vt[rank:].T
    if N.shape[1] == 0:
        return None
    Jc = np.array([[1.0, 0.0, -c[1]], [0.0, 1.0, c[0]]])
    M = mass * Jc.T @ Jc + np.diag([0.0, 0.0, max(inertia, 0.0)])
    K = hess_u + sum(l * h for l, h in zip(lam, hessians))
    Mr, Kr = N.T @ M @ N, N.T @ K @ N
    try:
        w2 = np.linalg.eigvals(np.linalg.solve(Mr, Kr)).real
    except np.linalg.LinAlgError:
        return None
    if not len(w2) or np.min(w2) <= 1e-9:
        return None
    return 2.0 * math.pi / math.sqrt(float(np.min(w2)))


def in_the_air(w: dict) -> bool:
    """Whether a plan document's waypoint keeps no environment contact (every one separate)."""
    return not any(c.get("type") == "environment" and c.get("mode") != "separate" for c in w.get("contacts", []))


def waypoint_period(doc: dict, w: dict) -> Optional[float]:
    """The swing period of a plan document's waypoint in the air (``in_the_air``, at least one
    strained cable), else None (on the ground nothing swings freely)."""
    contacts = w.get("contacts", [])
    if not in_the_air(w):
        return None
    strained = [c for c in contacts if c.get("type") == "attachment" and c.get("mode") == "strained"]
    if not strained:
        return None
    obj = doc["object"]
    cables = [(doc["drones"][c["drone"]]["attachment"], w["drone_positions"][c["drone"]]) for c in strained]
    tensions = [float(np.linalg.norm(c["force"])) for c in strained] if all("force" in c for c in strained) else None
    return period(float(obj["mass"]), float(obj.get("inertia") or 0.0), obj["com"], float(doc["gravity"]),
                  w["object_pose"], cables, tensions)
