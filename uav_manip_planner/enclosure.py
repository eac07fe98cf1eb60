"""Whether the goal is walled off from the start: a test that never refuses a request some motion
could meet.

The object contains a disc (the largest about the centroid of one of its convex polygons, radius r).
Wherever the object goes, that disc goes too, so if the disc's centre cannot get from its place at
the start to its place at the goal through the free plane, neither can the object: the goal is
enclosed (a room with walls and a roof around it, a cell too narrow to enter).

The free plane is flooded on a grid of cells h apart (as fine as MAX_CELLS allows) over the bounds
(grown by the disc's offset from the body origin): a cell is free where its centre is at least r - max_penetration - h/sqrt(2)
from every environment shape. A distance moves by at most h/sqrt(2) within a cell, so every cell a
path of the disc crosses is free, and the cells a path crosses are 8-connected: the grid joins what
the plane joins (it may join more, never less). Unanswered (None) where the disc is small against
the cells the budget allows, or where the start's or the goal's cell is not free on the grid.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from .scenario import HalfPlanes, Scenario, following
from .se2 import rotation

MAX_CELLS = 8000
"""Grid cells of the flood at most (with the shapes' edges, about 1 ms per 10k cell-edges)."""
MIN_CELLS_PER_RADIUS = 2.0
"""The cell must be at most r / this; where the budget needs larger cells the test is not made."""


def inscribed_disc(scenario: Scenario) -> Tuple[np.ndarray, float]:
    """(centre in the body frame, radius): the largest of the discs about each convex polygon's
    vertex centroid that stay inside it (its distance to the nearest edge line)."""
    best = (np.zeros(2), 0.0)
    for poly in scenario.obj.polygons:
        c = poly.mean(axis=0)
        r = HalfPlanes(poly).depth(float(c[0]), float(c[1]))
        if r > best[1]:
            best = (c, r)
    return best


def _distances(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from each point to the convex (counter-clockwise) polygon, 0 inside it."""
    e = following(poly) - poly
    rel = points[:, None, :] - poly[None, :, :]  # (n, edges, 2)
    t = np.clip(np.einsum("nej,ej->ne", rel, e) / np.einsum("ej,ej->e", e, e), 0.0, 1.0)
    gap = rel - t[:, :, None] * e[None, :, :]
    d = np.sqrt(np.min(np.einsum("nej,nej->ne", gap, gap), axis=1))
    inside = np.all(e[None, :, 0] * rel[:, :, 1] - e[None, :, 1] * rel[:, :, 0] >= 0.0, axis=1)
    return np.where(inside, 0.0, d)


def _label(free: np.ndarray) -> np.ndarray:
    """The 8-connected parts of a boolean grid, as labels (0 where not free): the free runs of each
    column, joined to the runs of the next column they touch (a run a..b touches c..d when
    c <= b + 1 and a <= d + 1), by union-find over the runs."""
    parent: list = []

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    columns = []
    for col in free:
        d = np.diff(np.concatenate(([0], col.astype(np.int8), [0])))
        runs = [(int(a), int(b) - 1, len(parent) + k) for k, (a, b) in
                enumerate(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))]
        parent.extend(run[2] for run in runs)
        if columns:
            previous, k = columns[-1], 0
            for a, b, u in runs:
                while k < len(previous) and previous[k][1] < a - 1:
                    k += 1
                m = k
                while m < len(previous) and previous[m][0] <= b + 1:
                    ru, rv = root(u), root(previous[m][2])
                    if ru != rv:
                        parent[ru] = rv
                    m += 1
        columns.append(runs)
    labels = np.zeros(free.shape, int)
    for i, runs in enumerate(columns):
        for a, b, u in runs:
            labels[i, a:b + 1] = root(u) + 1
    return labels


def enclosed(scenario: Scenario, start, goal, radius: float = 0.0, w_r: float = 1.0) -> Optional[float]:
    """The radius of the object's disc that cannot get from start to any pose within ``radius`` (3.9,
    angle weight w_r) of the goal (the goal is walled off), or None: it can, or the test is not made
    (module docstring)."""
    centre, r = inscribed_disc(scenario)
    (x0, x1), (y0, y1) = scenario.bounds["x"], scenario.bounds["y"]
    grow = float(np.linalg.norm(centre))
    x0, x1, y0, y1 = x0 - grow, x1 + grow, y0 - grow, y1 + grow
    h = math.sqrt((x1 - x0) * (y1 - y0) / MAX_CELLS)  # as fine as the budget allows
    need = r - scenario.max_penetration - h / math.sqrt(2.0)
    if h > r / MIN_CELLS_PER_RADIUS or need <= 0.0:
        return None
    nx, ny = int(math.ceil((x1 - x0) / h)) + 1, int(math.ceil((y1 - y0) / h)) + 1
    gx, gy = np.meshgrid(x0 + h * np.arange(nx), y0 + h * np.arange(ny), indexing="ij")
    clear = np.full((nx, ny), np.inf)
    for shape in scenario.environment:  # the grid points within `need` of the shape's box only
        lo, hi = shape.vertices.min(axis=0) - need, shape.vertices.max(axis=0) + need
        i0, j0 = max(0, int(math.ceil((lo[0] - x0) / h))), max(0, int(math.ceil((lo[1] - y0) / h)))
        i1, j1 = min(nx, int(math.floor((hi[0] - x0) / h)) + 1), min(ny, int(math.floor((hi[1] - y0) / h)) + 1)
        if i0 < i1 and j0 < j1:
            box = np.stack([gx[i0:i1, j0:j1].ravel(), gy[i0:i1, j0:j1].ravel()], axis=1)
            d = _distances(box, shape.vertices).reshape(i1 - i0, j1 - j0)
            np.minimum(clear[i0:i1, j0:j1], d, out=clear[i0:i1, j0:j1])
    free = clear >= need
    parts = _label(free)

    def disc(q) -> np.ndarray:
        return np.asarray(q[:2], float) + rotation(q[2]) @ centre

    a = disc(start)
    i, j = int(round((a[0] - x0) / h)), int(round((a[1] - y0) / h))
    if not (0 <= i < nx and 0 <= j < ny and free[i, j]):
        return None
    # the goal's poses within the radius put the disc within reach of the goal's disc centre
    reach = radius + grow * radius / max(w_r, 1e-12) + h
    b = disc(goal)
    near_goal = np.hypot(gx - b[0], gy - b[1]) <= reach
    if np.any(parts[near_goal] == parts[i, j]):
        return None
    return r
