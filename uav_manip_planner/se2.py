"""SE(2) algebra of the report, section 3.2.1, equations (3.1)-(3.10).

Poses are q = (x, y, theta) with theta in [-pi, pi); twists in coordinates are
xi = (v_x, v_y, omega) as in (3.3). All functions take and return numpy arrays.
"""
from __future__ import annotations

import math

import numpy as np

_SMALL = 1e-9


def wrap(theta: float) -> float:
    """Wrap an angle into [-pi, pi) (the range of (3.1))."""
    return (float(theta) + math.pi) % (2.0 * math.pi) - math.pi


def rotation(theta: float) -> np.ndarray:
    """R_WB of pose angle theta: body-frame vectors to world ones."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def pose_to_matrix(q) -> np.ndarray:
    """(3.1): q = (x, y, theta) -> g_WB, a 3x3 homogeneous matrix."""
    x, y, th = float(q[0]), float(q[1]), float(q[2])
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def matrix_to_pose(g: np.ndarray) -> np.ndarray:
    """Inverse of (3.1): g_WB -> q = (x, y, theta), theta in [-pi, pi)."""
    return np.array([g[0, 2], g[1, 2], wrap(math.atan2(g[1, 0], g[0, 0]))])


def wedge(xi) -> np.ndarray:
    """(3.4): twist coordinates (v_x, v_y, omega) -> twist matrix in se(2)."""
    vx, vy, w = float(xi[0]), float(xi[1]), float(xi[2])
    return np.array([[0.0, -w, vx], [w, 0.0, vy], [0.0, 0.0, 0.0]])


def vee(xi_hat: np.ndarray) -> np.ndarray:
    """(3.3): twist matrix -> twist coordinates (v_x, v_y, omega)."""
    return np.array([xi_hat[0, 2], xi_hat[1, 2], xi_hat[1, 0]])


def exp(xi) -> np.ndarray:
    """(3.5): matrix exponential of the twist with coordinates xi.

    For omega -> 0 the limit is the pure translation (the report's "identities").
    """
    c, s, tx, ty = _exp_parts(float(xi[0]), float(xi[1]), float(xi[2]))
    return np.array([[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]])


def _exp_parts(vx: float, vy: float, w: float):
    """cos, sin of the rotation and the translation (t_x, t_y) of exp of the twist (vx, vy, w)."""
    c, s = math.cos(w), math.sin(w)
    if abs(w) < _SMALL:
        return c, s, vx - 0.5 * w * vy, vy + 0.5 * w * vx
    return c, s, (vx * s - vy * (1.0 - c)) / w, (vx * (1.0 - c) + vy * s) / w


def log(g: np.ndarray) -> np.ndarray:
    """(3.6): matrix logarithm of g in SE(2), returned as twist coordinates.

    The rotation angle is taken in [-pi, pi); for theta -> 0 the limit
    (theta/2) cot(theta/2) -> 1 is used.
    """
    x, y = float(g[0, 2]), float(g[1, 2])
    th = wrap(math.atan2(g[1, 0], g[0, 0]))
    if abs(th) < _SMALL:
        a = 1.0 - th * th / 12.0
    else:
        a = 0.5 * th / math.tan(0.5 * th)
    half = 0.5 * th
    return np.array([a * x + half * y, -half * x + a * y, th])


def inverse(g: np.ndarray) -> np.ndarray:
    """Inverse of a homogeneous SE(2) matrix."""
    r = g[:2, :2]
    out = np.eye(3)
    out[:2, :2] = r.T
    out[:2, 2] = -r.T @ g[:2, 2]
    return out


def body_velocity(q0, q1, dt: float = 1.0) -> np.ndarray:
    """(3.8): body twist that takes pose q0 to q1 in time dt, log(g(q0)^-1 g(q1)) / dt written out
    in plain floats (on the hot path of steering and of the drones' flight checks; the product of
    the matrices is tested against it)."""
    th0 = float(q0[2])
    c, s = math.cos(th0), math.sin(th0)
    dx, dy = float(q1[0]) - float(q0[0]), float(q1[1]) - float(q0[1])
    x, y = c * dx + s * dy, -s * dx + c * dy
    th = wrap(float(q1[2]) - th0)
    a = 1.0 - th * th / 12.0 if abs(th) < _SMALL else 0.5 * th / math.tan(0.5 * th)
    half = 0.5 * th
    dt = float(dt)
    return np.array([(a * x + half * y) / dt, (-half * x + a * y) / dt, th / dt])


def integrate(q, v_b, dt: float) -> np.ndarray:
    """(3.7)/(3.26): pose after moving with body twist v_b for dt, g_WB(q) exp(v_b dt), written out
    (the hot path of every extension; the product of the matrices is tested against it)."""
    dt = float(dt)
    w = float(v_b[2]) * dt
    _, _, tx, ty = _exp_parts(float(v_b[0]) * dt, float(v_b[1]) * dt, w)
    th = float(q[2])
    c, s = math.cos(th), math.sin(th)
    return np.array([float(q[0]) + c * tx - s * ty, float(q[1]) + s * tx + c * ty, wrap(th + w)])


def angle_difference(a: float, b: float) -> float:
    """min(|a - b|, 2 pi - |a - b|) for angles in [-pi, pi), the angular term of (3.9)."""
    d = abs(wrap(float(a) - float(b)))
    return min(d, 2.0 * math.pi - d)


def distance(q1, q2, w_r: float = 1.0) -> float:
    """(3.9): translation distance plus w_r times the smallest angle difference."""
    return math.hypot(q1[0] - q2[0], q1[1] - q2[1]) + w_r * angle_difference(q1[2], q2[2])


def distances(nodes: np.ndarray, q, w_r: float = 1.0) -> np.ndarray:
    """(3.9) from every row of ``nodes`` (n, 3) to q, vectorised."""
    d = np.abs((nodes[:, 2] - q[2] + math.pi) % (2.0 * math.pi) - math.pi)
    return np.hypot(nodes[:, 0] - q[0], nodes[:, 1] - q[1]) + w_r * np.minimum(d, 2.0 * math.pi - d)


def adjoint(g: np.ndarray) -> np.ndarray:
    """(3.10): adjoint matrix Ad_g of g = (R, p), acting on twist coordinates (v_x, v_y, omega).

    The report prints the last column as (y, -x); the adjoint of SE(2) for the
    twist ordering (v, omega) is [[R, (y, -x)^T], [0, 1]], which is what (3.10)
    states. It satisfies g exp(xi) g^-1 = exp(Ad_g xi) (tested).
    """
    c, s, x, y = g[0, 0], g[1, 0], g[0, 2], g[1, 2]
    return np.array([[c, -s, y], [s, c, -x], [0.0, 0.0, 1.0]])
