"""Contact detection object-vs-environment with pymunk, without stepping (report 4.1.5).

The environment is a set of static pymunk polygons and the object a kinematic
body. ``detect(q)`` sets the object's pose and collides each object polygon
with the environment shapes its bounding box meets (the shape index) by
chipmunk's cpShapesCollide, the routine ``Space.shape_query`` runs for every
shape it finds (the space is kept for that comparison, in the tests). The
object's polygons get a rounding radius equal to
:attr:`ContactDetector.margin`: points closer than that to the environment
count as contacts, so an object resting exactly on a surface (gap 0) has its
contacts. The overlap depth of a pair is then
``-(distance + margin)``.

Contact frames follow (3.11): the point p_i and the unit normal n_i pointing
into the object, both in the body frame B. The friction at a point is
mu = mu_obj * mu_env of the shape touched (3.17).
"""
from __future__ import annotations

import collections
import math
import threading
from dataclasses import dataclass
from typing import List, Optional

import numpy as np
import pymunk
from pymunk._chipmunk import lib as _cp

from .memo import Memo
from .bodies import segment_inside, shape_index
from .scenario import Scenario, edge_normals, following, sat_depth
from .se2 import rotation

CONTACT_MARGIN = 0.005
MERGE_DISTANCE = 1e-3
COLLINEAR_TOLERANCE = 1e-6  # m off a contact line that still counts as on it
MEMO = 64


@dataclass
class Contact:
    """One contact point c_i (section 3.1) in the body frame."""
    kind: str  # "environment" or "attachment"
    point: np.ndarray
    normal: np.ndarray
    mu: float = 0.0
    depth: float = 0.0
    shape: int = -1  # environment shape index, or drone index for attachments


@dataclass
class ContactSet:
    """The environment contacts at one pose and the deepest overlap there."""
    contacts: List[Contact]
    max_depth: float


_WORLDS = threading.local()
_WORLDS_MAX = 8


@dataclass(frozen=True)
class _Geometry:
    """What a detector builds from a scenario's shapes alone: the object's kinematic chipmunk body
    and its polygons grown by the margin, the environment's static chipmunk polygons (the
    scenario's order), and the polygons as arrays with their edge normals (body frame for the
    object), which the separating-axis depth needs."""
    body: pymunk.Body
    shapes: list
    env_shapes: list
    object_polys: list
    env_polys: list
    object_normals: list
    env_normals: list
    index: object  # bodies.ShapeIndex of the environment's polygons


def _read_only(a) -> np.ndarray:
    out = np.array(a, float)
    out.setflags(write=False)
    return out


def _geometry(scenario: Scenario, margin: float) -> _Geometry:
    """The :class:`_Geometry` of a scenario's shapes, built once per geometry and thread and then
    shared by that thread's detectors (every plan in a world, and every request a node answers in
    it): building it was most of a detector's cost in a world of many shapes (a mechanics among 256
    shapes took 5.9 ms to build, 0.48 ms with its geometry shared). A
    detector sets the body's pose before it collides, and one thread runs one detection at a time,
    so the detectors of one thread can share the body. The arrays are read-only copies (a caller may
    change its scenario afterwards). At most _WORLDS_MAX geometries a thread, the oldest out."""
    key = (float(margin), tuple(np.asarray(sh.vertices, float).tobytes() for sh in scenario.environment),
           tuple(np.asarray(p, float).tobytes() for p in scenario.obj.polygons))
    worlds = getattr(_WORLDS, "cache", None)
    if worlds is None:
        worlds = _WORLDS.cache = collections.OrderedDict()
    geometry = worlds.get(key)
    if geometry is not None:
        worlds.move_to_end(key)
        return geometry
    object_polys = [_read_only(p) for p in scenario.obj.polygons]
    env_polys = [_read_only(sh.vertices) for sh in scenario.environment]
    static = pymunk.Body(body_type=pymunk.Body.STATIC)
    env = [pymunk.Poly(static, [tuple(v) for v in p]) for p in env_polys]
    for sh in env:
        sh.cache_bb()  # its world vertices, which a space's static index would compute
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    shapes = [pymunk.Poly(body, [tuple(v) for v in p], radius=margin) for p in object_polys]
    geometry = worlds[key] = _Geometry(body, shapes, env, object_polys, env_polys,
                                       [_read_only(edge_normals(p)) for p in object_polys],
                                       [_read_only(edge_normals(p)) for p in env_polys],
                                       shape_index(env_polys))
    while len(worlds) > _WORLDS_MAX:
        worlds.popitem(last=False)
    return geometry


class ContactDetector:
    """Finds the environment contacts of a scenario's object at any pose."""

    def __init__(self, scenario: Scenario, margin: float = CONTACT_MARGIN):
        self.scenario = scenario
        self.margin = margin
        geometry = _geometry(scenario, margin)
        self.body, self.shapes = geometry.body, geometry.shapes
        self._index = geometry.index
        self._env_c = [sh._shape for sh in geometry.env_shapes]  # in the scenario's order: index i is shape i
        self._shapes_c = [sh._shape for sh in self.shapes]
        self._body_c = self.body._body
        self._memo = Memo(MEMO)
        self._check_depth = min(margin, scenario.max_penetration)
        self._object_polys, self._env_polys = geometry.object_polys, geometry.env_polys
        self._object_normals, self._env_normals = geometry.object_normals, geometry.env_normals

    def detect(self, q) -> ContactSet:
        """Environment contacts (body frame) and maximum overlap depth at pose q. The last
        ``MEMO`` results are kept by pose (a motion's last probe is the next node's state); a
        result is read-only."""
        x, y, th = float(q[0]), float(q[1]), float(q[2])
        key = (x, y, th)
        if key not in self._memo:
            self._memo.put(key, self._detect(x, y, th))
        return self._memo.get(key)

    def _collisions(self, k: int):
        """(environment shape index, chipmunk's contact point set) of object polygon k against every
        environment shape it meets at the body's pose: the shapes whose box meets the polygon's
        (margin included), collided by chipmunk's cpShapesCollide, the routine of pymunk's
        Space.shape_query, called without its Python objects (the sets with contact points)."""
        bb = _cp.cpShapeCacheBB(self._shapes_c[k])  # moves the polygon to the body's pose
        out = []
        for i in self._index.near_indices(bb.l, bb.b, bb.r, bb.t):
            cps = _cp.cpShapesCollide(self._shapes_c[k], self._env_c[i])
            if cps.count:
                out.append((i, cps))
        return out

    def _detect(self, x: float, y: float, th: float) -> ContactSet:
        _cp.cpBodySetPosition(self._body_c, (x, y))  # what pymunk's Body.position and .angle set
        _cp.cpBodySetAngle(self._body_c, th)
        c, s = math.cos(th), math.sin(th)
        found: List[Contact] = []
        max_depth = 0.0
        env = self.scenario.environment
        mu_obj = self.scenario.obj.friction
        for k in range(len(self.shapes)):
            for idx, cps in self._collisions(k):
                nx, ny = -cps.normal.x, -cps.normal.y  # world normal into the object
                for depth, pt in self._depths(k, idx, cps, x, y, th):
                    max_depth = max(max_depth, depth)
                    if pt is None:
                        continue
                    px, py = pt.pointA.x + self.margin * nx, pt.pointA.y + self.margin * ny
                    if self._internal(px, py, nx, ny) or not self._faces(idx, px, py, nx, ny):
                        continue
                    found.append(Contact("environment", np.array([px, py]), np.array([nx, ny]),
                                         mu_obj * env[idx].friction, depth, idx))
        found = _collinear_extremes(_merge(found))
        for ct in found:  # friction of the shape under the point; world -> body frame
            self._pressed_on(ct)
            dx, dy = ct.point[0] - x, ct.point[1] - y
            nx, ny = ct.normal
            ct.point = np.array([c * dx + s * dy, -s * dx + c * dy])
            ct.normal = np.array([c * nx + s * ny, -s * nx + c * ny])
        return ContactSet(found, max_depth)

    def shape_depths(self, q) -> dict:
        """The deepest overlap at pose q with each environment shape within the contact margin of the
        object, by shape index (negative: apart by that much less the margin), without building
        contacts: :meth:`detect`'s ``max_depth`` is the largest of them (and 0), shape by shape
        (steering.Steering._scan: a shape the motion does not start on may not be overlapped between
        its probes)."""
        x, y, th = float(q[0]), float(q[1]), float(q[2])
        _cp.cpBodySetPosition(self._body_c, (x, y))
        _cp.cpBodySetAngle(self._body_c, th)
        out: dict = {}
        for k in range(len(self.shapes)):
            for idx, cps in self._collisions(k):
                for d, _ in self._depths(k, idx, cps, x, y, th):
                    if d > out.get(idx, -math.inf):
                        out[idx] = d
        return out

    def _depths(self, k: int, idx: int, cps, x: float, y: float, th: float) -> list:
        """(overlap depth, chipmunk's point) of each contact point of object polygon k and environment
        shape idx at the body's pose (x, y, th): -(distance + margin), never more than the
        separating-axis depth; where chipmunk gives no normal, one (depth, None)."""
        if cps.normal.x ** 2 + cps.normal.y ** 2 < 0.25:
            # pymunk gives no normal (and distance 0) where the two centres coincide: a deep
            # overlap whose depth only the separating axes tell; no contact to use there
            return [(self._sat_depth(k, idx, x, y, th), None)]
        out, sat = [], None
        for pt in cps.points[0:cps.count]:
            depth = -(pt.distance + self.margin)
            if depth > self._check_depth:
                # pymunk can report a whole shape's width as the depth where an object corner
                # meets an environment corner exactly; the depth of two convex polygons is the
                # least overlap over their edge normals (separating axes), never more. Up to
                # the margin or the scenario's tolerance, pymunk's depth stands.
                sat = self._sat_depth(k, idx, x, y, th) if sat is None else sat
                depth = min(depth, sat)
            out.append((depth, pt))
        return out

    def _sat_depth(self, k: int, idx: int, x: float, y: float, th: float) -> float:
        """The separating-axis overlap depth of object polygon k at (x, y, th) and environment shape idx."""
        r_t = rotation(th).T
        world = self._object_polys[k] @ r_t + (x, y)
        axes = np.vstack([self._object_normals[k] @ r_t, self._env_normals[idx]])
        return sat_depth(world, self._env_polys[idx], axes)

    def _pressed_on(self, ct: Contact) -> None:
        """Give the contact the friction of the shape it presses on: the shape under its point (the
        point moved 3 margins against its normal, world frame); on a seam of abutting shapes, the
        lowest of theirs (the conservative choice)."""
        px, py = ct.point[0] - 3.0 * self.margin * ct.normal[0], ct.point[1] - 3.0 * self.margin * ct.normal[1]
        under = [i for i in self._index.near_indices(px, py, px, py) if self._index.planes[i].contains(px, py, 1e-9)]
        if under:
            ct.shape = min(under, key=lambda i: self.scenario.environment[i].friction)
            ct.mu = self.scenario.obj.friction * self.scenario.environment[ct.shape].friction

    def rest_height(self, x: float, theta: float) -> Optional[float]:
        """The height y at which the object at (x, y, theta), lowered from above, first touches the
        environment: the top of the set of y where it overlaps a shape, over every shape below
        it; None when no shape is under it.

        For convex polygons P (object, turned by theta) and Q (a shape), P at (x, y) overlaps Q
        exactly when (x, y) lies in the Minkowski sum Q + (-P); the highest such y on the line
        X = x is the upper hull of the pairwise vertex differences there, the largest value of
        the segments between two of them that span x."""
        rot_t = rotation(theta).T
        best = None
        for poly in self._object_polys:
            p = poly @ rot_t
            lo, hi = x + p[:, 0].min(), x + p[:, 0].max()
            for i in np.flatnonzero((self._index.lo[:, 0] <= hi) & (self._index.hi[:, 0] >= lo)):
                q = self._env_polys[i]
                pts = (q[:, None, :] - p[None, :, :]).reshape(-1, 2)
                y = _upper_hull_at(pts, x)
                if y is not None and (best is None or y > best):
                    best = y
        return best

    def _faces(self, i: int, px: float, py: float, nx: float, ny: float) -> bool:
        """Whether environment shape i is where a contact at world point (px, py) with normal (nx, ny)
        says it is: the line through the point along the normal, from a margin inside the object to
        a margin (and a hair) beyond it, meets the shape. Chipmunk's margin-rounded polygons also
        give a corner that stops a few millimetres short of a shape's corner, level with its top
        (a board's end over the gap between two tables), the contact normal of that top face: a
        support under a point with nothing under it. Such a contact is left out; the object's
        other contacts, and any the corner has against the shape's side, stay."""
        m = self.margin
        return segment_inside(self._index.planes[i], (px + m * nx, py + m * ny),
                              (px - (m + 1e-6) * nx, py - (m + 1e-6) * ny), -1e-9)

    def _internal(self, px: float, py: float, nx: float, ny: float) -> bool:
        """True for a contact at world point (px, py) with normal (nx, ny) on a face shared by two
        abutting environment shapes.

        Such a face is not a surface: just off it, on the object's side, there is
        environment again. The probe is 3 margins along the normal."""
        px, py = px + 3.0 * self.margin * nx, py + 3.0 * self.margin * ny
        return self._index.contains(px, py, 1e-9)


def _upper_hull_at(pts: np.ndarray, x: float) -> Optional[float]:
    """The largest y of the convex hull of the points on the vertical line X = x (None off it)."""
    px, py = pts[:, 0], pts[:, 1]
    on = np.abs(px - x) < 1e-12
    best = float(py[on].max()) if on.any() else None
    left, right = px < x, px > x
    if left.any() and right.any():
        lx, ly, rx, ry = px[left][:, None], py[left][:, None], px[right][None, :], py[right][None, :]
        y = float(np.max(ly + (x - lx) * (ry - ly) / (rx - lx)))
        best = y if best is None else max(best, y)
    return best


def _merge(contacts: List[Contact]) -> List[Contact]:
    """Merge contacts at the same point with the same normal (world frame: a corner on two abutting
    shapes) into one, with the larger depth (its friction: ContactDetector._pressed_on). Order is
    deterministic: by point, then shape."""
    if len(contacts) < 2:
        return contacts
    out: List[Contact] = []
    for c in sorted(contacts, key=lambda k: (round(float(k.point[0]), 6), round(float(k.point[1]), 6), k.shape)):
        (px, py), (nx, ny) = c.point, c.normal
        for o in out:
            if math.hypot(o.point[0] - px, o.point[1] - py) < MERGE_DISTANCE and \
                    o.normal[0] * nx + o.normal[1] * ny > 0.999:
                o.depth = max(o.depth, c.depth)
                break
        else:
            out.append(c)
    return out


def _collinear_extremes(contacts: List[Contact]) -> List[Contact]:
    """Of contacts with the same normal on one line (a face of the object lying on a surface made of
    several abutting or separate pieces, world frame), only the two outermost: the ones between add
    no motion the outer two do not have (the contact velocities (3.14) along one line are an affine
    function of the position on it), and dropping them keeps only a subset of the force
    distributions, so every plan stays valid."""
    if len(contacts) < 3:
        return contacts
    pts = [(float(c.point[0]), float(c.point[1]), float(c.normal[0]), float(c.normal[1])) for c in contacts]
    keep = [True] * len(contacts)
    done = set()
    for i, (ax, ay, anx, any_) in enumerate(pts):
        if i in done:
            continue
        line = [j for j, (bx, by, bnx, bny) in enumerate(pts)
                if anx * bnx + any_ * bny > 1.0 - 1e-9 and abs(anx * (bx - ax) + any_ * (by - ay)) < COLLINEAR_TOLERANCE]
        done.update(line)
        if len(line) < 3:
            continue
        along = [any_ * pts[j][0] - anx * pts[j][1] for j in line]  # position along the tangent (n_y, -n_x)
        lo, hi = line[along.index(min(along))], line[along.index(max(along))]
        for j in line:
            if j not in (lo, hi):
                keep[j] = False
    return [c for c, k in zip(contacts, keep) if k]


def attachment_contacts(scenario: Scenario) -> List[Contact]:
    """The cable attachment points as contacts of type attachment (body frame)."""
    return [Contact("attachment", d.attachment.copy(), d.normal.copy(), 0.0, 0.0, i)
            for i, d in enumerate(scenario.drones)]
