"""Time along a plan: when each waypoint is reached (the plan document's ``"time"`` key).

Every waypoint is a static equilibrium (3.19)-(3.21), so the motion between
two waypoints starts and ends at rest: each segment k -> k+1 is flown on one
rest-to-rest trapezoidal profile s(tau), 0 <= tau <= T_k, s(0) = 0,
s(T_k) = 1, shared by every moving thing of the segment (the object along
the constant body twist of (3.7)-(3.8), each drone along the straight line
between its two positions). A thing that moves a distance d on the segment
has speed d s' and acceleration d s''; its limits (v, a) bound the profile's
peak rate and acceleration by v / d and a / d. The segment's profile is the
fastest trapezoid within the tightest of these bounds (all of them hold):

- each drone: ``max_speed`` and ``max_acceleration`` of its model
  (scenario.Drone, scenarios/library.yaml);
- the object, the quasi-static assumption of chapter 3: the speed and the
  acceleration of its centre of mass and its turn rate and angular
  acceleration stay below ``ObjectLimits`` (recorded in the plan's
  ``request.timing``), so that inertial forces (at most mass x 0.5 m/s^2,
  5% of the weight by default) stay small against the weight and the
  contact forces the waypoints balance.

``segment_profile`` and ``profile`` are the same trapezoid for the planner
(times) and for the flight check (reference trajectory between waypoints).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import List, Sequence, Tuple

import numpy as np

from .se2 import rotation, wrap

DEFAULT_DRONE_MAX_SPEED = 1.0
"""m/s: a drone model without ``max_speed``."""
DEFAULT_DRONE_MAX_ACCELERATION = 1.0
"""m/s^2: a drone model without ``max_acceleration``."""
MIN_SEGMENT_S = 0.02
"""s: the shortest segment; one in which nothing moves (or almost nothing) takes this long, so that
times strictly increase."""
_MIN_DISTANCE = 1e-12


@dataclass(frozen=True)
class ObjectLimits:
    """The quasi-static assumption as motion limits of the object (centre of mass and turn)."""
    max_speed: float = 0.5             # m/s
    max_acceleration: float = 0.5      # m/s^2
    max_turn_rate: float = 1.0         # rad/s
    max_angular_acceleration: float = 1.0  # rad/s^2

    def __post_init__(self):
        for k, v in asdict(self).items():
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise ValueError(f"timing.{k}: {v!r}: must be a finite number > 0")

    def as_dict(self) -> dict:
        return asdict(self)


def com_of(pose: Sequence[float], com_body: Sequence[float]) -> np.ndarray:
    """World position of the centre of mass at an object pose."""
    return np.asarray(pose[:2], float) + rotation(pose[2]) @ np.asarray(com_body, float)


def angle_step(th0: float, th1: float) -> float:
    """th1 - th0 wrapped to [-pi, pi)."""
    return wrap(th1 - th0)


def segment_profile(bounds: Sequence[Tuple[float, float, float]]) -> Tuple[float, float, float]:
    """The fastest rest-to-rest trapezoid s(tau) from 0 to 1 under every (distance, speed, acceleration)
    bound: (duration T, peak rate V, acceleration A) with d V <= speed and d A <= acceleration for each.

    A bound with distance 0 does not limit. A segment shorter than MIN_SEGMENT_S (nothing or almost
    nothing moves) becomes the triangle of that duration, slower than every bound allows."""
    V = A = math.inf
    for d, v, a in bounds:
        if d > _MIN_DISTANCE:
            V = min(V, v / d)
            A = min(A, a / d)
    if not math.isfinite(V):  # nothing moves
        T = 0.0
    elif V * V / A >= 1.0:  # a triangle: the peak rate is never reached
        T = 2.0 * math.sqrt(1.0 / A)
    else:
        T = 1.0 / V + V / A
    if T < MIN_SEGMENT_S:
        T = MIN_SEGMENT_S
        return T, 2.0 / T, 4.0 / (T * T)
    if V * V / A >= 1.0:
        return T, A * T / 2.0, A
    return T, V, A


def profile(tau: np.ndarray, T: float, V: float, A: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s, s', s'' of the trapezoid (T, V, A) at times tau (clipped to [0, T])."""
    tau = np.clip(np.asarray(tau, float), 0.0, T)
    ta = V / A  # end of the acceleration phase
    s = np.where(tau < ta, 0.5 * A * tau ** 2,
                 np.where(tau <= T - ta, 0.5 * A * ta ** 2 + V * (tau - ta), 1.0 - 0.5 * A * (T - tau) ** 2))
    ds = np.where(tau < ta, A * tau, np.where(tau <= T - ta, V, A * (T - tau)))
    dds = np.where(tau < ta, A, np.where(tau <= T - ta, 0.0, -A))
    return s, ds, dds


def segment_bounds(w0: dict, w1: dict, drones: Sequence[dict], com_body, limits: ObjectLimits):
    """The (distance, speed, acceleration) bounds of the motion from waypoint w0 to w1."""
    out = []
    p0, p1 = np.asarray(w0["drone_positions"], float), np.asarray(w1["drone_positions"], float)
    for j, d in enumerate(drones):
        out.append((float(np.linalg.norm(p1[j] - p0[j])), drone_max_speed(d), drone_max_acceleration(d)))
    q0, q1 = w0["object_pose"], w1["object_pose"]
    out.append((float(np.linalg.norm(com_of(q1, com_body) - com_of(q0, com_body))),
                limits.max_speed, limits.max_acceleration))
    out.append((abs(angle_step(q0[2], q1[2])), limits.max_turn_rate, limits.max_angular_acceleration))
    return out


def drone_max_speed(d) -> float:
    v = d.get("max_speed") if isinstance(d, dict) else getattr(d, "max_speed", None)
    return DEFAULT_DRONE_MAX_SPEED if v is None else float(v)


def drone_max_acceleration(d) -> float:
    v = d.get("max_acceleration") if isinstance(d, dict) else getattr(d, "max_acceleration", None)
    return DEFAULT_DRONE_MAX_ACCELERATION if v is None else float(v)


def assign_times(waypoints: List[dict], drones: Sequence[dict], com_body, limits: ObjectLimits = ObjectLimits()
                 ) -> List[dict]:
    """Set ``"time"`` (s from the first waypoint) on every waypoint, in place; return the list.

    ``drones`` are the plan document's drone entries (``max_speed``,
    ``max_acceleration``), ``com_body`` the object's centre of mass (body
    frame). Segment k takes the duration of ``segment_profile`` over its bounds."""
    t = 0.0
    for k, w in enumerate(waypoints):
        if k:
            t += segment_profile(segment_bounds(waypoints[k - 1], w, drones, com_body, limits))[0]
        w["time"] = round(t, 9)
    return waypoints
