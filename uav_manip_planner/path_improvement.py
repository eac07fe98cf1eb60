"""What the default planner does to a found path (the report's 6.3).

Mixed into manifold_planner.ManifoldRRT: the methods use its tree, its mechanics and its
extension (steering.Steering.extend_along).

- Goal from the contact events. Once a path is found, the contact events of
  the tree near the goal (``event_radius`` goal radii) that cost less than
  the path are extended towards the goal, the closest first, and so are the
  events these extensions end on (at most ``event_goals`` extensions); the
  path becomes the cheapest to any goal node.
- Shortcuts. A stretch of the path is replaced by a direct extension when
  that lands exactly on a later waypoint, every new waypoint valid, and costs
  less.
- Landing on the goal (``goal_landing``). The path goes on from its last
  waypoint, within the goal radius, to the goal pose itself: by a direct
  extension, from above, or in moves along the contact manifold.
- Effort pass (``lighten``). Each edge of the path takes the forces of least
  thrust that fit (the environment carries what it can), keeping poses and
  environment modes.
- Friction reserve (``friction_reserve``). Then a sticking contact on the
  edge of its cone is moved inside it where forces of the same modes allow.
"""
from __future__ import annotations

import heapq
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import se2
from . import mechanics as mc
from . import stability
from .mechanics import PoseState
from .planner import dijkstra_path
from .steering import _touches_new

_QUICK_PROBES = 3  # motion probes of a shortcut attempt before its first step is checked
_LANDING_MOVES = 3  # extensions towards the goal of a landing in moves (_land_in_moves)
_LANDING_TRIES = 3  # waypoints of each, the closest to the goal first, from which a direct landing is tried
_GOAL_LANDING_TOL = 1e-3
"""How close (3.9) a landing on the goal ends: where the object touches down on the goal pose, the
extension stops at the contact event, found by bisection a few 1e-5 before the exact pose."""


class PathImprovement:
    """The goal from contact events, shortcuts and the effort pass of a found path."""

    def improve_path(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """The goal from the contact events near it, the shortcut pass, the landing on the goal, then
        the effort pass (6.3) and the friction reserve."""
        if self.opt.event_goals:
            path = self._goal_from_events(path, deadline)
        if self.opt.shortcut and len(path) >= 3:
            path = self._shortcut(list(path), deadline)
        if self.opt.goal_landing and path:
            path = self._land_on_goal(path, deadline)
        if self.opt.lighten:
            self._lighten(path)
        if self.opt.friction_reserve > 0:
            self._friction_reserve(path)
        return path

    def _friction_reserve(self, path: List[int]) -> None:
        """Sticking contacts off the edge of their cones where the forces allow it. The poses and modes
        of the path stay; an edge whose fixed contact uses more than 1 - ``friction_reserve`` of its
        friction (|f_t| > (1 - r) mu f_n) takes the least-norm forces of the same modes within
        (1 - r) mu (mechanics.solve_forces_reserved) where there are any, its drones are valid and
        stay within max_drone_jump of the waypoints before and after it (the goal's hold included)
        and move as :meth:`_taut_moves_ok` lets them. A pivot planned on the edge of its cone slips
        at the first disturbance; the search keeps the full cone (narrowing it there loses motions
        the drones need)."""
        r = self.opt.friction_reserve
        jump = self.opt.max_drone_jump
        for k in range(1, len(path)):
            node, before = self.nodes[path[k]], self.nodes[path[k - 1]]
            if node.parent != path[k - 1] or node.motion is not None or node.modes is None:
                continue
            st = self.mech.state(before.pose)
            if mc.friction_use(st, node.modes, node.forces) <= 1.0 - r + 1e-9:
                continue
            lam = self.mech.solve_forces_reserved(st, node.modes, r)
            if lam is None:
                continue
            prev = before.drones.positions if before.drones is not None else node.drones.positions
            ds = self.mech.drones(st, node.modes, lam, prev)
            if not ds.valid or not self._slide_holds(st, node.modes, lam, ds):
                continue
            if before.drones is not None and not (
                    self.mech.flight_ok(prev, ds.positions, jump, self.edge_pose(before), before.pose) and
                    self._taut_moves_ok(before.modes, node.modes, prev, ds.positions, prev, node.drones.positions)):
                continue
            if k + 1 < len(path):
                after = self.nodes[path[k + 1]]
                if not (self.mech.flight_ok(ds.positions, after.drones.positions, jump, before.pose, node.pose) and
                        self._taut_moves_ok(node.modes, after.modes, ds.positions, after.drones.positions,
                                            node.drones.positions, after.drones.positions)):
                    continue
            elif self.mech.end_hold(self.mech.state(node.pose), node.modes, ds.positions, before.pose, jump) is None:
                continue
            node.forces, node.drones = lam, ds

    def _slide_holds(self, st: PoseState, modes, lam, ds) -> bool:
        """With ``stable_slides``, forces of a slide keep it stable (stability.slide_holds), as in the search."""
        return not self.opt.stable_slides or stability.slide_holds(self.sc, st, modes, lam, ds.positions)

    def _land_on_goal(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """The path on to the goal pose itself, where a direct extension from its last waypoint lands
        there exactly, every new waypoint valid and the goal held at the end (:meth:`connect`): the
        search stops at the first waypoint within the goal radius, often most of a radius short of
        the goal; the radius is a tolerance, and a flown plan keeps it for its own error. Where no
        direct extension lands there, the path goes to the goal's pose one ``step`` higher and from
        there straight down onto the goal (a load set down from above: a plank pivoted on one block
        is lifted level, then laid across both). Where neither lands, in moves (:meth:`_land_in_moves`).
        A path whose last waypoint is within _GOAL_LANDING_TOL of the goal has landed (a contact
        event found to 1e-5: a beam lowered into a slot stopped 8e-6 over its floor, then was lifted
        a step and set down again to the same 1e-5)."""
        last = path[-1]
        if deadline() or se2.distance(self.nodes[last].pose, self.goal, self.opt.w_r) < _GOAL_LANDING_TOL:
            return path
        size = len(self.nodes)
        added = self.connect(last, self.goal, None)
        if not added:  # from above: to the goal's pose one step higher, then straight down onto it
            above = self.goal + np.array([0.0, self.opt.step, 0.0])
            if self.in_bounds(above) and self.check_validity(above) is not None:
                first = self.connect(last, above, None)
                second = self.connect(first[-1], self.goal, None) if first else None
                added = first + second if second else None
        if not added:
            self._truncate(size)  # the stretch to above the goal where none goes down from there
            added = self._land_in_moves(last, deadline)
        return path + added if added else path

    def _land_in_moves(self, last: int, deadline: Callable[[], bool]) -> Optional[List[int]]:
        """A landing on the goal in a few moves, where neither straight one lands there: the search's
        own extension towards the goal (along the modes' manifolds, not straight: a square leaning
        on one corner pivots flat as it slides), on past the goal radius, then a direct landing from
        one of its waypoints closest to the goal; where none lands, the same again from the
        closest (at most _LANDING_MOVES extensions; a move may first lead away, as a pivot that
        brings a second corner down before the slide to the goal). Where no move lands on the goal,
        the path ends at the waypoint of these moves closest to it that is held motionless and at
        most half as far from the goal as ``last``. The nodes from ``last`` on,
        or None with the tree as it was."""
        size = len(self.nodes)
        start, best = last, self.goal_distance(self.nodes[last].pose)
        closest = None
        for _ in range(_LANDING_MOVES):
            new = sorted(self.extend(start, self.goal, deadline, exact=True),
                         key=lambda i: self.goal_distance(self.nodes[i].pose))
            for k in new[:_LANDING_TRIES]:
                if deadline():
                    break
                if se2.distance(self.nodes[k].pose, self.goal, self.opt.w_r) < _GOAL_LANDING_TOL:
                    landed = self.mech.end_hold(self.mech.state(self.goal), self.nodes[k].modes,
                                                self.nodes[k].drones.positions, self.edge_pose(self.nodes[k]),
                                                self.opt.max_drone_jump) is not None
                    second = [] if landed else None
                else:
                    second = self.connect(k, self.goal, None)
                if second is not None:
                    return self._chain(last, k) + second
                d = self.goal_distance(self.nodes[k].pose)
                if d <= 0.5 * best and (closest is None or d < closest[0]) and self.can_hold(k):
                    closest = (d, k)
            if not new or deadline():
                break
            start = new[0]
        if closest is not None:
            return self._chain(last, closest[1])
        self._truncate(size)
        return None

    def _chain(self, a: int, b: int) -> List[int]:
        """The nodes from a (excluded) down the tree to its descendant b."""
        out = []
        while b != a:
            out.append(b)
            b = self.nodes[b].parent
        return out[::-1]

    def _goal_from_events(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """Once a path is found: goal extensions from the tree's contact events (nodes where the
        contact set changed) within ``event_radius`` goal radii of the goal that cost less than
        the path and have not been extended towards the goal yet, the closest to the goal first,
        at most ``event_goals`` extensions; an event such an extension ends on (a landing) joins
        the queue. The path is then the cheapest to any goal node (Dijkstra), never dearer than
        before. The search stops at its first goal
        node, and the greedy goal connection gives up where the goal distance grows on the way
        (a square pivoted down a bump's edge turns away from the goal's angle), so the landing
        such a pivot ends on may never have been extended towards the goal."""
        bound = self.nodes[path[-1]].cost
        reach = self.opt.event_radius * self.goal_radius

        def events(ids) -> list:
            """(goal distance, node) of the nodes among ids that qualify."""
            out = []
            for i in ids:
                di, n = self.goal_distance(self.nodes[i].pose), self.nodes[i]
                if di < reach and n.parent is not None and n.cost < bound and i not in self._goal_tried \
                        and self._contact_count(i) != self._contact_count(n.parent):
                    out.append((di, i))
            return out
        queue = events(int(i) for i in np.flatnonzero(se2.distances(self.poses, self.goal, self._goal_weight) < reach))
        heapq.heapify(queue)
        goals = [path[-1]]
        for _ in range(self.opt.event_goals):
            if not queue or deadline():
                break
            new = self.extend(heapq.heappop(queue)[1], self.goal, deadline)
            goals += [k for k in new if self.is_goal(k)]
            for item in events(new):  # a landing on the way is a contact event too
                heapq.heappush(queue, item)
        return dijkstra_path(self.nodes, 0, goals) if len(goals) > 1 else path

    def _taut_moves_ok(self, modes_a, modes_b, a: np.ndarray, b: np.ndarray, own_a: np.ndarray,
                       own_b: np.ndarray) -> bool:
        """Whether drones at a (attachment modes the last of modes_a) and then at b (modes_b) move as the
        passes after the search may: a drone whose cable is strained at both waypoints at most
        ``lighten_jump``, or as far as the search's own drones (own_a, own_b) moved there where
        that is more (0: no bound but max_drone_jump). Forces of least thrust chosen edge by edge
        can swing a taut cable from one side of its hook to the other between two waypoints (at
        the top of a tip: from pulling forward to holding back), which each waypoint holds and the
        flight between them does not: the cable sags along the chord and the load falls on
        (docs/decisions.md, "Drone moves after the search")."""
        limit = self.opt.lighten_jump
        if not limit or modes_a is None:
            return True
        n = len(a)
        for j, (x, y) in enumerate(zip(modes_a[-n:], modes_b[-n:])):
            if x == y == "strained":
                move = math.hypot(b[j][0] - a[j][0], b[j][1] - a[j][1])
                if move > limit and move > math.hypot(own_b[j][0] - own_a[j][0], own_b[j][1] - own_a[j][1]) + 1e-9:
                    return False
        return True

    def _lighten(self, path: List[int]) -> None:
        """Effort pass (6.3). The poses and environment modes of the path stay; the edge into each
        waypoint keeps its forces or takes, for any attachment modes, the forces of least thrust
        (mechanics.solve_forces_min_thrust) where its drones are valid and fly with less thrust.
        The choice along the path is the one of least effort (thrust norms times the length of
        each edge, the metric of path_metrics) plus ``switch_cost`` per attachment-mode change
        between consecutive edges (no strained/loose flicker for a small gain, 6.4), in which
        consecutive drone positions stay within max_drone_jump and :meth:`_taut_moves_ok`, the last
        waypoint's static hold included: dynamic programming over the choices per edge.
        Quasi-dynamic edges and edges the path runs backwards keep their forces."""
        n = len(path)
        if n < 2:
            return
        n_att = len(self.sc.drones)
        options: List[list] = [[(None, None, None)]]  # per path index: (modes, lambda, drones)
        length = [0.0]
        for k in range(1, n):
            node, before = self.nodes[path[k]], self.nodes[path[k - 1]]
            options.append([(node.modes, node.forces, node.drones)])
            length.append(se2.distance(before.pose, node.pose, self.opt.w_r))
            if node.parent != path[k - 1] or node.motion is not None or node.modes is None:
                continue
            st = self.mech.state(before.pose)
            prev = before.drones.positions if before.drones is not None else node.drones.positions
            env = tuple(node.modes[:len(st.env)])
            for att in self.mech.attachment_candidates(st, env):
                lam = self.mech.solve_forces_min_thrust(st, env + att)
                if lam is None or mc.total_thrust(self.mech.thrusts(st, env + att, lam)) >= \
                        mc.total_thrust(node.drones.thrusts) - 1e-9:
                    continue  # no forces, or no less thrust: the drones need not be placed
                ds = self.mech.drones(st, env + att, lam, prev)
                if ds.valid and self._slide_holds(st, env + att, lam, ds):
                    options[k].append((env + att, lam, ds))
        hold_at_goal = self.mech.state(self.nodes[path[-1]].pose)

        def step_cost(a, b, k: int) -> float:
            """Cost of choice b at path index k after choice a at k - 1; inf when the drones jump too
            far (max_drone_jump, :meth:`_taut_moves_ok`) or do not fly clear (the drones of the edge into
            path[k] hold path[k - 1])."""
            (ma, _, da), (mb, _, db) = a, b
            if da is not None and not (
                    self.mech.flight_ok(da.positions, db.positions, self.opt.max_drone_jump,
                                        self.nodes[path[k - 2]].pose, self.nodes[path[k - 1]].pose) and
                    self._taut_moves_ok(ma, mb, da.positions, db.positions, options[k - 1][0][2].positions,
                                        options[k][0][2].positions)):
                return math.inf
            switches = 0 if ma is None else sum(x != y for x, y in zip(ma[-n_att:], mb[-n_att:]))
            return self.opt.switch_cost * switches

        # best[k][c]: (least cost of the edges up to k with choice c at k, the choice at k - 1)
        best = [[(0.0, None)]]
        for k in range(1, n):
            row = []
            for b in options[k]:
                own = length[k] * mc.total_thrust(b[2].thrusts)
                row.append(min(((best[k - 1][p][0] + step_cost(a, b, k) + own, p)
                                for p, a in enumerate(options[k - 1])), default=(math.inf, None)))
            best.append(row)
        for c, (modes, _, ds) in enumerate(options[-1]):
            if self.mech.end_hold(hold_at_goal, modes, ds.positions, self.nodes[path[-2]].pose,
                                  self.opt.max_drone_jump) is None:
                best[-1][c] = (math.inf, None)
        c = min(range(len(options[-1])), key=lambda i: best[-1][i][0])
        if best[-1][c][0] == math.inf:
            return  # no choice fits: the path keeps its forces
        for k in range(n - 1, 0, -1):
            node = self.nodes[path[k]]
            node.modes, node.forces, node.drones = options[k][c]
            c = best[k][c][1]

    def _shortcut(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """From each waypoint i, try to land directly on a later waypoint j (in the order of
        _shortcut_targets; from the air onto a pose at rest a little off level, by
        _connect_level); keep the new stretch when it is cheaper."""
        i = 0
        budget = self.opt.shortcut_tries * len(path)
        along, events = self._path_profile(path)
        while i < len(path) - 2 and budget > 0 and not deadline():
            for j in self._shortcut_targets(len(path), i, events):
                if budget <= 0:
                    break
                if along[j] - along[i] < 1.05 * se2.distance(self.nodes[path[i]].pose, self.nodes[path[j]].pose,
                                                             self.opt.w_r):
                    continue  # already (nearly) straight: nothing to gain
                budget -= 1
                size = len(self.nodes)
                bound = self.nodes[path[j]].cost - 1e-12  # the new stretch must cost less than the old
                after = path[j + 1] if j + 1 < len(path) else None
                new = self.connect(path[i], self.nodes[path[j]].pose, after, bound)
                if new is None and self.opt.level_landing:
                    new = self._connect_level(path[i], path[j], after, bound)
                if new is not None and self.nodes[new[-1]].cost < bound:
                    path = path[:i + 1] + self._splice(new, path[j]) + path[j + 1:]
                    along, events = self._path_profile(path)
                    break
                self._truncate(size)  # a failed or dearer try leaves no trace in the tree
            i += 1
        return path

    def _path_profile(self, path: List[int]) -> Tuple[np.ndarray, List[int]]:
        """The path's length (3.9) up to each waypoint, and (with ``shortcut_events``) its contact
        events: the waypoints where the contact count changes (a touch-down, a lift-off)."""
        along = np.cumsum([0.0] + [se2.distance(self.nodes[a].pose, self.nodes[b].pose, self.opt.w_r)
                                   for a, b in zip(path, path[1:])])
        if not self.opt.shortcut_events:
            return along, []
        counts = [self._contact_count(k) for k in path]
        return along, [k for k in range(1, len(path)) if counts[k] != counts[k - 1]]

    @staticmethod
    def _shortcut_targets(n: int, i: int, events: Sequence[int]) -> List[int]:
        """Later waypoints of an n-waypoint path to try from waypoint i: the last, then the
        contact events between (the latest first), then by halving the gap."""
        halving, j = [], n - 1
        while j > i + 1:
            halving.append(j)
            j = i + 1 + (j - i - 1) // 2
        later = [k for k in reversed(events) if i + 1 < k < n - 1 and k not in halving]
        return halving[:1] + later + halving[1:]

    def _contact_count(self, i: int) -> int:
        """The number of environment contacts at node i's pose."""
        return len(self.mech.state(self.nodes[i].pose).env)

    def _connect_level(self, a: int, b: int, after: Optional[int], max_cost: float) -> Optional[List[int]]:
        """A shortcut from node a in the air onto node b at rest whose angle is within
        ``level_landing`` of a's: one cable cannot turn the object in the air, and a pose that
        rests "level" can be a little off level (a corner within the contact margin), or b is the
        first waypoint of a tipping from a level rest. Land on b turned about its deepest contact
        to a's angle, then turn about that contact onto b."""
        qa, qb = self.nodes[a].pose, self.nodes[b].pose
        turn = se2.angle_difference(qa[2], qb[2])
        st_b = self.mech.state(qb)
        if self.mech.state(qa).env or not st_b.env or turn == 0.0 or abs(turn) > self.opt.level_landing:
            return None
        pivot = qb[:2] + se2.rotation(qb[2]) @ max(st_b.env, key=lambda c: c.depth).point
        landing = np.array([*(pivot + se2.rotation(turn) @ (qb[:2] - pivot)), qa[2]])
        size = len(self.nodes)
        first = self.connect(a, landing, None, max_cost)
        rest = first and self.connect(first[-1], qb, after, max_cost)
        if not rest:
            self._truncate(size)
            return None
        return first + rest

    def connect(self, a: int, target, after: Optional[int], max_cost: float = math.inf) -> Optional[List[int]]:
        """Nodes of a direct extension from node a that lands exactly on pose target at a cost
        below ``max_cost``, or None (on the goal itself: within _GOAL_LANDING_TOL).

        The drones at the landing may not jump to those of the next edge (from target to node
        ``after``); without ``after`` (the path's end) they must allow the target's static hold
        within that bound. The extension's travel is not capped by max_extension: the target and
        the cost bound end it."""
        st = self.mech.state(self.nodes[a].pose)
        v_d = self.steer(st.q, target)
        if self.twist_norm(v_d) * self.opt.vb_time < 1e-9:
            return None  # the object is there already (an angle of pi and one of -pi): no motion to land with
        prev_att, prev_drones = self._edge_state(self.nodes[a], len(st.att))
        if not self._straight_free(st, v_d, stop=_QUICK_PROBES):
            return None  # the same motion for every mode: it touches or overlaps on the way
        free = False  # the motion's geometry checked
        admitted = mc.modes_admitting(st, v_d)
        for env_modes in self.env_mode_list(st):
            if not all(m in ok for m, ok in zip(env_modes, admitted)):
                continue  # b is not straight along this mode's manifold
            v_o = self.mech.solve_velocity(st, env_modes, v_d)
            if v_o is None or self.twist_norm(v_o - v_d) > 1e-9:
                continue
            first = self.forces_for(st, env_modes, prev_att, prev_drones, previous_pose=self.edge_pose(self.nodes[a]))
            if not self.opt.quasi_dynamic:
                if first is None:
                    continue  # not even the first step can be held
                q1 = se2.integrate(st.q, v_o, min(self.opt.vb_time, self._step_time(v_o)))
                if self.check_validity(q1) is None:
                    return None  # the same first pose for every mode, and no equilibrium there
            if not free:
                free = self._straight_free(st, v_d, start=_QUICK_PROBES)
                if not free:
                    return None  # the same motion for every mode: it touches or overlaps on the way
            size = len(self.nodes)
            added = self.extend_along(a, st, env_modes, v_o, target, "full", allow_duplicate=True,
                                      first=first, max_cost=max_cost, reach=math.inf,
                                      even=self.opt.even_steps, exact=True)
            ok = added and se2.distance(self.nodes[added[-1]].pose, target, self.opt.w_r) < \
                (_GOAL_LANDING_TOL if np.array_equal(target, self.goal) else 1e-9)
            if ok:
                end = self.nodes[added[-1]]
                landing, landing_pose = end.drones.positions, self.edge_pose(end)
                if after is not None:
                    ok = self.mech.flight_ok(landing, self.nodes[after].drones.positions, self.opt.max_drone_jump,
                                             landing_pose, end.pose)
                else:  # the goal: its static hold must follow from the new drones
                    ok = self.mech.end_hold(self.mech.state(target), end.modes, landing, landing_pose,
                                            self.opt.max_drone_jump) is not None
            if ok:
                return added
            self._truncate(size)
        return None

    def _straight_free(self, st: PoseState, v, start: int = 0, stop: Optional[int] = None) -> bool:
        """Whether the motion st.q exp(t v), 0 < t < vb_time, probed every ``collision_substep``
        in the order of _coarse_to_fine (its probes start to stop), stays in the bounds,
        within max_penetration and touches no contact that st does not have. A motion that fails
        this cannot land on its end: the extension would stop at the overlap or the contact event."""
        k = int(math.ceil(self.twist_norm(v) * self.opt.vb_time / self.opt.collision_substep))
        for i in _coarse_to_fine(k)[start:stop]:
            q = se2.integrate(st.q, v, self.opt.vb_time * i / k)
            if not self.in_bounds(q):
                return False
            cs = self.mech.detector.detect(q)
            if cs.max_depth > self.sc.max_penetration or _touches_new(st, q, cs):
                return False
        return True

    def _splice(self, added: List[int], b: int) -> List[int]:
        """Replace the new end node (same pose as b) by b itself, re-parented onto the new stretch."""
        end = self.nodes[added[-1]]
        nb = self.nodes[b]
        nb.parent = end.parent
        self._in_contact -= self._moves_in_contact(nb)
        nb.modes, nb.drones, nb.forces, nb.motion = end.modes, end.drones, end.forces, end.motion
        self._in_contact += self._moves_in_contact(nb)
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


def _coarse_to_fine(k: int) -> List[int]:
    """1 .. k-1, the last first (a shortcut onto a resting pose touches down just before it), then
    by halving: k/2, then k/4 and 3k/4, and so on."""
    order, seen, step = ([k - 1], {k - 1}, k) if k > 1 else ([], set(), k)
    while step > 1:
        step = (step + 1) // 2
        for i in range(step, k, step):
            if i not in seen:
                seen.add(i)
                order.append(i)
    return order
