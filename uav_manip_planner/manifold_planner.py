"""The default planner: the report's chapter 6 built on the contact-mode RRT.

- Extension to the manifold (6.1). From the nearest node, each environment
  mode that gives a motion extends the tree step by step along that mode,
  re-aiming at the sample after every step, until the velocity problem gives
  v_o = 0 (the projection of the sample onto the mode's manifold is reached),
  the contact set changes (a contact appears, or a non-separating one is
  lost), a limit is hit (forces, drones, overlap, drone jump), the sample is
  reached, or ``max_extension`` has been travelled. Every step adds a node
  (waypoints ``step`` apart in the metric (3.9)) and every step's motion is
  checked for overlap at ``collision_substep`` intervals.
- Only feasible modes, few QPs. The velocity problem (3.25) depends only on
  the environment modes, so it is solved once per environment mode (not per
  attachment combination); an infeasible or zero velocity skips that mode's
  every attachment combination, and modes giving the same motion are merged.
  The force problem (3.21) is then solved for attachment modes in order of
  preference, stopping at the first that the drones can fly (see 6.4).
- Weighted planning (6.3). An edge costs its length times (1 +
  effort_weight * sum of thrust norms / total weight). After the goal is
  reached the search goes on for ``refine_iterations`` samples and the path
  is the cheapest to any goal node (Dijkstra). A shortcut pass then replaces
  a stretch of the path by a direct extension when that lands exactly on a
  later waypoint, every new waypoint valid, and costs less.
- Smooth drone motion (6.4). The attachment modes of the previous edge are
  tried first (no strained/loose flicker where a steady choice exists), a
  loose drone keeps its position, and no drone moves more than
  ``max_drone_jump`` between consecutive waypoints.
- Static-aware steering. Besides the direct velocity to the sample, its
  translational part (omega = 0) is tried: a square that one cable can hold
  only level is then carried level instead of being turned into poses no
  cable can hold (square_with_single_drone 5).
- Goal connection. After each extension towards a sample, the new node
  closest to the goal is extended towards the goal.
- Dead ends. A node whose expansions failed ``dead_after`` times in a row is
  no longer chosen as nearest.
"""
from __future__ import annotations

import itertools
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import se2
from .mechanics import Modes, PoseState
from .planner import RRT, Node
from .scenario import ATT_MODES, ENV_MODES

_MERGE_TWIST = 1e-7
_SAME_CONTACT = 0.02
_TOUCH = 1e-5


class ManifoldRRT(RRT):
    """Contact-mode RRT with extension to the manifold, pruned modes, costs, smoothing and shortcuts."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._fails: List[int] = [0]
        w = self.sc.obj.mass + sum(d.mass for d in self.sc.drones)
        self._weight = max(1e-9, w * self.sc.gravity)

    # ---------------------------------------------------------------- tree bookkeeping
    def add_node(self, node: Node, allow_duplicate: bool = False) -> Optional[int]:
        idx = super().add_node(node, allow_duplicate)
        if idx is not None:
            self._fails.append(0)
        return idx

    def nearest(self, q) -> int:
        d = se2.distances(self.poses, q, self.opt.w_r)
        if self.opt.dead_after:
            d[np.asarray(self._fails) >= self.opt.dead_after] = np.inf
            if not np.isfinite(d).any():
                self._fails = [0] * len(self._fails)  # everything dead: forgive and retry
                d = se2.distances(self.poses, q, self.opt.w_r)
        return int(np.argmin(d))

    def edge_cost(self, length: float, thrusts: np.ndarray) -> float:
        """(6.3): motion length weighted by the drones' effort."""
        effort = float(np.sum(np.linalg.norm(thrusts, axis=1))) / self._weight
        return length * (1.0 + self.opt.effort_weight * effort)

    def expand(self, q_rand, deadline) -> List[int]:
        """Extend towards the sample; then, from the new node closest to the goal, towards the goal
        (goal connection: every iteration's progress is also pursued greedily)."""
        added = super().expand(q_rand, deadline)
        if self.opt.goal_connect and added and not np.array_equal(q_rand, self.goal):
            best = min(added, key=lambda i: se2.distance(self.nodes[i].pose, self.goal, self.opt.w_r))
            added += self.extend(best, self.goal, deadline)
        return added

    # ---------------------------------------------------------------- modes
    def env_mode_list(self, st: PoseState) -> List[Tuple[str, ...]]:
        allowed = [m for m in ENV_MODES if m in self.sc.env_modes]
        out = []
        for e in itertools.product(allowed, repeat=len(st.env)):
            if self.sc.require_contact and st.env and all(m == "separate" for m in e):
                continue
            if sum(m == "fixed" for m in e) >= 2 and _distinct_points(st, e, "fixed"):
                continue  # two fixed points pin the object: v_o = 0, no motion to try
            out.append(tuple(e))
        return out

    def att_mode_order(self, n_att: int, previous: Optional[Modes]) -> List[Tuple[str, ...]]:
        """Attachment modes by preference: the previous edge's, all strained, then the rest."""
        combos = list(itertools.product(ATT_MODES, repeat=n_att))
        combos.sort(key=lambda c: -sum(m == "strained" for m in c))
        if previous is not None and len(previous) == n_att and tuple(previous) in combos:
            combos.remove(tuple(previous))
            combos.insert(0, tuple(previous))
        return combos

    def forces_for(self, st: PoseState, env_modes: Tuple[str, ...], previous_att: Optional[Modes],
                   previous_drones: Optional[np.ndarray]):
        """The first attachment modes (by preference) whose forces and drones are valid."""
        for att in self.att_mode_order(len(st.att), previous_att):
            modes = tuple(env_modes) + att
            lam = self.mech.solve_forces(st, modes)
            if lam is None:
                continue
            ds = self.mech.drones(st, modes, lam, previous_drones)
            if not ds.valid:
                continue
            if previous_drones is not None and np.max(np.linalg.norm(ds.positions - previous_drones, axis=1)) \
                    > self.opt.max_drone_jump:
                continue
            return modes, lam, ds
        return None

    @staticmethod
    def _edge_state(node: Node, n_att: int):
        """Attachment modes and drone positions of the edge into node (None at the root)."""
        if node.modes is None:
            return None, None
        return node.modes[len(node.modes) - n_att:], node.drones.positions

    # ---------------------------------------------------------------- extension (6.1)
    def steer(self, q, target, translation_only: bool) -> np.ndarray:
        v = se2.body_velocity(q, target, self.opt.vb_time)
        if translation_only:
            v = v.copy()
            v[2] = 0.0
        return v

    def extend(self, i_near: int, q_rand, deadline: Optional[Callable[[], bool]] = None) -> List[int]:
        near = self.nodes[i_near]
        st = self.mech.state(near.pose)
        added: List[int] = []
        steers = [False, True] if self.opt.translation_steer else [False]
        groups: List[list] = []  # [distance to the wanted motion, v_o, translation_only, [env modes]]
        for translation_only in steers:
            v_d = self.steer(near.pose, q_rand, translation_only)
            if np.max(np.abs(v_d)) < self.opt.velocity_threshold:
                continue
            for env_modes in self.env_mode_list(st):
                v_o = self.mech.solve_velocity(st, env_modes, v_d)
                if v_o is None or np.max(np.abs(v_o)) < self.opt.velocity_threshold:
                    continue
                same = next((g for g in groups if np.max(np.abs(v_o - g[1])) < _MERGE_TWIST), None)
                if same is not None:
                    same[3].append(env_modes)  # the same motion; its forces may differ
                else:
                    groups.append([self.twist_norm(v_o - v_d), v_o, translation_only, [env_modes]])
        # the motions closest to the wanted one first; at most modes_per_extension of them
        groups.sort(key=lambda g: g[0])
        prev_att, prev_drones = self._edge_state(near, len(st.att))
        extended = 0
        for _, v_o, translation_only, mode_list in groups:
            if extended >= self.opt.modes_per_extension or (deadline is not None and deadline()):
                break
            for env_modes in mode_list:
                first = self.forces_for(st, env_modes, prev_att, prev_drones)
                if first is None:
                    continue
                new = self.extend_along(i_near, st, env_modes, v_o, q_rand, translation_only, deadline,
                                        first=first)
                added += new
                extended += bool(new)
                break
        if not added:
            self._fails[i_near] += 1
        else:
            self._fails[i_near] = 0
        return added

    def extend_along(self, i_from: int, st: PoseState, env_modes: Tuple[str, ...], v_o, target,
                     translation_only: bool, deadline=None, allow_duplicate: bool = False,
                     first=None) -> List[int]:
        """Follow one environment mode from node i_from towards target; return the nodes added.

        ``first``: the forces already found for the first step (modes, lambda, drones)."""
        added: List[int] = []
        parent = i_from
        prev_att, prev_drones = self._edge_state(self.nodes[i_from], len(st.att))
        travelled = 0.0
        while travelled < self.opt.max_extension:
            if deadline is not None and deadline():
                break
            if added:
                v_d = self.steer(st.q, target, translation_only)
                v_o = self.mech.solve_velocity(st, env_modes, v_d)
                if v_o is None or np.max(np.abs(v_o)) < self.opt.velocity_threshold:
                    break  # v_o = 0: the manifold's closest point to the target
            chosen = first if first is not None and not added else \
                self.forces_for(st, env_modes, prev_att, prev_drones)
            if chosen is None:
                if added:  # this pose cannot be held: reach the next contact event from the last one
                    added += self._land(added[-1], last_v)
                break
            modes, lam, ds = chosen
            length = self.twist_norm(v_o)
            dt = min(self.opt.vb_time, self.opt.step / length)
            event = self._first_event(st, v_o, dt)
            if event is not None:
                dt = event  # stop on the pose where the contact set changes (6.1)
            q_new = se2.integrate(st.q, v_o, dt)
            if not self.motion_clear(st.q, v_o, dt):
                break
            new_state = self.check_validity(q_new)
            if new_state is None:
                break
            last_v = v_o
            step_len = length * dt
            idx = self.add_node(Node(q_new, parent, modes, ds, lam,
                                     self.nodes[parent].cost + self.edge_cost(step_len, ds.thrusts)),
                                allow_duplicate)
            if idx is None:
                break
            added.append(idx)
            travelled += step_len
            parent, prev_att, prev_drones = idx, modes[len(env_modes):], ds.positions
            if event is not None:
                break  # a contact appeared: the next expansion picks the new modes
            if dt >= self.opt.vb_time - 1e-12 or se2.distance(q_new, target, self.opt.w_r) < 1e-9:
                break  # reached the target
            if se2.distance(q_new, self.goal, self.opt.w_r) < self.goal_radius and self.can_hold(idx):
                break  # a goal: the run loop takes it
            env_modes = _carry_modes(st, env_modes, new_state)
            if env_modes is None:
                break  # the contact set changed
            st = new_state
        return added

    def _first_event(self, st: PoseState, v, dt_max: float) -> Optional[float]:
        """The earliest time in (0, dt_max] at which a new environment contact touches (gap 0) along
        the motion st.q exp(t v), by sub-stepping and bisection; None when none appears."""
        def changed(t: float) -> bool:
            cs = self.mech.detector.detect(se2.integrate(st.q, v, t))
            return any(c.depth >= -_TOUCH and not any(np.linalg.norm(c.point - o.point) < _SAME_CONTACT and c.normal @ o.normal > 0.99
                               for o in st.env) for c in cs.contacts)
        k = max(1, int(math.ceil(self.twist_norm(v) * dt_max / self.opt.collision_substep)))
        lo = 0.0
        for i in range(1, k + 1):
            hi = dt_max * i / k
            if changed(hi):
                for _ in range(20):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if changed(mid) else (mid, hi)
                return hi
            lo = hi
        return None

    def _land(self, i_node: int, v) -> List[int]:
        """From the parent of node i_node, which the drones cannot hold, go on with the same motion
        to the next contact event (at most ``land_reach`` steps), and keep that pose when the drones
        can hold it motionless. The edge is the one that led to i_node (forces at the parent)."""
        node = self.nodes[i_node]
        parent = self.nodes[node.parent]
        self._fails[i_node] = max(self._fails[i_node], self.opt.dead_after or 1)
        st = self.mech.state(parent.pose)
        dt_max = self.opt.land_reach * self.opt.step / self.twist_norm(v)
        dt = self._first_event(st, v, dt_max)
        if dt is None or not self.motion_clear(st.q, v, dt):
            return []
        q = se2.integrate(st.q, v, dt)
        landed = self.check_validity(q)
        if landed is None or self.mech.static_hold(landed, node.drones.positions) is None:
            return []
        length = self.twist_norm(v) * dt
        idx = self.add_node(Node(q, node.parent, node.modes, node.drones, node.forces,
                                 parent.cost + self.edge_cost(length, node.drones.thrusts)))
        return [] if idx is None else [idx]

    # ---------------------------------------------------------------- shortcuts (6.3)
    def improve_path(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """Shortcut pass: from each waypoint i, try to land directly on a later waypoint j (the
        farthest first, then halving the gap); keep the new stretch when it is cheaper."""
        if not self.opt.shortcut or len(path) < 3:
            return path
        path = list(path)
        i = 0
        while i < len(path) - 2 and not deadline():
            j = len(path) - 1
            while j > i + 1:
                size = len(self.nodes)
                new = self.connect(path[i], path[j], path[j + 1] if j + 1 < len(path) else None)
                if new is not None and (self.nodes[new[-1]].cost - self.nodes[path[i]].cost
                                        < self.nodes[path[j]].cost - self.nodes[path[i]].cost - 1e-12):
                    path = path[:i + 1] + self._splice(new, path[j]) + path[j + 1:]
                    break
                self._truncate(size)  # a failed or dearer try leaves no trace in the tree
                j = i + 1 + (j - i - 1) // 2
            i += 1
        return path

    def _truncate(self, size: int) -> None:
        del self.nodes[size:]
        del self._fails[size:]

    def connect(self, a: int, b: int, after: Optional[int]) -> Optional[List[int]]:
        """Nodes of a direct extension from node a that lands exactly on node b's pose, or None.

        The drones at the landing may not jump to those of b's outgoing edge (to ``after``)."""
        target = self.nodes[b].pose
        st = self.mech.state(self.nodes[a].pose)
        v_d = self.steer(st.q, target, False)
        for env_modes in self.env_mode_list(st):
            v_o = self.mech.solve_velocity(st, env_modes, v_d)
            if v_o is None or self.twist_norm(v_o - v_d) > 1e-9:
                continue  # b is not straight along this mode's manifold
            size = len(self.nodes)
            added = self.extend_along(a, st, env_modes, v_o, target, False, allow_duplicate=True)
            ok = added and se2.distance(self.nodes[added[-1]].pose, target, self.opt.w_r) < 1e-9
            if ok and after is not None:
                jump = np.linalg.norm(self.nodes[after].drones.positions - self.nodes[added[-1]].drones.positions,
                                      axis=1)
                ok = np.max(jump) <= self.opt.max_drone_jump
            if ok:
                return added
            self._truncate(size)
        return None

    def _splice(self, added: List[int], b: int) -> List[int]:
        """Replace the new end node (same pose as b) by b itself, re-parented onto the new stretch."""
        end = self.nodes[added[-1]]
        nb = self.nodes[b]
        nb.parent = end.parent
        nb.modes, nb.drones, nb.forces = end.modes, end.drones, end.forces
        delta = end.cost - nb.cost
        self._shift_costs(b, delta)
        self._truncate(added[-1])  # the landing node is b now
        return added[:-1] + [b]

    def _shift_costs(self, root: int, delta: float) -> None:
        children = {}
        for i, n in enumerate(self.nodes):
            if n.parent is not None:
                children.setdefault(n.parent, []).append(i)
        stack = [root]
        while stack:
            u = stack.pop()
            self.nodes[u].cost += delta
            stack.extend(children.get(u, []))


def _distinct_points(st: PoseState, modes: Sequence[str], which: str) -> bool:
    pts = [c.point for c, m in zip(st.env, modes) if m == which]
    return any(np.linalg.norm(p - pts[0]) > 1e-6 for p in pts[1:])


def _carry_modes(old: PoseState, modes: Tuple[str, ...], new: PoseState) -> Optional[Tuple[str, ...]]:
    """The modes for the new pose's contacts when the contact set is the same (contacts that were
    separating may have gone); None when a contact appeared or a non-separating one was lost."""
    out = []
    matched = set()
    for c_new in new.env:
        j = next((k for k, c in enumerate(old.env) if k not in matched
                  and np.linalg.norm(c.point - c_new.point) < _SAME_CONTACT and c.normal @ c_new.normal > 0.99), None)
        if j is None:
            return None
        matched.add(j)
        out.append(modes[j])
    lost = [modes[k] for k in range(len(old.env)) if k not in matched]
    if any(m != "separate" for m in lost):
        return None
    if len(new.env) == 0 and len(old.env) and not lost:
        return None
    return tuple(out)
