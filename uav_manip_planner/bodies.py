"""Drone bodies and cables as geometry: where the drones of (3.16) may be.

The report's drones are points (section 3.1). Here each drone is a disc of its
model's ``radius`` (DESIGN.md, "Plan document"), and a taut cable is the
segment from its attachment point to its drone. A placement of the drones is
valid when

- each drone's disc is clear of every environment shape and of the object
  (a disc is clear of a polygon when its centre is outside the polygon
  grown by the radius along every face normal: the faces pushed out, their
  corners mitred, a little more than the disc's true reach at a corner),
- any two drones are at least the sum of their radii apart,
- no two taut cables cross, and no cable passes through the object or an
  environment shape (touching a corner is allowed; a loose cable is taken
  straight, as it cannot be shown to wrap around a shape within its length);

and a straight flight of all drones at the same pace from one placement to
the next keeps every two drones that far apart and every disc clear of the
environment and of the object, which moves meanwhile along the constant
body twist from its pose at one placement to the next (3.7), and every
cable (taken straight) sweeping no shape meanwhile
(:meth:`Bodies.flight_problem`).

Queries against the environment go through the shapes' bounding boxes first
(:class:`ShapeIndex`), so a world of many shapes costs the few shapes near the
query.
"""
from __future__ import annotations

import collections
import math
import threading
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import se2
from .scenario import HalfPlanes, Scenario

#: A cable that runs inside a shape by less than this (m, perpendicular to the shape's faces) only touches it.
CABLE_CLEARANCE = 1e-6
#: m: a cable's sweep between two waypoints is tested at poses this far apart (Bodies.cable_sweep_clear);
#: check.CABLE_SWEEP_STEP is the same, so that the planner tests every pose the checker does.
CABLE_SWEEP_STEP = 0.01
#: The least number of steps, a power of two, a flight past the object is sampled in (check.SUBSTEPS).
FLIGHT_STEPS = 8
#: Distances are compared with this slack (m): round-off of the placement (3.16).
SPACING_TOL = 1e-9
_FEW = 8  # up to this many shapes a loop over their boxes beats the grid
GRID_CELL = 0.5  # m, the cell of ShapeIndex's grid
GRID_CELLS = 200
RANGES_KEPT = 4096  # ShapeIndex: cell ranges whose shape lists are kept


class ShapeIndex:
    """Convex polygons (as :class:`HalfPlanes`) with their bounding boxes, for box queries, through a
    uniform grid of ``cell`` metres: a query looks at the shapes of the cells it covers only."""

    def __init__(self, polygons: Sequence[np.ndarray], cell: float = GRID_CELL):
        self.planes = [HalfPlanes(p) for p in polygons]
        self.lo = np.array([h.lo for h in self.planes]).reshape(-1, 2)
        self.hi = np.array([h.hi for h in self.planes]).reshape(-1, 2)
        span = float((self.hi.max(axis=0) - self.lo.min(axis=0)).max()) if self.planes else 0.0
        self.cell = max(float(cell), span / GRID_CELLS)  # a huge world: at most GRID_CELLS cells a side
        self._boxes = [(i, h.lo[0], h.lo[1], h.hi[0], h.hi[1]) for i, h in enumerate(self.planes)]
        self._grid: dict = {}
        self._ranges: dict = {}  # (ix0, iy0, ix1, iy1) -> the shapes listed in those cells
        for i, h in enumerate(self.planes):
            for key in self._cells(h.lo[0], h.lo[1], h.hi[0], h.hi[1]):
                self._grid.setdefault(key, []).append(i)

    def _cells(self, x0: float, y0: float, x1: float, y1: float):
        c = self.cell
        for ix in range(math.floor(x0 / c), math.floor(x1 / c) + 1):
            for iy in range(math.floor(y0 / c), math.floor(y1 / c) + 1):
                yield ix, iy

    def near_indices(self, x0: float, y0: float, x1: float, y1: float) -> List[int]:
        """The indices (ascending) of the polygons whose bounding box meets the box [x0, x1] x [y0, y1]."""
        if len(self.planes) <= _FEW:
            return [i for i, a, b, c, d in self._boxes if a <= x1 and c >= x0 and b <= y1 and d >= y0]
        boxes = self._boxes
        return [i for i in self._candidates(x0, y0, x1, y1)
                if boxes[i][1] <= x1 and boxes[i][3] >= x0 and boxes[i][2] <= y1 and boxes[i][4] >= y0]

    def _candidates(self, x0: float, y0: float, x1: float, y1: float):
        """The polygons (ascending) listed in the grid cells the box covers: a superset of those whose
        box meets it. For a box over several cells, the list is kept per range of cells (at
        most RANGES_KEPT ranges, then started again)."""
        grid, c = self._grid, self.cell
        ix, iy = math.floor(x0 / c), math.floor(y0 / c)
        jx, jy = math.floor(x1 / c), math.floor(y1 / c)
        if ix == jx and iy == jy:
            return grid.get((ix, iy), ())
        key = (ix, iy, jx, jy)
        found = self._ranges.get(key)
        if found is None:
            if len(self._ranges) >= RANGES_KEPT:
                self._ranges.clear()
            found = self._ranges[key] = sorted({i for cell in self._cells(x0, y0, x1, y1)
                                                for i in grid.get(cell, ())})
        return found

    def near(self, x0: float, y0: float, x1: float, y1: float) -> List[HalfPlanes]:
        """The polygons whose bounding box meets the box [x0, x1] x [y0, y1]."""
        return [self.planes[i] for i in self.near_indices(x0, y0, x1, y1)]

    def contains(self, x: float, y: float, tol: float = 0.0) -> bool:
        """Some polygon contains (x, y) or is within tol of it."""
        planes = self.planes
        found = range(len(planes)) if len(planes) <= _FEW else self._candidates(x - tol, y - tol, x + tol, y + tol)
        for i in found:  # HalfPlanes.contains, its box test written out (the hot path's loop)
            h = planes[i]
            lo, hi = h.lo, h.hi
            if lo[0] - tol <= x <= hi[0] + tol and lo[1] - tol <= y <= hi[1] + tol and \
                    all(a * x + b * y >= c - tol for a, b, c in h.planes):
                return True
        return False

    def within(self, x: float, y: float, tol: float) -> bool:
        """Some polygon is within the (Euclidean) distance tol of (x, y), or contains it."""
        planes = self.planes
        found = range(len(planes)) if len(planes) <= _FEW else self._candidates(x - tol, y - tol, x + tol, y + tol)
        return any(planes[i].contains(x, y, tol) and planes[i].distance(x, y) <= tol for i in found)


def segment_inside(h: HalfPlanes, a, b, clearance: float = CABLE_CLEARANCE) -> bool:
    """Whether the segment a-b runs through the polygon shrunk by ``clearance`` (Cyrus-Beck clipping
    against its inward half-planes): more than touching it."""
    ax, ay = float(a[0]), float(a[1])
    dx, dy = float(b[0]) - ax, float(b[1]) - ay
    t0, t1 = 0.0, 1.0
    for pa, pb, pc in h.planes:
        start = pa * ax + pb * ay - pc - clearance  # >= 0 inside
        rate = pa * dx + pb * dy
        if abs(rate) < 1e-15:
            if start < 0:
                return False
            continue
        t = -start / rate
        if rate > 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
        if t0 >= t1:
            return False
    return True


def segments_cross(a0, a1, b0, b1, tol: float = 1e-12) -> bool:
    """Whether the segments a0-a1 and b0-b1 intersect (touching counts)."""
    def orient(p, q, r) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def within(p, q, r) -> bool:  # r on the line p-q lies within the segment's box
        return min(p[0], q[0]) - tol <= r[0] <= max(p[0], q[0]) + tol and \
            min(p[1], q[1]) - tol <= r[1] <= max(p[1], q[1]) + tol

    d1, d2 = orient(b0, b1, a0), orient(b0, b1, a1)
    d3, d4 = orient(a0, a1, b0), orient(a0, a1, b1)
    if ((d1 > tol and d2 < -tol) or (d1 < -tol and d2 > tol)) and \
            ((d3 > tol and d4 < -tol) or (d3 < -tol and d4 > tol)):
        return True
    return any(abs(d) <= tol and within(p, q, r) for d, p, q, r in
               ((d1, b0, b1, a0), (d2, b0, b1, a1), (d3, a0, a1, b0), (d4, a0, a1, b1)))


def _first_pair(bad: np.ndarray, dist: np.ndarray) -> Optional[Tuple[int, int, float]]:
    """The first (i, j) with i < j where the (n, n) mask ``bad`` holds, with dist[i, j]; or None."""
    hit = np.argwhere(np.triu(bad, 1))
    if len(hit) == 0:
        return None
    i, j = (int(k) for k in hit[0])
    return i, j, float(dist[i, j])


def closest_pair(positions: np.ndarray, radii: np.ndarray) -> Optional[Tuple[int, int, float]]:
    """The first pair (i, j, distance) of drones closer than r_i + r_j, or None."""
    n = len(positions)
    if n > _FEW:  # all pairs at once
        p = np.asarray(positions, float)
        dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        return _first_pair(dist < radii[:, None] + radii[None, :] - SPACING_TOL, dist)
    for i in range(n - 1):
        for j in range(i + 1, n):
            d = math.hypot(positions[i][0] - positions[j][0], positions[i][1] - positions[j][1])
            if d < radii[i] + radii[j] - SPACING_TOL:
                return i, j, d
    return None


def closest_in_flight(a: np.ndarray, b: np.ndarray, radii: np.ndarray) -> Optional[Tuple[int, int, float]]:
    """The first pair (i, j, least distance) of drones that come closer than r_i + r_j while all fly
    straight from positions a to positions b at the same pace (drone k at a_k + t (b_k - a_k),
    0 <= t <= 1), or None."""
    n = len(a)
    if n > _FEW:  # all pairs at once
        a, b = np.asarray(a, float), np.asarray(b, float)
        r0 = a[:, None, :] - a[None, :, :]
        dr = (b[:, None, :] - b[None, :, :]) - r0
        dd = np.einsum("ijk,ijk->ij", dr, dr)
        t = np.clip(-np.einsum("ijk,ijk->ij", r0, dr) / np.where(dd < 1e-18, 1.0, dd), 0.0, 1.0)
        t[dd < 1e-18] = 0.0
        dist = np.linalg.norm(r0 + t[:, :, None] * dr, axis=2)
        return _first_pair(dist < radii[:, None] + radii[None, :] - SPACING_TOL, dist)
    for i in range(n - 1):
        for j in range(i + 1, n):
            r0x, r0y = a[i][0] - a[j][0], a[i][1] - a[j][1]
            dx, dy = (b[i][0] - b[j][0]) - r0x, (b[i][1] - b[j][1]) - r0y
            dd = dx * dx + dy * dy
            t = 0.0 if dd < 1e-18 else min(1.0, max(0.0, -(r0x * dx + r0y * dy) / dd))
            d = math.hypot(r0x + t * dx, r0y + t * dy)
            if d < radii[i] + radii[j] - SPACING_TOL:
                return i, j, d
    return None


def _crossing_candidates(cables: List[int], attachments: np.ndarray, positions: np.ndarray):
    """The pairs (i, j) of taut cables whose segments may cross: the pairs whose bounding boxes meet
    (the rest cannot cross)."""
    if len(cables) <= _FEW:  # the boxes in plain Python
        box = {i: (min(attachments[i][0], positions[i][0]), min(attachments[i][1], positions[i][1]),
                   max(attachments[i][0], positions[i][0]), max(attachments[i][1], positions[i][1]))
               for i in cables}
        return [(i, j) for k, i in enumerate(cables) for j in cables[k + 1:]
                if box[i][0] <= box[j][2] and box[j][0] <= box[i][2] and
                box[i][1] <= box[j][3] and box[j][1] <= box[i][3]]
    c = np.asarray(cables)
    lo = np.minimum(attachments[c], positions[c])
    hi = np.maximum(attachments[c], positions[c])
    meet = (lo[:, None, 0] <= hi[None, :, 0]) & (lo[None, :, 0] <= hi[:, None, 0]) & \
        (lo[:, None, 1] <= hi[None, :, 1]) & (lo[None, :, 1] <= hi[:, None, 1])
    return [(int(c[a]), int(c[b])) for a, b in np.argwhere(np.triu(meet, 1))]


_INDEXES: "collections.OrderedDict[bytes, ShapeIndex]" = collections.OrderedDict()
_INDEXES_MAX = 16
_INDEXES_LOCK = threading.Lock()


def flight_steps(length: float, radius: float) -> int:
    """Into how many equal steps a drone's flight past the object, a curve of at most this length in
    the object's frame, is cut: steps at most a quarter radius long, at least FLIGHT_STEPS, a power
    of two; the checker's count (check._check_flight), so that the planner tests its poses."""
    n = max(FLIGHT_STEPS, math.ceil(length / (0.25 * radius)))
    return 1 << (n - 1).bit_length()


def shape_index(polygons: Sequence[np.ndarray]) -> ShapeIndex:
    """The ShapeIndex of the polygons, one per set of polygons: once built, an index only reads its
    shapes (its memory of cell ranges is a dict, each of whose reads and writes is atomic), so
    the detector and the drone bodies of a world, and every plan in it, share one (a world of
    hundreds of shapes is indexed once, not twice per plan). Built from copies of the vertices;
    bounded, oldest out."""
    arrays = [np.array(p, float) for p in polygons]
    key = b"|".join(str(a.shape).encode() + a.tobytes() for a in arrays)
    with _INDEXES_LOCK:
        index = _INDEXES.get(key)
        if index is not None:
            _INDEXES.move_to_end(key)
            return index
    index = ShapeIndex(arrays)
    with _INDEXES_LOCK:
        _INDEXES[key] = index
        while len(_INDEXES) > _INDEXES_MAX:
            _INDEXES.popitem(last=False)
    return index


class Bodies:
    """The drones' discs and cables of one scenario against its environment and object."""

    def __init__(self, scenario: Scenario):
        self.names = [d.name for d in scenario.drones]
        self.radii = np.array([d.radius for d in scenario.drones], float)
        self.hooks = [(float(d.attachment[0]), float(d.attachment[1])) for d in scenario.drones]  # body frame
        self.env = shape_index([s.vertices for s in scenario.environment])
        self.env_names = [s.name for s in scenario.environment]
        self.obj = shape_index(scenario.obj.polygons)  # body frame
        self.obj_reach = max(float(np.hypot(p[:, 0], p[:, 1]).max()) for p in scenario.obj.polygons)
        self.max_penetration = scenario.max_penetration

    def drone_clear(self, j: int, p, q) -> bool:
        """Drone j's disc at world point p is clear of the environment and of the object at pose q."""
        x, y = float(p[0]), float(p[1])
        r = float(self.radii[j])
        if self.env.contains(x, y, r):
            return False
        c, s = math.cos(q[2]), math.sin(q[2])
        dx, dy = x - q[0], y - q[1]
        return not self.obj.contains(c * dx + s * dy, -s * dx + c * dy, r)

    def what_is_hit(self, j: int, p, q) -> str:
        """What drone j's disc at world point p reaches into (it is not :meth:`drone_clear`), in words:
        "environment shape 'NAME'" or "the object"."""
        x, y, r = float(p[0]), float(p[1]), float(self.radii[j])
        for i in self.env.near_indices(x - r, y - r, x + r, y + r):
            if self.env.planes[i].contains(x, y, r):
                return f"environment shape {self.env_names[i]!r}"
        return "the object"

    def cable_in_environment(self, a, p) -> bool:
        """A cable from attachment a to drone p (world), straight, runs through an environment shape:
        deeper into it than the attachment itself is (an attachment at a corner of the object that
        touches a shape is inside it by up to max_penetration, as the object is; a cable leaving
        the shape from there is clear of it)."""
        box = (min(a[0], p[0]), min(a[1], p[1]), max(a[0], p[0]), max(a[1], p[1]))
        for h in self.env.near(*box):  # the plain test first: the hook's depth only for a cable it flags
            if segment_inside(h, a, p) and segment_inside(
                    h, a, p, CABLE_CLEARANCE + min(self.max_penetration, h.depth(float(a[0]), float(a[1])))):
                return True
        return False

    def cable_in_object(self, q, a, p) -> bool:
        """A cable from attachment a to drone p (world), straight, runs through the object at pose q."""
        c, s = math.cos(q[2]), math.sin(q[2])
        ab = ((a[0] - q[0]) * c + (a[1] - q[1]) * s, -(a[0] - q[0]) * s + (a[1] - q[1]) * c)
        pb = ((p[0] - q[0]) * c + (p[1] - q[1]) * s, -(p[0] - q[0]) * s + (p[1] - q[1]) * c)
        return any(segment_inside(h, ab, pb) for h in self.obj.planes)

    def placement_problem(self, q, attachments: np.ndarray, positions: np.ndarray,
                          taut: Sequence[bool]) -> Optional[str]:
        """Why the drones at ``positions`` (world) with cables from ``attachments`` (world) at object pose
        q are not a valid placement (two discs overlap, taut cables cross, a cable, taut or loose,
        passes through the object or an environment shape), or None. Each disc's clearance is
        :meth:`drone_clear`'s. A loose cable is taken straight too: one that had to wrap around a
        shape to reach its drone would need more than the straight length, which the plan does not
        check it has."""
        pair = closest_pair(positions, self.radii)
        if pair is not None:
            i, j, d = pair
            return (f"{self.names[i]} and {self.names[j]}: {d:.3f} m apart, their bodies need "
                    f"{self.radii[i] + self.radii[j]:.3f} m")
        cables = [j for j, t in enumerate(taut) if t]
        for i, j in _crossing_candidates(cables, attachments, positions):
            if segments_cross(attachments[i], positions[i], attachments[j], positions[j]):
                return f"the cables of {self.names[i]} and {self.names[j]} cross"
        for j in range(len(positions)):
            a, p = attachments[j], positions[j]
            if self.cable_in_environment(a, p):
                return f"{self.names[j]}: its cable passes through the environment"
            if self.cable_in_object(q, a, p):
                return f"{self.names[j]}: its cable passes through the object"
        return None

    def flight_problem(self, a: np.ndarray, b: np.ndarray, qa=None, qb=None) -> Optional[str]:
        """Why the straight flight of every drone from positions a to b (the same pace) is not
        clear, or None: two drones closer than their bodies allow, a disc through an environment
        shape, or (with the object's poses qa at a and qb at b) through the object on its way
        from qa to qb, or a cable sweeping through a shape meanwhile (:meth:`cable_sweep_clear`)."""
        pair = closest_in_flight(a, b, self.radii)
        if pair is not None:
            i, j, d = pair
            return f"{self.names[i]} and {self.names[j]} come {d:.3f} m close on the way"
        twist = None if qa is None else se2.body_velocity(qa, qb)  # the object's, shared by the drones
        for j in range(len(a)):
            pa, pb = a[j], b[j]
            r = float(self.radii[j])
            box = (min(pa[0], pb[0]) - r, min(pa[1], pb[1]) - r, max(pa[0], pb[0]) + r, max(pa[1], pb[1]) + r)
            moves = pa[0] != pb[0] or pa[1] != pb[1]  # one that stays was clear of the environment where it is
            for i in self.env.near_indices(*box) if moves else ():
                if segment_inside(self.env.planes[i], pa, pb, -r):
                    return f"{self.names[j]} flies through {self.env_names[i]} on the way"
            if qa is not None and not self.flight_clear_of_object(j, pa, pb, qa, qb, twist):
                return f"{self.names[j]} flies through the object on the way"
            if qa is not None and not self.cable_sweep_clear(j, pa, pb, qa, qb, twist):
                return f"{self.names[j]}'s cable sweeps through the environment on the way"
        return None

    def cable_sweep_clear(self, j: int, pa, pb, qa, qb, v=None) -> bool:
        """Drone j's cable, taken straight from its hook to the drone as at the waypoints, stays clear
        of the environment (:meth:`cable_in_environment`) while the drone flies straight from pa to
        pb and the object moves from qa to qb along the constant body twist (3.7): a shape it
        would sweep across between two waypoints whose cables are both clear (a small block
        between the hook's path and the drone's).

        The hook runs along a circular arc within e = |omega| L / 8 of its chord, L = |v_xy| +
        |omega| |c| its length (c the hook in the body frame); where no shape's box meets the box
        of both cables grown by e, the sweep is clear at once; else the cable is tested at poses
        CABLE_SWEEP_STEP apart along the longer of the two paths (a shape thinner than that in the
        direction of the sweep may pass between two of them). ``v``: the body twist from qa to qb,
        when the caller has it."""
        v = se2.body_velocity(qa, qb) if v is None else v
        w, v_xy = abs(float(v[2])), math.hypot(v[0], v[1])
        cx, cy = self.hooks[j]

        def hook(q):
            c, s = math.cos(q[2]), math.sin(q[2])
            return q[0] + c * cx - s * cy, q[1] + s * cx + c * cy
        ha, hb = hook(qa), hook(qb)
        arc = v_xy + w * math.hypot(cx, cy)
        e = w * arc / 8.0
        xs, ys = (ha[0], hb[0], pa[0], pb[0]), (ha[1], hb[1], pa[1], pb[1])
        if not self.env.near_indices(min(xs) - e, min(ys) - e, max(xs) + e, max(ys) + e):
            return True
        n = max(2, math.ceil(max(arc, math.hypot(pb[0] - pa[0], pb[1] - pa[1])) / CABLE_SWEEP_STEP))
        for k in range(1, n):
            t = k / n
            if self.cable_in_environment(hook(se2.integrate(qa, v, t)),
                                         (pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1]))):
                return False
        return True

    def flight_clear_of_object(self, j: int, pa, pb, qa, qb, v=None) -> bool:
        """Drone j's disc, flying straight from pa to pb while the object moves from qa to qb along
        the constant body twist v (3.7), stays clear of the object (world points and poses).

        In the object's frame the drone runs along the curve b(t) = R(theta(t))^T (p(t) - x(t)),
        0 <= t <= 1, b' = -omega J b + R^T u - v_xy (u = pb - pa), so |b''| <= |omega| (|omega| B +
        |v_xy| + 2 |u|) with B = |b(0)| + |v_xy| + |u| >= |b(t)|, and the curve stays within e =
        max |b''| / 8 of its chord. A chord clear of the object grown by the radius and e is clear;
        otherwise (the chord is the curve when omega = 0) the curve is sampled at most a quarter
        radius apart (by its length, at most |omega| B + |v_xy| + |u|; :func:`flight_steps`, the
        checker's samples). A drone that stays beyond
        the object's reach from its origin (|b(t)| >= (|b(0)| + |b(1)| - |v_xy| - |u|) / 2) is
        clear at once. ``v``: the body twist from qa to qb, when the caller has it."""
        r = float(self.radii[j])
        v = se2.body_velocity(qa, qb) if v is None else v
        w, v_xy, u = abs(float(v[2])), math.hypot(v[0], v[1]), math.hypot(pb[0] - pa[0], pb[1] - pa[1])

        def body(p, q):
            c, s = math.cos(q[2]), math.sin(q[2])
            dx, dy = p[0] - q[0], p[1] - q[1]
            return c * dx + s * dy, -s * dx + c * dy
        ba, bb = body(pa, qa), body(pb, qb)
        na = math.hypot(ba[0], ba[1])
        if 0.5 * (na + math.hypot(bb[0], bb[1]) - v_xy - u) > self.obj_reach + r:
            return True
        big = na + v_xy + u
        e = w * (w * big + v_xy + 2.0 * u) / 8.0
        if not any(segment_inside(h, ba, bb, -(r + e)) for h in self.obj.planes):
            return True
        if w == 0.0:
            return False
        n = flight_steps(w * big + v_xy + u, r)
        for k in range(1, n):
            t = k / n
            bx, by = body((pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])), se2.integrate(qa, v, t))
            if self.obj.contains(bx, by, r):
                return False
        return True
