"""Time along a plan: when each waypoint is reached and where the plan stops (the plan
document's ``"time"`` and ``"stop"`` keys).

Every waypoint is a static equilibrium (3.19)-(3.21). The plan is flown in
runs, each from rest to rest on one trapezoidal profile s(tau), s from 0 to
1, shared by every moving thing (the object along the constant body twist
of (3.7)-(3.8) of each segment, each drone along the straight line between
its positions): a run is a sequence of segments flown through without
stopping where nothing changes (``flies_through``: the same contacts and
modes, no contact skimmed, every mover's next move within
THROUGH_TOLERANCE of its last, the same swing), at an even pace in segments
(s = i / m at the run's i-th of m waypoints); every other waypoint is a
stop. A thing that moves a distance d on a segment of a run of m has speed
m d s' and acceleration m d s''; its limits (v, a) bound the profile's peak
rate and acceleration by v / (m d) and a / (m d). The run's profile is the
fastest trapezoid within the tightest of these bounds (all of them hold):

- each drone: ``max_speed`` and ``max_acceleration`` of its model
  (scenario.Drone, scenarios/library.yaml);
- the object, the quasi-static assumption of chapter 3: the speed and the
  acceleration of its centre of mass and its turn rate and angular
  acceleration stay below ``ObjectLimits`` (recorded in the plan's
  ``request.timing``), so that inertial forces (at most mass x 0.5 m/s^2,
  5% of the weight by default) stay small against the weight and the
  contact forces the waypoints balance;
- each drone's thrust reserve: what its max_thrust leaves above the plan's
  thrust must accelerate the drone and its share of the object
  (``thrust_reserve_bounds``: a load near the drones' limit moves slowly).

In the air the object hangs from its cables like a pendulum: where a run
starts in the air its profile is ``shaped`` to the load's slowest swing
period (swing.py), its acceleration and deceleration each lasting one
period, which leaves no swing after either (rest-to-rest profiles of one
short segment after another pump a swing up, and a carry accelerated to its
cruise in less than a period swings through the whole carry); a move so
short that accelerating it gently enough to swing the load at most
SWING_TOL is faster than two periods takes that gentle profile instead.

``run_profiles`` and ``phase`` are the same runs and trapezoids for the
planner (times) and for the flight check (reference trajectory between
waypoints).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .se2 import rotation, wrap
from .swing import in_the_air, waypoint_period

DEFAULT_DRONE_MAX_SPEED = 1.0
"""m/s: a drone model without ``max_speed``."""
DEFAULT_DRONE_MAX_ACCELERATION = 1.0
"""m/s^2: a drone model without ``max_acceleration``."""
THROUGH_TOLERANCE = 0.25
"""Consecutive moves of every mover that differ by at most this fraction of the larger one, and swing
periods that differ by at most this fraction, are flown through without stopping (``flies_through``)."""
SWING_TOL = 0.01
"""m: a run in the air may instead of its swing-shaped profile take one so gentle that the load's
swing, at most 2 a / omega^2 for the drones' largest acceleration a, stays within this (short moves)."""
THRUST_RESERVE_FLOOR = 0.02
"""The least share of a drone's max_thrust counted as its reserve for accelerating (a plan at its
thrust limit still moves, slowly)."""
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


def segment_bounds(w0: dict, w1: dict, drones: Sequence[dict], com_body, limits: ObjectLimits,
                   object_mass: float = 0.0):
    """The (distance, speed, acceleration) bounds of the motion from waypoint w0 to w1 (each drone's,
    then the centre of mass's and the turn's, of ``_moves``); with the object's mass, also each
    drone's thrust reserve (``thrust_reserve_bounds``)."""
    *drone_d, d_com, turn = [float(np.linalg.norm(m)) for m in _moves(w0, w1, com_body)]
    out = [(d, drone_max_speed(dr), drone_max_acceleration(dr)) for d, dr in zip(drone_d, drones)]
    out.append((d_com, limits.max_speed, limits.max_acceleration))
    out.append((turn, limits.max_turn_rate, limits.max_angular_acceleration))
    if object_mass > 0.0:
        out += thrust_reserve_bounds(w0, w1, drones, d_com, object_mass, drone_d)
    return out


def strained_drones(w: dict, n_drones: int) -> List[bool]:
    """Whether the waypoint strains each drone's cable (a plan document's contacts)."""
    return [any(c.get("type") == "attachment" and c.get("drone") == j and c.get("mode") == "strained"
                for c in w.get("contacts", [])) for j in range(n_drones)]


def thrust_reserve_bounds(w0: dict, w1: dict, drones: Sequence[dict], d_com: float, object_mass: float,
                          drone_d: Sequence[float]):
    """The accelerations the drones' thrust leaves room for: drone j's thrust at the segment's two
    waypoints is at most |T_j| of its max_thrust, so it can add at most max_thrust - |T_j| (at least
    THRUST_RESERVE_FLOOR of max_thrust) to accelerate itself (moving drone_d[j]) and, where its cable
    is strained, an equal share of the object (as the flight check's feed-forward does):
    (m_o / n d_com + m_j d_j) s'' within that, as a bound (m_o / n d_com + m_j d_j, inf, reserve)."""
    out = []
    strained = strained_drones(w0, len(drones))
    n = max(1, sum(strained))
    for j, d in enumerate(drones):
        if "max_thrust" not in d or "mass" not in d:
            continue
        used = max(float(np.linalg.norm(w["thrusts"][j])) for w in (w0, w1))
        reserve = max(float(d["max_thrust"]) - used, THRUST_RESERVE_FLOOR * float(d["max_thrust"]))
        mass_distance = (object_mass / n * d_com if strained[j] else 0.0) + float(d["mass"]) * drone_d[j]
        out.append((mass_distance, math.inf, reserve))
    return out


def drone_max_speed(d) -> float:
    v = d.get("max_speed") if isinstance(d, dict) else getattr(d, "max_speed", None)
    return DEFAULT_DRONE_MAX_SPEED if v is None else float(v)


def drone_max_acceleration(d) -> float:
    v = d.get("max_acceleration") if isinstance(d, dict) else getattr(d, "max_acceleration", None)
    return DEFAULT_DRONE_MAX_ACCELERATION if v is None else float(v)


def shaped(T: float, V: float, A: float, period: Optional[float]) -> Tuple[float, float, float]:
    """The trapezoid (T, V, A) made swing-free for a load that swings with ``period`` (None: it does
    not): its acceleration and its deceleration each last exactly one period, which leaves the
    swing at rest after each (a pulse of one period excites no residual swing), the fastest such
    within the rate V and the acceleration A. A near-instant move (MIN_SEGMENT_S) stays as it is."""
    if period is None or period <= 0.0 or T <= MIN_SEGMENT_S:
        return T, V, A
    V = min(V, 1.0 / period, A * period)  # no negative cruise; the acceleration within A
    return period + 1.0 / V, V, V / period


def _moves(w0: dict, w1: dict, com_body) -> List[np.ndarray]:
    """What moves from waypoint w0 to w1: each drone's displacement, the centre of mass's, the turn."""
    d = np.asarray(w1["drone_positions"], float) - np.asarray(w0["drone_positions"], float)
    com = com_of(w1["object_pose"], com_body) - com_of(w0["object_pose"], com_body)
    return list(d) + [com, np.array([angle_step(w0["object_pose"][2], w1["object_pose"][2])])]


def _contact_modes(w: dict) -> list:
    """A waypoint's contacts without their places and forces: kind, mode, drone, normal."""
    return [(c.get("type"), c.get("mode"), c.get("drone"), tuple(np.round(c.get("normal") or (), 3)))
            for c in w.get("contacts", [])]


def flies_through(waypoints: List[dict], k: int, com_body, periods: Sequence[Optional[float]]) -> bool:
    """Whether the plan flies through interior waypoint k without stopping: the motion from it has
    the contacts and modes of the motion to it (``_contact_modes``), the load swings there as
    before it (no swing, or a period within THROUGH_TOLERANCE of the last waypoint's), and every
    mover's next move differs from its last one by at most THROUGH_TOLERANCE of the larger of the
    two (a straight, even carry or slide; a corner, a turn back or a change of pace stops)."""
    w_prev, w, w_next = waypoints[k - 1], waypoints[k], waypoints[k + 1]
    if _contact_modes(w_prev) != _contact_modes(w) or any(c.get("mode") == "separate" for c in w["contacts"]):
        return False  # a contact comes or goes, or the object skims one it leaves
    p0, p1 = periods[k - 1], periods[k]
    if (p0 is None) != (p1 is None) or (p0 is not None and abs(p1 - p0) > THROUGH_TOLERANCE * max(p0, p1)):
        return False
    if p1 is None and in_the_air(w):
        return False  # held in the air with no swing to shape for (the drones' own give is unknown)
    for a, b in zip(_moves(w_prev, w, com_body), _moves(w, w_next, com_body)):
        if np.linalg.norm(b - a) > THROUGH_TOLERANCE * max(np.linalg.norm(a), np.linalg.norm(b)) + 1e-9:
            return False
    return True


def swing_periods(doc: dict) -> List[Optional[float]]:
    """Each waypoint's swing period (swing.waypoint_period; None on the ground)."""
    return [waypoint_period(doc, w) for w in doc["waypoints"]]


def runs(doc: dict, periods: Optional[Sequence[Optional[float]]] = None, planned: bool = False
         ) -> List[Tuple[int, int]]:
    """The plan's runs, (first, last) waypoint indices: each flown from rest to rest, through the
    waypoints between (``flies_through``); the last waypoint of a run is the first of the next.
    With ``planned``, the runs the document's waypoints say (``"stop"``; a waypoint without it is a
    stop, as in plans written before runs)."""
    wps = doc["waypoints"]
    if not planned:
        periods = swing_periods(doc) if periods is None else periods
    out, first = [], 0
    for k in range(1, len(wps)):
        if planned:
            stop = k == len(wps) - 1 or wps[k].get("stop", True)
        else:
            stop = k == len(wps) - 1 or not flies_through(wps, k, doc["object"]["com"], periods)
        if stop:
            out.append((first, k))
            first = k
    return out


def run_profile(doc: dict, first: int, last: int, limits: ObjectLimits, period: Optional[float]
                ) -> Tuple[float, float, float]:
    """The rest-to-rest trapezoid (T, V, A) of the run from waypoint ``first`` to ``last``, s from 0 to
    1 at an even pace in segments (s = (k - first) / (last - first) at waypoint k): every segment's
    bounds with its distances counted as if each of the run's segments were as long
    (segment_profile), ``shaped`` for the swing period of the run's first waypoint."""
    wps, m, n_d = doc["waypoints"], last - first, len(doc["drones"])
    per_segment = [segment_bounds(wps[k], wps[k + 1], doc["drones"], doc["object"]["com"], limits,
                                  float(doc["object"]["mass"])) for k in range(first, last)]
    bounds = [(d * m, v, a) for seg in per_segment for d, v, a in seg]
    free = shaped(*segment_profile(bounds), period)
    if period is None or period <= 0.0:
        return free
    # a move so short that accelerating it gently swings the load less than SWING_TOL may be faster
    reach = max(d for seg in per_segment for d, _, _ in seg[:n_d]) * m  # the drones' largest move
    if reach <= _MIN_DISTANCE:
        return free
    w = 2.0 * math.pi / period
    gentle = segment_profile(bounds + [(reach, math.inf, 0.5 * SWING_TOL * w * w)])
    return gentle if gentle[0] < free[0] else free


def run_profiles(doc: dict, limits: ObjectLimits, planned: bool = False
                 ) -> List[Tuple[int, int, Tuple[float, float, float]]]:
    """Every run of the plan document (``runs``) with its trapezoid (``run_profile``)."""
    periods = swing_periods(doc)
    return [(a, b, run_profile(doc, a, b, limits, periods[a])) for a, b in runs(doc, periods, planned)]


def profile_time(s: float, T: float, V: float, A: float) -> float:
    """The time at which the trapezoid (T, V, A) reaches s (the inverse of ``profile``)."""
    ta = V / A
    s_a = 0.5 * A * ta * ta
    if s <= s_a:
        return math.sqrt(2.0 * s / A)
    if s <= 1.0 - s_a:
        return ta + (s - s_a) / V
    return T - math.sqrt(max(0.0, 2.0 * (1.0 - s) / A))


def assign_times(doc: dict, limits: ObjectLimits = ObjectLimits()) -> dict:
    """Set ``"time"`` (s from the first waypoint) and ``"stop"`` (whether the plan comes to rest
    there: the ends of the runs) on every waypoint of the plan document, in place; return it. Each
    run (``run_profiles``: the drones' ``max_speed`` and ``max_acceleration`` of the document's
    drone entries, the object's limits, the load's swing) takes its trapezoid's duration, its
    waypoints at an even pace in segments along it."""
    wps = doc["waypoints"]
    if not wps:
        return doc
    wps[0]["time"], wps[0]["stop"] = 0.0, True
    for first, last, (T, V, A) in run_profiles(doc, limits):
        t0, m = wps[first]["time"], last - first
        for k in range(first + 1, last + 1):
            wps[k]["time"] = round(t0 + (T if k == last else profile_time((k - first) / m, T, V, A)), 9)
            wps[k]["stop"] = k == last
    return doc


def phase(doc: dict, limits: ObjectLimits, t: np.ndarray):
    """Where a timed plan document is at times t (s from its first waypoint; clipped to the plan):
    the segment index k, the phase s in [0, 1] along it, and ds/dt, d2s/dt2 ((n,) arrays each).
    The document's runs (its ``"stop"``s), each on its trapezoid of ``assign_times`` where its
    duration is that one's (``_profile_of``)."""
    wps = doc["waypoints"]
    t = np.asarray(t, float)
    times = np.array([w["time"] for w in wps], float)
    n_seg = len(wps) - 1
    k = np.zeros(len(t), int)
    s, ds, dds = (np.ones_like(t) if n_seg == 0 else np.zeros_like(t)), np.zeros_like(t), np.zeros_like(t)
    if n_seg == 0:
        return k, s, ds, dds
    spans = [(a, b, _profile_of(doc, a, b, limits, ours, times[b] - times[a]))
             for a, b, ours in run_profiles(doc, limits, planned=True)]
    for r, (a, b, (T, V, A)) in enumerate(spans):
        sel = (t >= times[a]) & ((t < times[b]) | (r == len(spans) - 1))
        if r == 0:
            sel |= t < times[0]
        if not sel.any():
            continue
        scale = T / (times[b] - times[a])
        u, du, ddu = profile((t[sel] - times[a]) * scale, T, V, A)
        m = b - a
        sigma = m * u
        kk = np.minimum(np.floor(sigma).astype(int), m - 1)
        k[sel] = a + kk
        s[sel] = sigma - kk
        ds[sel] = m * du * scale
        dds[sel] = m * ddu * scale ** 2
    return k, s, ds, dds


def _profile_of(doc: dict, a: int, b: int, limits: ObjectLimits, ours: Tuple[float, float, float], dt: float
                ) -> Tuple[float, float, float]:
    """The trapezoid a document's run from waypoint a to b is flown on: ours where its duration dt is
    ours; else, for one segment, its trapezoid unshaped where dt is that one's (a plan timed before
    the swing-free runs); else the triangle of duration dt (times from elsewhere)."""
    if abs(ours[0] - dt) <= 1e-6 * max(1.0, dt):
        return ours
    if b == a + 1:
        wps = doc["waypoints"]
        T, V, A = segment_profile(segment_bounds(wps[a], wps[b], doc["drones"], doc["object"]["com"], limits))
        if abs(T - dt) <= 1e-6 * max(1.0, dt):
            return T, V, A
    return dt, 2.0 / dt, 4.0 / (dt * dt)
