"""Whether a quasi-static equilibrium survives a disturbance: the object's motion about it, linearised,
with the drones held where the plan puts them.

Every waypoint of a plan is an equilibrium (3.20), but some are balances on a knife's edge. A square
dragged on one corner by one cable is in equilibrium at every angle near the planned one; a nudge
turns it, nothing turns it back, and in flight it tips over. What decides it is the object's
remaining freedom once its constraints are taken as they are in the mode:

- an environment contact that carries force (normal force above ``CARRYING`` of the object's weight)
  keeps its point on the surface; a fixed one also keeps it from sliding (a pin), a sliding one
  is pushed by its normal force and the friction mu N against its sliding direction, as in (3.17);
- a strained cable keeps its attachment point at its length from its drone, which stays put (the
  drones fly to positions: a position controller holds them);
- separate contacts and loose cables constrain nothing.

With J the Jacobian of these constraints in the object's coordinates q = (x, y, theta), the object can
still move along the null space of J (its columns B, ``d`` of them). The constrained dynamics,
quasi-static (velocities zero) about the equilibrium,

    M B a = Q_g(q) + W(q) lambda,

with M the object's inertia, Q_g its weight, W the constraint forces' directions (the friction's
included), give the accelerations a along B and the constraint forces lambda at any pose q of the
constraint manifold (a least-squares solve of 3 equations). At the equilibrium a = 0. Near it,
a = A e for a displacement e along B; A is found by forward differences. The equilibrium is
stable when every eigenvalue of A has a real part below -``STABLE_RATE`` (the
displacement then oscillates about the equilibrium at a frequency of at least sqrt(STABLE_RATE), a
period of at most 2 pi s); d = 0 (the object held rigidly by its constraints) is stable.

The decision and its measurements are in docs/decisions.md ("Stable slides").
"""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

import numpy as np

from .mechanics import body_mass_matrix, external_wrench
from .se2 import rotation

#: s^-2: the least restoring rate (minus the largest real part of A's eigenvalues) of a stable equilibrium.
STABLE_RATE = 1.0
#: A contact or a cable that carries less than this fraction of the object's weight is about to leave:
#: it constrains nothing here.
CARRYING = 0.01
_VERTEX = 1e-3  # m: a contact point this close to one of the object's vertices is that vertex
_STEP = 1e-6  # the differences' displacement (m, rad)


class _Constraint:
    """One scalar constraint g(q) = 0: its gradient and the generalised force of its multiplier."""

    def __init__(self, kind: str, body_point, direction, world_point, friction: float = 0.0):
        self.kind = kind  # "surface": an object point on a surface; "face": a world point on a face; "cable"
        self.b = (float(body_point[0]), float(body_point[1]))  # body frame: the object point, a face point
        self.d = (float(direction[0]), float(direction[1]))  # world (surface) or body (face): the direction
        self.p = (float(world_point[0]), float(world_point[1]))  # world: surface point, face contact, drone
        self.mu = friction  # signed: -mu for right-slide, +mu for left-slide, 0 for a pin

    def gradient_force(self, q) -> Tuple[tuple, tuple]:
        """(the gradient of g at q, the generalised force (f_x, f_y, moment about the body origin) of a
        unit multiplier: the constraint's force, a sliding contact's friction mu N included)."""
        c, s = math.cos(q[2]), math.sin(q[2])
        bx, by = self.b
        if self.kind == "surface":
            ax, ay = c * bx - s * by, s * bx + c * by  # the point's lever
            nx, ny = self.d
            grad = (nx, ny, ax * ny - ay * nx)
        elif self.kind == "face":
            dx, dy = self.d
            nx, ny = c * dx - s * dy, s * dx + c * dy
            ax, ay = self.p[0] - q[0], self.p[1] - q[1]
            grad = (-nx, -ny, ny * -ax + nx * ay)
        else:  # cable: attachment self.b, drone self.p
            ax, ay = c * bx - s * by, s * bx + c * by
            vx, vy = self.p[0] - q[0] - ax, self.p[1] - q[1] - ay
            dist = math.hypot(vx, vy)
            nx, ny = vx / dist, vy / dist
            grad = (-nx, -ny, -(ax * ny - ay * nx))
        # the sliding friction per unit normal force: mu along -x of the contact frame (x = (n_y, -n_x),
        # (3.11)) for right-slide, +x for left-slide
        fx, fy = nx + self.mu * ny, ny - self.mu * nx
        return grad, (fx, fy, ax * fy - ay * fx)


def _object_vertex(polygons: Sequence[np.ndarray], p) -> bool:
    px, py = float(p[0]), float(p[1])
    return any(math.hypot(vx - px, vy - py) < _VERTEX for poly in polygons for vx, vy in poly.tolist())


def _carrying(scenario, state, modes, lam):
    """(environment contacts that carry, with their modes; indices of the strained cables that carry)."""
    least = CARRYING * scenario.obj.mass * scenario.gravity
    n_env = len(state.env)
    env = [(c, m) for i, (c, m) in enumerate(zip(state.env, modes[:n_env]))
           if m not in ("separate", "loose") and lam[2 * i + 1] >= least]
    cables = [j for j in range(len(state.att)) if modes[n_env + j] == "strained" and
              math.hypot(lam[2 * (n_env + j)], lam[2 * (n_env + j) + 1]) >= least]
    return env, cables


def _held_rigidly(state, env, cables, drone_positions) -> bool:
    """The constraints' Jacobian at the state has rank 3. Each of its rows is, up to sign, the
    constraint's line as a wrench (f, a x f): the contact's normal (and for a fixed one its
    tangent) at the contact's lever a, the cable's direction at its attachment's."""
    if sum(2 if m == "fixed" else 1 for _, m in env) + len(cables) < 3:
        return False
    c_, s_ = math.cos(state.q[2]), math.sin(state.q[2])
    rows = []
    for c, m in env:
        ax, ay = c_ * c.point[0] - s_ * c.point[1], s_ * c.point[0] + c_ * c.point[1]
        nx, ny = c_ * c.normal[0] - s_ * c.normal[1], s_ * c.normal[0] + c_ * c.normal[1]
        rows.append((nx, ny, ax * ny - ay * nx))
        if m == "fixed":
            rows.append((ny, -nx, -ax * nx - ay * ny))
    for j in cables:
        p = state.att[j].point
        ax, ay = c_ * p[0] - s_ * p[1], s_ * p[0] + c_ * p[1]
        ux, uy = drone_positions[j][0] - state.q[0] - ax, drone_positions[j][1] - state.q[1] - ay
        rows.append((ux, uy, ax * uy - ay * ux))
    sv = np.linalg.svd(np.array(rows), compute_uv=False)
    return bool(sv[-1] > 1e-9 * max(1.0, sv[0]))


def constraints(scenario, state, modes, lam, drone_positions) -> List[_Constraint]:
    """The constraints of the module docstring at the state's pose (body-frame contacts of ``state``)."""
    q = state.q
    r = rotation(q[2])
    env, cables = _carrying(scenario, state, modes, lam)
    out: List[_Constraint] = []
    for c, m in env:
        t_b = np.array([c.normal[1], -c.normal[0]])  # the contact frame's x axis, body frame
        mu = {"right-slide": -c.mu, "left-slide": c.mu}.get(m, 0.0)
        dirs = [(c.normal, mu)] + ([(t_b, 0.0)] if m == "fixed" else [])
        world = q[:2] + r @ c.point
        vertex = _object_vertex(scenario.obj.polygons, c.point)
        for d, f in dirs:
            if vertex:
                out.append(_Constraint("surface", c.point, r @ d, world, f))
            else:
                out.append(_Constraint("face", c.point, d, world, f))
    for j in cables:
        out.append(_Constraint("cable", state.att[j].point, (0.0, 0.0), drone_positions[j]))
    return out


def _evaluate(cons: Sequence[_Constraint], q) -> Tuple[np.ndarray, np.ndarray]:
    """(J, W): the constraints' gradients as rows, their unit multipliers' generalised forces as columns."""
    rows = [c.gradient_force(q) for c in cons]
    return np.array([x[0] for x in rows]).reshape(-1, 3), np.array([x[1] for x in rows]).reshape(-1, 3).T


def _null_space(J: np.ndarray) -> np.ndarray:
    if J.shape[0] == 0:
        return np.eye(3)
    _, s, vt = np.linalg.svd(J)
    rank = int(np.sum(s > 1e-9 * max(1.0, s[0])))
    return vt[rank:].T


def _world(theta: float) -> np.ndarray:
    """The map of a body-frame twist or wrench (x, y, theta) to the world frame at angle theta."""
    T = np.eye(3)
    T[:2, :2] = rotation(theta)
    return T


def _mass_matrix(obj, theta: float) -> np.ndarray:
    """Kinetic energy 1/2 v^T M v of the twist (x', y', theta') of the body origin, world frame: the
    body frame's (mechanics.body_mass_matrix) turned by theta."""
    T = _world(theta)
    return T @ body_mass_matrix(obj) @ T.T


def _weight(scenario, theta: float) -> np.ndarray:
    """The weight (3.19) as a world-frame wrench about the body origin."""
    return _world(theta) @ external_wrench([0.0, 0.0, theta], scenario)


def _acceleration(scenario, cons, q, basis: np.ndarray) -> np.ndarray:
    """a of M B a = Q_g + W lambda at q, in the coordinates of ``basis`` (the null space at the
    equilibrium, carried onto the null space at q)."""
    J, W = _evaluate(cons, q)
    B = _null_space(J)
    B = B @ (B.T @ basis)
    system = np.hstack([W, -_mass_matrix(scenario.obj, q[2]) @ B])
    sol = np.linalg.lstsq(system, -_weight(scenario, q[2]), rcond=None)[0]
    return sol[W.shape[1]:]


def restoring_rate(scenario, state, modes, lam, drone_positions) -> float:
    """Minus the largest real part of A's eigenvalues (module docstring), s^-2: inf where the
    constraints hold the object rigidly. A is taken by forward differences at q0 + e b_k, off
    the constraint manifold by O(e^2) (its curvature enters through J(q) and W(q)), so A is
    within O(e) of the manifold's."""
    env, cables = _carrying(scenario, state, modes, lam)
    if _held_rigidly(state, env, cables, drone_positions):
        return math.inf
    cons = constraints(scenario, state, modes, lam, drone_positions)
    q0 = np.array(state.q, float)
    basis = _null_space(_evaluate(cons, q0)[0])
    d = basis.shape[1]
    a0 = _acceleration(scenario, cons, q0, basis)
    A = np.zeros((d, d))
    for k in range(d):
        A[:, k] = (_acceleration(scenario, cons, q0 + _STEP * basis[:, k], basis) - a0) / _STEP
    return float(-np.max(np.linalg.eigvals(A).real))


def stable(scenario, state, modes, lam, drone_positions, rate: float = STABLE_RATE) -> bool:
    """The equilibrium is stable (module docstring)."""
    r = restoring_rate(scenario, state, modes, lam, drone_positions)
    return not r < rate


def slide_holds(scenario, state, modes, lam, drone_positions) -> bool:
    """A motion in which no environment contact slides, or a stable one (:func:`stable`): what the
    default planner asks of every slide it plans (``stable_slides``)."""
    if not any(m in ("right-slide", "left-slide") for m in modes[:len(state.env)]):
        return True
    return stable(scenario, state, modes, lam, drone_positions)
