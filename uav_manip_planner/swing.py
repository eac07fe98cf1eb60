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
mode's period 2 pi / sqrt(min eig(M_r^-1 K_r)) is what timing.py shapes an
air segment's profile to: a drone motion whose acceleration and deceleration
each last one period leaves the pendulum at rest after each (zero residual
vibration), whereas the rest-to-rest profiles of one short segment after
another can pump the swing up.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple

import numpy as np

_H = 1e-5  # finite-difference step (m, rad)


def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def _gradient_hessian(f, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Central finite differences of a scalar function of q (3,)."""
    g = np.zeros(3)
    h = np.zeros((3, 3))
    f0 = f(q)
    for i in range(3):
        e = np.zeros(3)
        e[i] = _H
        fp, fm = f(q + e), f(q - e)
        g[i] = (fp - fm) / (2 * _H)
        h[i, i] = (fp - 2 * f0 + fm) / (_H * _H)
        for j in range(i):
            d = np.zeros(3)
            d[j] = _H
            h[i, j] = h[j, i] = (f(q + e + d) - f(q + e - d) - f(q - e + d) + f(q - e - d)) / (4 * _H * _H)
    return g, h


def period(mass: float, inertia: float, com_body, gravity: float, pose,
           cables: Sequence[Tuple[Sequence[float], Sequence[float]]]) -> Optional[float]:
    """The slowest swing's period (s) of the object at ``pose`` hanging from ``cables``, each
    (attachment in the body frame, drone position in the world), the drones held; None where the
    cables alone do not hold it there (no equilibrium with pulling cables), where they leave it no
    motion (three or more independent cables), or where it hangs unstably."""
    q0 = np.asarray(pose, float)
    com_body = np.asarray(com_body, float)
    if not cables or mass <= 0:
        return None

    def potential(q):
        return mass * gravity * (q[1] + (_rot(q[2]) @ com_body)[1])

    def length(j):
        r, d = np.asarray(cables[j][0], float), np.asarray(cables[j][1], float)
        return lambda q: float(np.linalg.norm(d - (q[:2] + _rot(q[2]) @ r)))

    grad_u, hess_u = _gradient_hessian(potential, q0)
    rows, hessians = [], []
    for j in range(len(cables)):
        g, h = _gradient_hessian(length(j), q0)
        rows.append(g)
        hessians.append(h)
    J = np.array(rows)
    lam, *_ = np.linalg.lstsq(J.T, -grad_u, rcond=None)
    weight = mass * gravity
    if np.linalg.norm(J.T @ lam + grad_u) > 1e-6 * max(1.0, weight) or np.any(lam < -1e-9 * max(1.0, weight)):
        return None  # the cables alone do not hold it here
    _, sv, vt = np.linalg.svd(J)
    rank = int(np.count_nonzero(sv > 1e-9 * max(1.0, sv[0])))
    N = vt[rank:].T
    if N.shape[1] == 0:
        return None
    c = _rot(q0[2]) @ com_body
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
    strained = [c["drone"] for c in contacts if c.get("type") == "attachment" and c.get("mode") == "strained"]
    if not strained:
        return None
    obj = doc["object"]
    cables = [(doc["drones"][j]["attachment"], w["drone_positions"][j]) for j in strained]
    return period(float(obj["mass"]), float(obj.get("inertia") or 0.0), obj["com"], float(doc["gravity"]),
                  w["object_pose"], cables)
