"""Contact detection object-vs-environment with pymunk, without stepping (report 4.1.5).

A pymunk Space holds the environment as static polygons and the object as a
kinematic body. ``detect(q)`` sets the object's pose, reindexes it and runs
``space.shape_query`` for each object shape. The object's polygons get a
rounding radius equal to :attr:`ContactDetector.margin`: points closer than
that to the environment count as contacts, so an object resting exactly on a
surface (gap 0) has its contacts. The overlap depth of a pair is then
``-(distance + margin)``.

Contact frames follow (3.11): the point p_i and the unit normal n_i pointing
into the object, both in the body frame B. The friction at a point is
mu = mu_obj * mu_env of the shape touched (3.17).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List

import numpy as np
import pymunk

from .scenario import HalfPlanes, Scenario

CONTACT_MARGIN = 0.005
MERGE_DISTANCE = 1e-3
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


class ContactDetector:
    """Finds the environment contacts of a scenario's object at any pose."""

    def __init__(self, scenario: Scenario, margin: float = CONTACT_MARGIN):
        self.scenario = scenario
        self.margin = margin
        self.space = pymunk.Space()
        self._env = {}
        for i, shape in enumerate(scenario.environment):
            s = pymunk.Poly(self.space.static_body, [tuple(v) for v in shape.vertices])
            self.space.add(s)
            self._env[s] = i
        self.space.reindex_static()
        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.shapes = [pymunk.Poly(self.body, [tuple(v) for v in poly], radius=margin)
                       for poly in scenario.obj.polygons]
        self.space.add(self.body, *self.shapes)
        self._halfplanes = [HalfPlanes(shape.vertices) for shape in scenario.environment]
        self._memo: dict = {}

    def detect(self, q) -> ContactSet:
        """Environment contacts (body frame) and maximum overlap depth at pose q. The last
        ``MEMO`` results are kept by pose (a motion's last probe is the next node's state); a
        result is read-only."""
        x, y, th = float(q[0]), float(q[1]), float(q[2])
        key = (x, y, th)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        out = self._detect(x, y, th)
        if len(self._memo) >= MEMO:
            del self._memo[next(iter(self._memo))]
        self._memo[key] = out
        return out

    def _detect(self, x: float, y: float, th: float) -> ContactSet:
        self.body.position = (x, y)
        self.body.angle = th
        self.space.reindex_shapes_for_body(self.body)
        c, s = math.cos(th), math.sin(th)
        found: List[Contact] = []
        max_depth = 0.0
        env = self.scenario.environment
        mu_obj = self.scenario.obj.friction
        for shape in self.shapes:
            for info in self.space.shape_query(shape):
                idx = self._env.get(info.shape)
                if idx is None:
                    continue
                cps = info.contact_point_set
                n_ab = np.array([cps.normal.x, cps.normal.y])  # from object to environment (world)
                for pt in cps.points:
                    depth = -(pt.distance + self.margin)
                    max_depth = max(max_depth, depth)
                    pw = np.array([pt.point_a.x, pt.point_a.y]) - self.margin * n_ab
                    nw = -n_ab
                    if self._internal(pw, nw):
                        continue
                    d = pw - (x, y)
                    pb = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
                    nb = np.array([c * nw[0] + s * nw[1], -s * nw[0] + c * nw[1]])
                    found.append(Contact("environment", pb, nb, mu_obj * env[idx].friction, depth, idx))
        return ContactSet(_merge(found), max_depth)

    def _internal(self, point: np.ndarray, normal: np.ndarray) -> bool:
        """True for a contact on a face shared by two abutting environment shapes.

        Such a face is not a surface: just off it, on the object's side, there is
        environment again. The probe is 3 margins along the normal."""
        px = float(point[0]) + 3.0 * self.margin * float(normal[0])
        py = float(point[1]) + 3.0 * self.margin * float(normal[1])
        return any(h.contains(px, py, 1e-9) for h in self._halfplanes)


def _merge(contacts: List[Contact]) -> List[Contact]:
    """Merge contacts at the same point with the same normal (a corner on two abutting shapes).

    The merged contact keeps the lower friction (the conservative choice) and
    the larger depth. Order is deterministic: by point, then normal.
    """
    if len(contacts) < 2:
        return contacts
    out: List[Contact] = []
    for c in sorted(contacts, key=lambda k: (round(k.point[0], 6), round(k.point[1], 6), k.shape)):
        for o in out:
            if np.linalg.norm(o.point - c.point) < MERGE_DISTANCE and o.normal @ c.normal > 0.999:
                o.mu = min(o.mu, c.mu)
                o.depth = max(o.depth, c.depth)
                break
        else:
            out.append(c)
    return out


def attachment_contacts(scenario: Scenario) -> List[Contact]:
    """The cable attachment points as contacts of type attachment (body frame)."""
    return [Contact("attachment", d.attachment.copy(), d.normal.copy(), 0.0, 0.0, i)
            for i, d in enumerate(scenario.drones)]
