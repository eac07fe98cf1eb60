"""An independent checker of plan documents (DESIGN.md, "Plan document").

It reads only the JSON document and re-checks every waypoint with plain
geometry, sharing no code with the planner's mechanics: equilibrium of the
listed forces and the weight, friction cones and slide directions, every
environment contact on a shape of the environment, cable
lengths and directions, thrust and tilt limits, drone positions outside the
environment and the object, the drone bodies (discs of their radius: clear of the
environment, the object and each other, also along the straight flight of all
drones from one waypoint to the next; taut cables neither crossing nor passing
through the object or the environment, no cable sweeping through the
environment on the way), overlap depth (separating axes), and the motion
between consecutive waypoints (fixed contacts stay, sliding ones slide the
named way, to within max_penetration across the surface; no passing
through anything). A quasi-dynamic waypoint (version 2) is checked against
M v / h instead of equilibrium, and its next waypoint against the twist.

``check_plan(doc)`` returns a list of violations (empty: the plan is valid);
``python -m uav_manip_planner.check plan.json`` prints them.
"""
from __future__ import annotations

import json
import math
import sys
from typing import List

import numpy as np

FORCE_TOL = 1e-5
GEOM_TOL = 1e-6
SUBSTEPS = 8
CABLE_SWEEP_STEP = 0.01  # m: the cables' sweep between waypoints is sampled so finely
DEFAULT_RADIUS = 0.1  # a drone without a radius in the document (plans written before drone bodies)
CONTACT_GAP = 0.01  # m: a contact point this far off a shape may still touch it (the planner's margin is 5 mm)
GRAZE_TOL = 1e-3
"""m: how deep the object may overlap, between two waypoints, a shape neither of them has a contact on
(max_penetration is the tolerance of a planned contact, not a clearance; the planner keeps 0.2 mm)."""


def _following(a: np.ndarray) -> np.ndarray:
    """Each row's successor, the last row followed by the first (np.roll(a, -1, axis=0), cheaper)."""
    return np.concatenate((a[1:], a[:1]))


def _rot(th):
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


def _poly_world(poly, pose):
    return np.asarray(poly, float) @ _rot(pose[2]).T + np.asarray(pose[:2], float)


class _Boxes:
    """The environment shapes' bounding boxes (x0, y0, x1, y1): as an array for many shapes, as
    plain floats for few (a loop in Python then beats numpy's per-call cost)."""
    FEW = 32

    def __init__(self, env: List[np.ndarray]):
        self.array = np.array([[*e.min(axis=0), *e.max(axis=0)] for e in env], float).reshape(-1, 4)
        self.list = [tuple(float(v) for v in row) for row in self.array]

    def near(self, points, pad: float = 0.0) -> List[int]:
        """Indices (ascending) of the boxes that the bounding box of the points, grown by pad, meets:
        only those shapes can overlap or come within pad of them."""
        if len(self.list) > self.FEW:
            pts = np.asarray(points, float)
            lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
            b = self.array
            return np.flatnonzero((b[:, 0] <= hi[0]) & (b[:, 2] >= lo[0]) & (b[:, 1] <= hi[1]) &
                                  (b[:, 3] >= lo[1])).tolist()
        pts = np.asarray(points, float).tolist()
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        x0, x1, y0, y1 = min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad
        return [i for i, (a, b, c, d) in enumerate(self.list) if a <= x1 and c >= x0 and b <= y1 and d >= y0]


def penetration(a: np.ndarray, b: np.ndarray) -> float:
    """Overlap depth of two convex polygons by separating axes (0 when apart or touching): the least
    overlap of their projections on every edge normal of either, on plain floats."""
    pa, pb = np.asarray(a, float).tolist(), np.asarray(b, float).tolist()
    least = math.inf
    for poly in (pa, pb):
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]):
            ex, ey = x1 - x0, y1 - y0
            n = math.sqrt(ey * ey + ex * ex)
            nx, ny = ey / n, -ex / n
            sa = [x * nx + y * ny for x, y in pa]
            sb = [x * nx + y * ny for x, y in pb]
            least = min(least, max(sa) - min(sb), max(sb) - min(sa))
            if least <= 0:
                return 0.0
    return least


def _log(p0, p1):
    """The body twist (v_x, v_y, omega) that moves p0 to p1 in unit time ((3.6)-(3.8)), without the
    planner's code."""
    dth = (p1[2] - p0[2] + math.pi) % (2 * math.pi) - math.pi
    dp = _rot(-p0[2]) @ (np.asarray(p1[:2]) - np.asarray(p0[:2]))
    if abs(dth) < 1e-9:
        return np.array([dp[0], dp[1], dth])
    a, b = math.sin(dth) / dth, (1 - math.cos(dth)) / dth
    det = a * a + b * b  # [[a, -b], [b, a]] v = dp, solved in closed form
    return np.array([(a * dp[0] + b * dp[1]) / det, (a * dp[1] - b * dp[0]) / det, dth])


def _interp(p0, p1, t):
    """Pose on the constant-body-twist motion from p0 to p1 ((3.7)-(3.8))."""
    th0 = p0[2]
    tw = _log(p0, p1)
    v, dth = tw[:2], tw[2]
    w = dth * t
    if abs(w) < 1e-12:
        mx, my = v[0] * t, v[1] * t
    else:
        a, b = math.sin(w) / dth, (1 - math.cos(w)) / dth
        mx, my = a * v[0] - b * v[1], b * v[0] + a * v[1]
    c, s = math.cos(th0), math.sin(th0)
    return np.array([p0[0] + c * mx - s * my, p0[1] + s * mx + c * my, th0 + w])


def _check_quasi_dynamic(tag, qd, q, R, com, F, M, obj, scale, following) -> List[str]:
    """A quasi-dynamic waypoint (plan version 2): from rest, the net force F and moment M (about the
    world origin) give the object the body twist v over the time step h, (6.1) with dv/dt = v / h,
    and the next waypoint lies on q exp(tau v), 0 < tau <= h."""
    errs = []
    v, h = np.asarray(qd["velocity"], float), float(qd["time_step"])
    if not (h > 0 and np.all(np.isfinite(v))):
        return [f"{tag}: quasi_dynamic: bad velocity {v.tolist()} or time step {h}"]
    if following is None:
        return [f"{tag}: the last waypoint must be static, not quasi-dynamic"]
    c = np.asarray(obj["com"], float)
    v_com = R @ (v[:2] + v[2] * np.array([-c[1], c[0]]))  # world velocity of the centre of mass
    F_exp = obj["mass"] * v_com / h
    M_exp = obj["inertia"] * v[2] / h + com[0] * F_exp[1] - com[1] * F_exp[0]
    if np.linalg.norm(F - F_exp) > FORCE_TOL * scale or abs(M - M_exp) > FORCE_TOL * scale * 10:
        errs.append(f"{tag}: quasi-dynamic residual {F.round(6).tolist()}, {M:.4g} is not M v / h = "
                    f"{F_exp.round(6).tolist()}, {M_exp:.4g}")
    step = _log(q, np.asarray(following["object_pose"], float))
    tau = float(step @ v / (v @ v)) if v @ v > 0 else 0.0
    if not (0 < tau <= h * (1 + 1e-9)) or np.linalg.norm(step - tau * v) > 1e-6 * max(1.0, np.linalg.norm(step)):
        errs.append(f"{tag}: the next waypoint is not reached by the twist {v.round(6).tolist()} within "
                    f"{h} s (tau {tau:.4g})")
    return errs


def _ccw(poly) -> np.ndarray:
    poly = np.asarray(poly, float)
    area = np.sum(poly[:, 0] * _following(poly[:, 1]) - _following(poly[:, 0]) * poly[:, 1])
    return poly if area > 0 else poly[::-1]


class _Convex:
    """A convex polygon made counter-clockwise, with its edges, their outward unit normals and their
    squared lengths: what the distance and depth tests of the drone bodies read, worked out once
    per polygon (the environment's once per plan, the object's once per waypoint)."""

    def __init__(self, poly):
        poly = _ccw(poly)
        e = _following(poly) - poly
        outward = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1, keepdims=True)
        ee = np.einsum("ij,ij->i", e, e)
        # per edge, as plain floats for the point tests: (vertex, edge, outward normal, squared length)
        self.edges = [(float(v[0]), float(v[1]), float(d[0]), float(d[1]), float(o[0]), float(o[1]), float(q))
                      for v, d, o, q in zip(poly, e, outward, ee)]


def _disc_distance(p, cv: _Convex) -> float:
    """Signed distance from point p to a convex polygon: negative inside (the deepest face), else the
    distance to its nearest edge."""
    px, py = float(p[0]), float(p[1])
    sides = [(px - x) * ox + (py - y) * oy for x, y, _, _, ox, oy, _ in cv.edges]
    if all(side <= 0 for side in sides):
        return max(sides)
    best = math.inf
    for x, y, ex, ey, _, _, ee in cv.edges:
        t = min(1.0, max(0.0, ((px - x) * ex + (py - y) * ey) / ee))
        dx, dy = x + t * ex - px, y + t * ey - py
        best = min(best, math.sqrt(dx * dx + dy * dy))
    return best


def _segment_depth(a, b, cv: _Convex) -> float:
    """How deep the segment a-b runs into the convex polygon: the largest distance inside it of a point
    of the segment, 0 when it stays outside or only touches."""
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    dx, dy = bx - ax, by - ay
    dd = max(1e-18, dx * dx + dy * dy)
    ts = [0.0, ((bx - ax) * dx + (by - ay) * dy) / dd]
    for x, y, ex, ey, _, _, _ in cv.edges:  # the segment's crossings of the polygon's edges
        den = dx * ey - dy * ex
        if abs(den) > 1e-15:
            rx, ry = x - ax, y - ay
            t, u = (rx * ey - ry * ex) / den, (rx * dy - ry * dx) / den
            if 0 <= t <= 1 and 0 <= u <= 1:
                px, py = ax + t * dx, ay + t * dy
                ts.append(((px - ax) * dx + (py - ay) * dy) / dd)
    depth = 0.0
    ts.sort()
    for t0, t1 in zip(ts, ts[1:]):
        m = 0.5 * (t0 + t1)
        depth = max(depth, -_disc_distance((ax + m * dx, ay + m * dy), cv))
    return depth


def _segment_distance(a, b, cv: _Convex) -> float:
    """Distance between the segment a-b and a convex polygon; where they meet, minus how deep the
    segment runs into it (_segment_depth). For disjoint convex sets, the least of the ends'
    distances to the polygon and the vertices' distances to the segment."""
    ends = min(_disc_distance(a, cv), _disc_distance(b, cv))
    depth = _segment_depth(a, b, cv)
    if ends <= 0 or depth > 0:
        return -depth
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    dx, dy = bx - ax, by - ay
    dd = max(1e-18, dx * dx + dy * dy)
    best = ends
    for x, y, _, _, _, _, _ in cv.edges:
        t = min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / dd))
        best = min(best, math.hypot(ax + t * dx - x, ay + t * dy - y))
    return best


def _cross(a0, a1, b0, b1) -> bool:
    def o(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    d1, d2, d3, d4 = o(b0, b1, a0), o(b0, b1, a1), o(a0, a1, b0), o(a0, a1, b1)
    return d1 * d2 < 0 and d3 * d4 < 0


def _check_bodies(tag: str, w: dict, drones: list, env: List[_Convex], env_names: list, polys: List[_Convex],
                  boxes: _Boxes, max_pen: float) -> List[str]:
    """The drone bodies at one waypoint: discs clear of the environment (``boxes``: the shapes'
    bounding boxes), the object (``polys``: its polygons at the waypoint) and each other; taut cables
    not crossing, and no cable, taut or loose (taken straight), passing through anything (an
    environment shape: deeper than its attachment is in it, at most ``max_pen``, where the object's
    corner touches it)."""
    errs = []
    pos = np.asarray(w["drone_positions"], float)
    radius = [float(d.get("radius", DEFAULT_RADIUS)) for d in drones]
    for j, d in enumerate(drones):
        for i in boxes.near(pos[j:j + 1], radius[j]):
            if _disc_distance(pos[j], env[i]) < radius[j] - GEOM_TOL:
                errs.append(f"{tag}: {d['name']} (radius {radius[j]}) overlaps {env_names[i]}")
        if any(_disc_distance(pos[j], p) < radius[j] - GEOM_TOL for p in polys):
            errs.append(f"{tag}: {d['name']} (radius {radius[j]}) overlaps the object")
        for i in range(j):
            gap = float(np.linalg.norm(pos[i] - pos[j]))
            if gap < radius[i] + radius[j] - GEOM_TOL:
                errs.append(f"{tag}: {drones[i]['name']} and {d['name']} are {gap:.3f} m apart "
                            f"(bodies need {radius[i] + radius[j]:.3f})")
    cables = {c["drone"]: (np.asarray(c["point"], float), c["mode"] == "strained") for c in w["contacts"]
              if c["type"] == "attachment"}
    for j, (a, strained) in cables.items():
        name = drones[j]["name"]
        for i, (b, other) in cables.items():
            if i < j and strained and other and _cross(a, pos[j], b, pos[i]):
                errs.append(f"{tag}: the cables of {drones[i]['name']} and {name} cross")
        for i in boxes.near((a, pos[j])):  # a loose cable taken straight too (it cannot wrap around)
            # no deeper than its attachment is, as far as the object may be (a corner touching the shape)
            if _segment_depth(a, pos[j], env[i]) > GEOM_TOL + min(max_pen, max(0.0, -_disc_distance(a, env[i]))):
                errs.append(f"{tag}: {name}'s cable passes through {env_names[i]}")
        if any(_segment_depth(a, pos[j], p) > GEOM_TOL for p in polys):
            errs.append(f"{tag}: {name}'s cable passes through the object")
    return errs


def _shapes_within(p, env: List[_Convex], boxes: _Boxes, tol: float) -> List[int]:
    """The environment shapes whose outline is within tol of point p (inside or outside)."""
    return [i for i in boxes.near(np.asarray(p, float)[None], tol) if abs(_disc_distance(p, env[i])) <= tol]


def _check_contacts_on_shapes(tag: str, w: dict, env: List[_Convex], boxes: _Boxes, max_pen: float) -> List[str]:
    """Every environment contact of the waypoint is on an environment shape, where its normal says: the
    line through its point along its normal, within max_penetration (or CONTACT_GAP) either side,
    meets a shape (``boxes``: their bounding boxes), as it does where the object's corner or face
    touches one. A contact on no shape carries a force from nothing; one beside a shape's corner
    with the normal of its top (a corner a few millimetres short of a table, level with it) holds
    up a point with nothing under it."""
    errs = []
    tol = max(max_pen, CONTACT_GAP)
    for c in w["contacts"]:
        if c["type"] != "environment":
            continue
        p, n = np.asarray(c["point"], float), np.asarray(c["normal"], float)
        n = n / max(1e-12, float(np.hypot(n[0], n[1])))
        a, b = p + tol * n, p - tol * n
        near = boxes.near(np.array([a, b]), GEOM_TOL)
        if not any(_segment_distance(a, b, env[i]) <= GEOM_TOL for i in near):
            on = bool(_shapes_within(p, env, boxes, tol + GEOM_TOL))
            errs.append(f"{tag}: {c['mode']} contact at {np.round(p, 6).tolist()} is on no environment shape "
                        + (f"along its normal {np.round(n, 6).tolist()} (a shape is within {tol} m of it, not "
                           f"under it)" if on else f"(none within {tol} m of it)"))
    return errs


def _check_support(tag: str, w: dict, q: np.ndarray, q1: np.ndarray, obj_polys: list, env: List[_Convex],
                   boxes: _Boxes) -> List[str]:
    """Every environment contact of the waypoint that does not separate is still there inside the edge to
    the next waypoint (at its SUBSTEPS - 1 inner poses): the object's point of it is on an environment
    shape (a corner sliding on a table), or its point in the world is on the object's outline (a
    block's corner under the object's face), within CONTACT_GAP. A slide that runs off the end of
    its surface carries its force from nothing over the rest of the edge: flown, the load drops there."""
    errs = []
    held = [c for c in w["contacts"] if c["type"] == "environment" and c["mode"] != "separate"]
    if not held:
        return errs
    R = _rot(q[2])
    for c in held:
        p = np.asarray(c["point"], float)
        body = R.T @ (p - q[:2])
        for i in range(1, SUBSTEPS):
            qi = _interp(q, q1, i / SUBSTEPS)
            pw = qi[:2] + _rot(qi[2]) @ body
            if _shapes_within(pw, env, boxes, CONTACT_GAP):
                continue
            if any(abs(_disc_distance(p, _Convex(_poly_world(poly, qi)))) <= CONTACT_GAP for poly in obj_polys):
                continue
            errs.append(f"{tag}: {c['mode']} contact at {np.round(p, 6).tolist()} loses its support "
                        f"{i}/{SUBSTEPS} of the way to the next waypoint (nothing within {CONTACT_GAP} m of it)")
            break
    return errs


def _touched(a: dict, b: dict, env: List[_Convex], boxes: _Boxes) -> set:
    """The environment shapes within CONTACT_GAP of an environment contact of waypoint a or b: those the
    object may overlap by max_penetration between them."""
    out = set()
    for w in (a, b):
        for c in w["contacts"]:
            if c["type"] == "environment":
                out.update(_shapes_within(c["point"], env, boxes, CONTACT_GAP))
    return out


def _gap_words(gap: float) -> str:
    """A drone centre's least distance to a shape on its way, in words (negative: inside it)."""
    return f"its centre {-gap:.3f} m inside it" if gap < 0 else f"its centre {gap:.3f} m from it"


def _check_cable_sweep(tag: str, a: dict, b: dict, drones: list, env: List[_Convex], env_names: list,
                       boxes: _Boxes, max_pen: float) -> List[str]:
    """Each cable, taken straight from its hook to its drone, sweeps through no environment shape while
    the drone flies straight from waypoint a to b and the object moves along the constant body
    twist (_interp): sampled so that neither the hook nor the drone moves more than CABLE_SWEEP_STEP
    between two samples (no deeper than the hook itself is in a shape, as at a waypoint)."""
    errs = []
    qa, qb = np.asarray(a["object_pose"], float), np.asarray(b["object_pose"], float)
    pa, pb = np.asarray(a["drone_positions"], float), np.asarray(b["drone_positions"], float)
    twist = _log(qa, qb)
    poses = None
    for j, d in enumerate(drones):
        c = np.asarray(d["attachment"], float)
        ha, hb = qa[:2] + _rot(qa[2]) @ c, qb[:2] + _rot(qb[2]) @ c
        arc = float(np.linalg.norm(twist[:2])) + abs(twist[2]) * float(np.linalg.norm(c))  # the hook's path length
        if not boxes.near((ha, hb, pa[j], pb[j]), abs(twist[2]) * arc / 8.0):  # its arc's bow off the chord
            continue
        n = max(2, math.ceil(max(arc, float(np.linalg.norm(pb[j] - pa[j]))) / CABLE_SWEEP_STEP))
        if poses is None or len(poses) != n - 1:
            poses = [(k / n, _interp(qa, qb, k / n)) for k in range(1, n)]
        hooks = [q[:2] + _rot(q[2]) @ c for _, q in poses]
        tips = [pa[j] + t * (pb[j] - pa[j]) for t, _ in poses]
        worst = {}
        for i in boxes.near(hooks + tips + [ha, hb]):
            for h, p in zip(hooks, tips):
                depth = _segment_depth(h, p, env[i])
                if depth > GEOM_TOL + min(max_pen, max(0.0, -_disc_distance(h, env[i]))):
                    worst[i] = max(worst.get(i, 0.0), depth)
        for i, depth in worst.items():
            errs.append(f"{tag}: {d['name']}'s cable sweeps through {env_names[i]} on the way ({depth:.3f} m deep)")
    return errs


def _check_flight(tag: str, a: dict, b: dict, drones: list, env: List[_Convex], env_names: list, boxes: _Boxes,
                  body: List[_Convex], reach: float) -> List[str]:
    """The straight flight of all drones at the same pace from waypoint a to b keeps their bodies apart
    and clear of the environment (``boxes``: its shapes' bounding boxes) and of the object (``body``:
    its polygons in its own frame, all within ``reach`` of its origin) on its way from a's pose to
    b's along the constant body twist (_interp): sampled at most a quarter radius apart along the
    drone's path relative to the object, in a power of two of steps, at least SUBSTEPS (the
    planner's bodies.flight_steps), where it comes within reach of the origin."""
    errs = []
    pa, pb = np.asarray(a["drone_positions"], float), np.asarray(b["drone_positions"], float)
    radius = [float(d.get("radius", DEFAULT_RADIUS)) for d in drones]
    qa, qb = np.asarray(a["object_pose"], float), np.asarray(b["object_pose"], float)
    twist = _log(qa, qb)
    poses = {}  # the object's poses on the way, by sample count: shared by the drones
    for j, d in enumerate(drones):
        r = radius[j]
        for i in boxes.near((pa[j], pb[j]), r):
            gap = _segment_distance(pa[j], pb[j], env[i])
            if gap < r - GEOM_TOL:
                errs.append(f"{tag}: {d['name']} (radius {r}) flies through {env_names[i]} on the way "
                            f"({_gap_words(gap)})")
        ba, bb = _rot(qa[2]).T @ (pa[j] - qa[:2]), _rot(qb[2]).T @ (pb[j] - qb[:2])
        drift = float(np.linalg.norm(pb[j] - pa[j]) + np.linalg.norm(twist[:2]))  # bounds |b(t)|'s change rate
        if 0.5 * (np.linalg.norm(ba) + np.linalg.norm(bb) - drift) > reach + r:
            continue  # never within reach of the object's origin
        n = max(SUBSTEPS, math.ceil((drift + abs(twist[2]) * (np.linalg.norm(ba) + drift)) / (0.25 * r)))
        n = 1 << max(0, n - 1).bit_length()  # a power of two: counts shared between drones
        if n not in poses:
            poses[n] = [(k / n, _interp(qa, qb, k / n)) for k in range(1, n)]
        gap = math.inf
        for t, q in poses[n]:
            p = _rot(q[2]).T @ (pa[j] + t * (pb[j] - pa[j]) - q[:2])
            gap = min(gap, min(_disc_distance(p, cv) for cv in body))
        if gap < r - GEOM_TOL:
            errs.append(f"{tag}: {d['name']} (radius {r}) flies through the object on the way ({_gap_words(gap)})")
    for j in range(len(drones)):
        for i in range(j):
            r0, r1 = pa[i] - pa[j], pb[i] - pb[j]
            dr = r1 - r0
            t = 0.0 if dr @ dr < 1e-18 else float(np.clip(-(r0 @ dr) / (dr @ dr), 0.0, 1.0))
            gap = float(np.linalg.norm(r0 + t * dr))
            if gap < radius[i] + radius[j] - GEOM_TOL:
                errs.append(f"{tag}: {drones[i]['name']} and {drones[j]['name']} come {gap:.3f} m close in "
                            f"flight (bodies need {radius[i] + radius[j]:.3f})")
    return errs


SPEED_TOL = 1e-6


def rest_to_rest_time(d: float, v: float, a: float) -> float:
    """The least time to move a distance d from rest to rest at speed <= v and acceleration <= a."""
    if d <= v * v / a:
        return 2.0 * math.sqrt(d / a)
    return d / v + v / a


#: At a waypoint the plan flies through (``"stop": false``), every mover's next move differs from its
#: last one by at most this fraction of the larger of the two (timing.THROUGH_TOLERANCE).
THROUGH_TOL = 0.25


def _movers(doc: dict, k: int) -> List[tuple]:
    """(name, unit, move vector, speed, acceleration) of every mover with limits on segment k->k+1:
    each drone straight between its positions, the object's centre of mass and its turn."""
    wps = doc["waypoints"]
    lim = doc.get("request", {}).get("timing") or {}
    com_body = np.asarray(doc["object"]["com"], float)
    out = []
    p0, p1 = np.asarray(wps[k]["drone_positions"], float), np.asarray(wps[k + 1]["drone_positions"], float)
    for j, d in enumerate(doc["drones"]):
        if "max_speed" in d and "max_acceleration" in d:
            out.append((d["name"], "m", p1[j] - p0[j], d["max_speed"], d["max_acceleration"]))
    q0, q1 = np.asarray(wps[k]["object_pose"], float), np.asarray(wps[k + 1]["object_pose"], float)
    if "max_speed" in lim and "max_acceleration" in lim:
        c0, c1 = q0[:2] + _rot(q0[2]) @ com_body, q1[:2] + _rot(q1[2]) @ com_body
        out.append(("the object", "m", c1 - c0, lim["max_speed"], lim["max_acceleration"]))
    if "max_turn_rate" in lim and "max_angular_acceleration" in lim:
        turn = (q1[2] - q0[2] + math.pi) % (2 * math.pi) - math.pi
        out.append(("the object's turn", "rad", np.array([turn]), lim["max_turn_rate"],
                    lim["max_angular_acceleration"]))
    return out


def _modes(w: dict) -> list:
    return [(c.get("type"), c.get("mode"), c.get("drone")) for c in w.get("contacts", [])]


def check_timing(doc: dict) -> List[str]:
    """The waypoints' ``time`` and ``stop``: time 0 at the first waypoint and strictly increasing; the
    plan at rest at the first and the last waypoint and wherever ``stop`` is true or missing (plans
    written before runs stop everywhere). Between two stops (a run), every mover (each drone
    straight between its positions within its ``max_speed`` and ``max_acceleration``, the object's
    centre of mass and its turn within ``request.timing``: ``max_speed``, ``max_acceleration``,
    ``max_turn_rate``, ``max_angular_acceleration``) covers its run's path in at least the time it
    needs from rest to rest, and no segment faster on average than its speed limit; at a waypoint
    flown through, the contacts and modes are those of the waypoint before, and every mover's next
    move is within THROUGH_TOL of its last one. A plan without times has nothing to check; a plan
    with times on some waypoints only is a violation."""
    wps = doc["waypoints"]
    have = [("time" in w) for w in wps]
    if not any(have):
        return []
    if not all(have):
        return [f"waypoint {have.index(False)}: no time (other waypoints have one)"]
    errs = []
    times = [w["time"] for w in wps]
    if not all(isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t) for t in times):
        return [f"waypoint times {times[:5]}...: must be finite numbers"]
    if abs(times[0]) > 1e-9:
        errs.append(f"waypoint 0: time {times[0]} is not 0")
    for k in (0, len(wps) - 1):
        if wps[k].get("stop", True) is not True:
            errs.append(f"waypoint {k}: stop {wps[k].get('stop')!r}: the plan starts and ends at rest")
    for k in range(len(wps) - 1):
        if not times[k + 1] - times[k] > 0:
            errs.append(f"waypoint {k}->{k + 1}: time does not increase ({times[k]} to {times[k + 1]})")
    if errs:
        return errs
    first = 0
    for k in range(1, len(wps)):
        if k < len(wps) - 1 and wps[k].get("stop", True) is False:
            continue
        errs += _run_timing(doc, first, k)
        first = k
    return errs


def _run_timing(doc: dict, first: int, last: int) -> List[str]:
    """check_timing's rules for the run from waypoint ``first`` to ``last`` (at rest at both)."""
    wps = doc["waypoints"]
    errs = []
    moves = [_movers(doc, k) for k in range(first, last)]
    for k in range(first + 1, last):  # flown through
        if _modes(wps[k]) != _modes(wps[k - 1]):
            errs.append(f"waypoint {k}: flown through (stop false) where its contacts change")
        for (name, _, a, _, _), (_, _, b, _, _) in zip(moves[k - 1 - first], moves[k - first]):
            if np.linalg.norm(b - a) > THROUGH_TOL * max(np.linalg.norm(a), np.linalg.norm(b)) + 1e-9:
                errs.append(f"waypoint {k}: flown through (stop false) where {name} turns or changes pace "
                            f"(its moves {np.round(a, 4).tolist()} and {np.round(b, 4).tolist()})")
    dt_run = wps[last]["time"] - wps[first]["time"]
    tag = f"waypoint {first}->{last}"
    for i, (name, unit, _, v, a) in enumerate(moves[0]):
        dists = [float(np.linalg.norm(m[i][2])) for m in moves]
        for k, d in zip(range(first, last), dists):
            dt = wps[k + 1]["time"] - wps[k]["time"]
            if d > v * dt * (1 + SPEED_TOL) + 1e-12:
                errs.append(f"waypoint {k}->{k + 1}: {name} moves {d:.4g} {unit} in {dt:.4g} s, faster than its "
                            f"speed limit {v} allows")
        need = rest_to_rest_time(sum(dists), v, a)
        if need > dt_run * (1 + SPEED_TOL) + 1e-12:
            errs.append(f"{tag}: {name} moves {sum(dists):.4g} {unit} in {dt_run:.4g} s, faster than its limits "
                        f"allow (speed {v}, acceleration {a}: at least {need:.4g} s from rest to rest)")
    return errs


def check_plan(doc: dict) -> List[str]:
    """Every violation of the plan contract in doc, as readable strings (check_timing's included)."""
    errs: List[str] = []
    if doc.get("format") != "uav_manip_planner/plan":
        return [f"format: {doc.get('format')!r}: not a plan document"]
    wps = doc["waypoints"]
    if doc["success"] and not wps:
        errs.append("success but no waypoints")
    if not wps:
        return errs
    g = doc["gravity"]
    obj = doc["object"]
    drones = doc["drones"]
    bodiless = [f"drones[{j}] ({d['name']}): radius {d['radius']!r}: a drone's body is a disc of positive radius"
                for j, d in enumerate(drones) if "radius" in d
                and not (isinstance(d["radius"], (int, float)) and not isinstance(d["radius"], bool)
                         and d["radius"] > 0)]
    if bodiless:
        return errs + bodiless  # the spacing and flight checks divide by it
    env = [np.asarray(e["vertices"], float) for e in doc["environment"]]
    boxes = _Boxes(env)
    convex_env = [_Convex(e) for e in env]
    body_polys = [_Convex(p) for p in obj["polygons"]]
    reach = max(float(np.linalg.norm(np.asarray(p, float), axis=1).max()) for p in obj["polygons"])
    env_names = [e["name"] for e in doc["environment"]]
    max_pen = doc["max_penetration"]
    req = doc["request"]
    if np.linalg.norm(np.asarray(wps[0]["object_pose"]) - np.asarray(req["start"])) > 1e-6:
        errs.append("first waypoint is not the start")
    if doc["success"]:
        last, goal = wps[-1]["object_pose"], req["goal"]
        dth = abs((last[2] - goal[2] + math.pi) % (2 * math.pi) - math.pi)
        d = math.hypot(last[0] - goal[0], last[1] - goal[1]) + req.get("w_r", 1.0) * min(dth, 2 * math.pi - dth)
        if d >= req["goal_radius"] + 1e-9:
            errs.append(f"last waypoint {d:.4f} from the goal, radius {req['goal_radius']}")
    for k, w in enumerate(wps):
        tag = f"waypoint {k}"
        q = np.asarray(w["object_pose"], float)
        R = _rot(q[2])
        com = q[:2] + R @ np.asarray(obj["com"])
        weight = np.array([0.0, -obj["mass"] * g])
        F = weight.copy()
        M = com[0] * weight[1] - com[1] * weight[0]
        for c in w["contacts"]:
            f = np.asarray(c["force"], float)
            p = np.asarray(c["point"], float)
            F += f
            M += p[0] * f[1] - p[1] * f[0]
        scale = max(1.0, obj["mass"] * g)
        qd = w.get("quasi_dynamic")
        if qd is not None:  # version 2: the residual is the rate of momentum the step starts with
            errs += _check_quasi_dynamic(tag, qd, q, R, com, F, M, obj, scale,
                                         wps[k + 1] if k + 1 < len(wps) else None)
        elif np.linalg.norm(F) > FORCE_TOL * scale or abs(M) > FORCE_TOL * scale * 10:
            errs.append(f"{tag}: not in equilibrium: force residual {F.round(8).tolist()}, moment {M:.2e}")
        polys = [_poly_world(p, q) for p in obj["polygons"]]
        for poly in polys:
            for e_i in boxes.near(poly):
                d = penetration(poly, env[e_i])
                if d > max_pen + 1e-9:
                    errs.append(f"{tag}: object overlaps {env_names[e_i]} by {d:.4f} m")
        for c in w["contacts"]:
            f = np.asarray(c["force"], float)
            mode = c["mode"]
            if c["type"] == "environment":
                n = np.asarray(c["normal"], float)
                t = np.array([n[1], -n[0]])
                fn, ft = f @ n, f @ t
                mu = c["mu"]
                if mode == "separate":
                    if np.linalg.norm(f) > FORCE_TOL:
                        errs.append(f"{tag}: separate contact carries {f.tolist()}")
                    continue
                if fn <= 0:
                    errs.append(f"{tag}: {mode} contact pulls (normal force {fn:.3g})")
                if mode == "fixed" and abs(ft) > mu * fn + FORCE_TOL:
                    errs.append(f"{tag}: fixed contact outside its friction cone ({abs(ft):.4g} > {mu * fn:.4g})")
                if mode == "right-slide" and abs(ft + mu * fn) > FORCE_TOL:
                    errs.append(f"{tag}: right-slide force not on the cone edge opposing the slide")
                if mode == "left-slide" and abs(ft - mu * fn) > FORCE_TOL:
                    errs.append(f"{tag}: left-slide force not on the cone edge opposing the slide")
            else:
                j = c["drone"]
                dr = drones[j]
                att = q[:2] + R @ np.asarray(dr["attachment"], float)
                if np.linalg.norm(att - np.asarray(c["point"])) > GEOM_TOL:
                    errs.append(f"{tag}: {dr['name']} attachment point does not follow the object")
                dpos = np.asarray(w["drone_positions"][j], float)
                L = np.linalg.norm(dpos - att)
                if mode == "strained":
                    if abs(L - dr["cable_length"]) > GEOM_TOL:
                        errs.append(f"{tag}: {dr['name']} strained cable {L:.6f} m long, not {dr['cable_length']}")
                    fnorm = np.linalg.norm(f)
                    if fnorm <= 0 or np.linalg.norm(f / fnorm - (dpos - att) / L) > 1e-6:
                        errs.append(f"{tag}: {dr['name']} cable force does not point from attachment to drone")
                else:
                    if np.linalg.norm(f) > FORCE_TOL:
                        errs.append(f"{tag}: {dr['name']} loose cable carries {f.tolist()}")
                    if L > dr["cable_length"] + GEOM_TOL:
                        errs.append(f"{tag}: {dr['name']} loose cable stretched to {L:.4f} m")
                T = np.asarray(w["thrusts"][j], float)
                expected = f + np.array([0.0, dr["mass"] * g])
                if np.linalg.norm(T - expected) > FORCE_TOL:
                    errs.append(f"{tag}: {dr['name']} thrust {T.tolist()} is not cable force plus weight")
                tn = np.linalg.norm(T)
                if tn > dr["max_thrust"] + 1e-9:
                    errs.append(f"{tag}: {dr['name']} thrust {tn:.3f} N above {dr['max_thrust']}")
                if tn > 0 and math.acos(max(-1, min(1, T[1] / tn))) > dr["max_tilt"] + 1e-9:
                    errs.append(f"{tag}: {dr['name']} tilt above {dr['max_tilt']} rad")
        errs += _check_bodies(tag, w, drones, convex_env, env_names, [_Convex(p) for p in polys], boxes, max_pen)
        errs += _check_contacts_on_shapes(tag, w, convex_env, boxes, max_pen)
        if k + 1 < len(wps):
            errs += _check_flight(f"{tag}->{k + 1}", w, wps[k + 1], drones, convex_env, env_names, boxes,
                                  body_polys, reach)
            errs += _check_cable_sweep(f"{tag}->{k + 1}", w, wps[k + 1], drones, convex_env, env_names, boxes,
                                       max_pen)
            q1 = np.asarray(wps[k + 1]["object_pose"], float)
            R1 = _rot(q1[2])
            for c in w["contacts"]:
                if c["type"] != "environment":
                    continue
                body = R.T @ (np.asarray(c["point"]) - q[:2])
                d = (q1[:2] + R1 @ body) - np.asarray(c["point"])
                n = np.asarray(c["normal"], float)
                t = np.array([n[1], -n[0]])
                mode = c["mode"]
                if mode == "fixed" and np.linalg.norm(d) > 1e-5:
                    errs.append(f"{tag}: fixed contact moves by {np.linalg.norm(d):.2e} m")
                if mode in ("right-slide", "left-slide"):
                    sign = 1.0 if mode == "right-slide" else -1.0
                    if abs(d @ n) > max_pen or sign * (d @ t) <= 0:
                        errs.append(f"{tag}: {mode} contact moves {d.round(6).tolist()}, not along its slide")
                if mode == "separate" and d @ n < -max_pen:
                    errs.append(f"{tag}: separating contact moves into the surface")
            errs += _check_support(tag, w, q, q1, obj["polygons"], convex_env, boxes)
            touched = _touched(w, wps[k + 1], convex_env, boxes)
            for i in range(1, SUBSTEPS):
                qi = _interp(q, q1, i / SUBSTEPS)
                for poly in obj["polygons"]:
                    pw = _poly_world(poly, qi)
                    for e_i in boxes.near(pw):
                        d = penetration(pw, env[e_i])
                        if d > max_pen + 1e-9:
                            errs.append(f"{tag}->{k + 1}: object passes through {env_names[e_i]} "
                                        f"({d:.4f} m)")
                        elif d > GRAZE_TOL and e_i not in touched:
                            errs.append(f"{tag}->{k + 1}: object cuts into {env_names[e_i]} ({d:.4f} m, "
                                        f"{i}/{SUBSTEPS} of the way), which neither waypoint has a contact on")
    errs += check_timing(doc)
    return errs


def main(argv=None) -> int:
    """``python -m uav_manip_planner.check PLAN.json ...``: each plan valid or its violations, every file
    checked in turn. A file that cannot be read as a plan document (unreadable, not JSON, or a field
    missing, malformed or beyond the planner's limits: ``plan_document.document_problem``, which the flight
    check asks too) gets one line on stderr, the file, the field, the value and why. Exit 0 when every
    plan is valid; 1 when one has violations (whatever the other files); else 3 when the checker failed
    on one (an internal error, one line; ``UAV_MANIP_TRACEBACK=1`` raises it); else 2 when a file could
    not be checked as a plan. Output piped to a reader that stops (``| head``) ends it quietly
    (command_line.run)."""
    from .command_line import run
    return run("python -m uav_manip_planner.check", _main, argv)


def _main(argv=None) -> int:
    import argparse
    import os
    from .command_line import internal_error
    from .plan_document import document_problem
    parser = argparse.ArgumentParser(prog="python -m uav_manip_planner.check",
                                     description="Re-check plan documents (plan.json) against the plan "
                                                 "contract, with this module's own geometry.")
    parser.add_argument("plans", nargs="+", metavar="PLAN.json", help="plan documents to check")
    args = parser.parse_args(argv)
    bad = unreadable = crashed = 0
    for path in args.plans:
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
        except OSError as e:
            print(f"{path}: cannot read: {e.strerror}", file=sys.stderr)
            unreadable += 1
            continue
        except ValueError as e:  # json.JSONDecodeError and UnicodeDecodeError are ones
            print(f"{path}: {' '.join(str(e).split())}", file=sys.stderr)
            unreadable += 1
            continue
        problem = document_problem(doc, to_fly=False)
        if problem:
            print(f"{path}: {problem}", file=sys.stderr)
            unreadable += 1
            continue
        try:
            errs = check_plan(doc)
        except Exception as e:  # noqa: BLE001 - a bug of the checker: one line, the others still checked
            if os.environ.get("UAV_MANIP_TRACEBACK"):
                raise
            print(f"{path}: {internal_error(e)}", file=sys.stderr)
            crashed += 1
            continue
        n = len(doc["waypoints"])
        failed = "" if doc["success"] else \
            f" (a failed plan{f' with {n} waypoints' if n else ', no waypoints to fly'}: {doc.get('reason')})"
        print(f"{path}: {'valid' + failed if not errs else f'{len(errs)} violations'}")
        for e in errs:
            print(f"  {e}")
        bad += bool(errs)
    return 1 if bad else 3 if crashed else 2 if unreadable else 0


if __name__ == "__main__":
    sys.exit(main())
