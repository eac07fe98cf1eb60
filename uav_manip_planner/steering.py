"""How the default planner moves the object in one extension (the report's 6.1, 6.4, 6.5).

Mixed into manifold_planner.ManifoldRRT: the methods use its tree (``nodes``, ``add_node``,
``_fails``), its mechanics (``mech``) and its mode choice (``env_mode_list``, ``forces_for``).

- Extension to the manifold (6.1). From the nearest node, each environment
  mode that gives a motion extends the tree step by step along that mode,
  re-aiming at the sample after every step, until the velocity problem gives
  v_o = 0 (the projection of the sample onto the mode's manifold is reached),
  the contact set changes (a contact appears, or a non-separating one is
  lost: also inside a step, where a slide runs off the end of its surface),
  a limit is hit (forces, drones, overlap, drone jump), the sample is
  reached, or ``max_extension`` (towards the goal: ``goal_extension``) has
  been travelled. Every step adds a node
  (waypoints ``step`` apart in the metric (3.9), ``translation_step`` apart
  where the object does not turn) and every step's motion is checked for
  overlap at ``collision_substep`` intervals and at the poses the checker
  tests of it (``SWEEP_STEPS``).
- Smooth drone motion (6.4). The attachment modes of the previous edge are
  tried first (no strained/loose flicker where a steady choice exists), a
  loose drone keeps its position, and no drone moves more than
  ``max_drone_jump`` between consecutive waypoints. Where a new motion needs
  the drones elsewhere (tipped over, the cable must pull the other way),
  transfer waypoints hold the object still while the drones move there
  (``transfer``).
- Static-aware steering. Besides the direct velocity to the sample, its
  translational part (omega = 0) is tried: a square that one cable can hold
  only level is then carried level instead of being turned into poses no
  cable can hold (square_with_single_drone 5). Towards a random sample
  higher than the node, straight up to its height too (``lift_steer``): a
  load with a wall or a block on its way is lifted clear first.
- Use of the world. Where an extension follows only its few closest motions
  (towards the goal) and none of them keeps an environment contact, the
  closest motion that does (a pivot, a slide) replaces the last of them
  (``contact_motion``): a square free to be lifted is still tipped on the
  table (square_on_surface 2). Where that motion slides, a sticking one (a
  fixed contact) at most 1 + ``stick_preference`` times as far from the
  wanted motion is taken instead: the square is tipped on a corner that
  holds, not one that slides, and the drones pull less. Likewise a slide
  whose twist is within ``stick_merge`` of a sticking motion's (a contact
  creeping at about the velocity margin) is one motion with it, led by the
  sticking mode.
- Quasi-dynamic option (6.5, ``quasi_dynamic``). Where no static forces hold
  the object at a step, the forces whose unbalanced wrench moves it
  (M v_o / h = G lambda + F_e, ``quasi_dynamic_step``); that step lasts at
  most ``qd_time_step`` and its end pose needs no static equilibrium.
"""
from __future__ import annotations

import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import se2
from . import mechanics as mc
from .mechanics import Modes, PoseState
from .planner import Node

_MERGE_TWIST = 1e-7
_SAME_CONTACT = 0.02
_TOUCH = 1e-5
_SUPPORT_GAP = 0.005
"""m: how far a contact a step keeps may be from what supports it, at the step's probes and at the
checker's poses of it: the detector's margin (check.CONTACT_GAP, 1 cm, is the checker's). Measured
with 7 and 9 mm too (docs/decisions.md, "A contact lost inside a step ends the step")."""
_GRAZE = 2e-4
"""m: how deep a step may overlap, between its probes, a shape it does not start on (its contact tolerance,
max_penetration, is for the shapes it touches): a graze the probes missed is no contact of the plan."""
_EVENT_BISECTIONS = 12  # halvings of a probe interval that finds a contact event
#: m: a motion stops before a pose where a new contact puts a corner of the object this close to a corner
#: of the environment (Steering._meets_on_corners): knife edge on knife edge, which way it goes on is a
#: matter of millimetres the drones do not have (a beam's corner skimmed 0.3 mm over a platform's and
#: snagged on it in flight).
KNIFE_EDGE = 1e-3
#: Into how many equal parts the checker cuts the object's motion from one waypoint to the next to test
#: its overlap (check.SUBSTEPS): the planner tests those poses too (Steering._scan).
SWEEP_STEPS = 8


class Steering:
    """One extension of the tree: steering, motion along a mode, contact events, transfers."""

    def transfer(self, i_node: int, st: PoseState, target) -> Optional[List[int]]:
        """Smooth drone motion (6.4) while the object rests: waypoints at node i_node's pose that move
        the drones from where they are to where the next motion needs them (``target``: modes,
        lambda, drones, _), never more than max_drone_jump at a time.

        The object is held motionless: environment contacts fixed (separate where the next motion
        separates). The first hold keeps the pulling cables pointing at their drones
        (solve_forces_towards). Then (1) drones on slack cables fly straight to their next
        positions (a segment between two points within cable length of the attachment stays
        within it), and (2) the forces move linearly to the target's, which satisfy the fixed cones
        too: convex combinations keep the equilibrium, the cones, the thrust and tilt limits, and a
        cable whose force only grows or shrinks keeps its direction, so its drone stays put.
        Drone positions are checked at every waypoint."""
        modes_b, lam_b, ds_b, _ = target
        _, prev = self._edge_state(self.nodes[i_node], len(st.att))
        prev_modes = self.nodes[i_node].modes
        if prev is None:
            return None
        n_env, n_att = len(st.env), len(st.att)
        prev_att = prev_modes[len(prev_modes) - n_att:]
        env = tuple("separate" if m == "separate" else "fixed" for m in modes_b[:n_env])
        hold_a = env + tuple(prev_att)
        q = st.q
        attach = [q[:2] + se2.rotation(q[2]) @ c.point for c in st.att]
        dirs = np.array([(p - a) / max(1e-12, np.linalg.norm(p - a)) for p, a in zip(prev, attach)])
        lam_a = self.mech.solve_forces_towards(st, hold_a, dirs)
        if lam_a is None:
            return None
        ds_a = self.mech.drones(st, hold_a, lam_a, prev)
        if not ds_a.valid or not self.mech.flight_ok(prev, ds_a.positions, self.opt.max_drone_jump,
                                                     self.edge_pose(self.nodes[i_node]), q):
            return None
        added: List[int] = []

        def push(modes, lam, ds) -> int:
            parent = added[-1] if added else i_node
            added.append(self.add_node(Node(q.copy(), parent, modes, ds, lam, self.nodes[parent].cost), True))
            return added[-1]

        def undo() -> None:
            self._truncate(len(self.nodes) - len(added))

        push(hold_a, lam_a, ds_a)
        # (1) slack cables: fly the drones to where the next motion needs them
        goal_pos = ds_a.positions.copy()
        for j in range(n_att):
            if prev_att[j] == "loose" and modes_b[n_env + j] == "strained":
                goal_pos[j] = ds_b.positions[j]
        n1 = int(math.ceil(mc.drone_jump(ds_a.positions, goal_pos) / self.opt.max_drone_jump))
        last = ds_a
        for k in range(1, n1 + 1):
            pos = ds_a.positions + (goal_pos - ds_a.positions) * (k / n1)
            ds = self.mech.drones(st, hold_a, lam_a, pos)
            if not ds.valid or not np.allclose(ds.positions, pos) or \
                    not self.mech.flight_ok(last.positions, pos, qa=q, qb=q):
                undo()
                return None
            push(hold_a, lam_a, ds)
            last = ds
        # (2) forces from the hold to the next motion's, bisecting steps to bound the jumps
        hold_b = env + tuple("strained" if "strained" in (prev_att[j], modes_b[n_env + j]) else "loose"
                             for j in range(n_att))
        s = 0.0
        while not self.mech.flight_ok(last.positions, ds_b.positions, self.opt.max_drone_jump, q, q):
            if len(added) > 60:
                undo()
                return None
            hi = 1.0
            for _ in range(30):
                lam = (1.0 - hi) * lam_a + hi * lam_b
                ds = self.mech.drones(st, hold_b, lam, last.positions)
                if ds.valid and self.mech.flight_ok(last.positions, ds.positions, self.opt.max_drone_jump, q, q):
                    break
                hi = s + 0.5 * (hi - s)
            else:
                undo()
                return None
            if hi - s < 1e-6:
                undo()
                return None
            s = hi
            push(hold_b, lam, ds)
            last = ds
        return added

    @staticmethod
    def _edge_state(node: Node, n_att: int):
        """Attachment modes and drone positions of the edge into node (None at the root)."""
        if node.modes is None:
            return None, None
        return node.modes[len(node.modes) - n_att:], node.drones.positions

    # ---------------------------------------------------------------- extension (6.1)
    def steer(self, q, target, kind: str = "full") -> np.ndarray:
        """The wanted body twist towards target: all of it ("full"), its translation (omega = 0,
        "translation"), or straight up to the target's height ("lift", in the body frame)."""
        if kind == "lift":
            up = se2.rotation(q[2]).T @ np.array([0.0, max(0.0, target[1] - q[1])])
            return np.array([up[0], up[1], 0.0]) / self.opt.vb_time
        v = se2.body_velocity(q, target, self.opt.vb_time)
        if kind == "translation":
            v = np.array([v[0], v[1], 0.0])
        return v

    def extend(self, i_near: int, q_rand, deadline: Optional[Callable[[], bool]] = None,
               exact: bool = False) -> List[int]:
        """Extend node i_near towards q_rand along the motions closest to the wanted one (at most
        motions_to_try of them); ``exact`` as in :meth:`extend_along`, and a pose the tree already
        has is added again (a landing's path, not the search's exploration)."""
        near = self.nodes[i_near]
        st = self.mech.state(near.pose)
        added: List[int] = []
        if np.array_equal(q_rand, self.goal):
            self._goal_tried.add(i_near)
        steers = ["full", "translation"] if self.opt.translation_steer else ["full"]
        if self.opt.lift_steer and not self.sc.require_contact and not np.array_equal(q_rand, self.goal) and \
                q_rand[1] > near.pose[1] + self.opt.step:
            steers.append("lift")  # lifted clear first, of what may be in the way
        # [distance to the wanted motion, v_o, steer kind, [env modes], {env modes: their own v_o}]
        groups: List[list] = []
        for kind in steers:
            v_d = self.steer(near.pose, q_rand, kind)
            if abs(v_d).max() < self.opt.velocity_threshold:
                continue
            for env_modes in self.env_mode_list(st):
                v_o = self.mech.solve_velocity(st, env_modes, v_d)
                if v_o is None or abs(v_o).max() < self.opt.velocity_threshold:
                    continue
                same = next((g for g in groups if abs(v_o - g[1]).max() < _MERGE_TWIST), None)
                lead = False
                if same is None and self.opt.stick_merge > 0:
                    same, lead = self._creeping(groups, v_o, env_modes, self.twist_norm(v_o - v_d))
                if same is not None:  # the same motion; its forces may differ
                    same[3].insert(0 if lead else len(same[3]), env_modes)
                    same[4][env_modes] = v_o
                else:
                    groups.append([self.twist_norm(v_o - v_d), v_o, kind, [env_modes], {env_modes: v_o}])
        # the motions closest to the wanted one first; at most modes_per_extension of them
        groups.sort(key=lambda g: g[0])
        limit = self.motions_to_try(q_rand)
        if self.opt.contact_motion and st.env:
            self._keep_contact_motion(groups, limit, self.opt.stick_preference)
        prev_att, prev_drones = self._edge_state(near, len(st.att))
        extended = 0
        for _, _, kind, mode_list, twists in groups:
            if extended >= limit or (deadline is not None and deadline()):
                break
            for env_modes in mode_list:
                first = self.forces_for(st, env_modes, prev_att, prev_drones, allow_jump=True,
                                        previous_pose=self.edge_pose(near))
                if first is None and not self.opt.quasi_dynamic:
                    continue
                new = self.extend_along(i_near, st, env_modes, twists[env_modes], q_rand, kind, deadline,
                                        allow_duplicate=exact, first=first, exact=exact)
                added += new
                extended += bool(new)
                break
        if not added:
            self._fails[i_near] += 1
        else:
            self._fails[i_near] = 0
        return added

    def _creeping(self, groups: list, v_o, env_modes, distance: float) -> Tuple[Optional[list], bool]:
        """(the motion that a new one is the same as but for a contact that slides at about the
        velocity margin, whether the new one leads it): twists within ``stick_merge``, one
        sticking (a fixed contact, none sliding), the other sliding; (None, False) when there is
        none. A sticking newcomer leads, and its twist becomes the motion's: a contact that
        creeps costs the drones the friction, one that holds does not."""
        g = next((g for g in groups if abs(v_o - g[1]).max() < self.opt.stick_merge), None)
        if g is not None and _sticks(env_modes) and all(_slides(e) for e in g[3]):
            g[0], g[1] = distance, v_o
            return g, True
        if g is not None and _slides(env_modes) and _any_sticks(g[3]):
            return g, False
        return None, False

    @staticmethod
    def _keep_contact_motion(groups: list, limit: int, stick_preference: float = 0.0) -> None:
        """Move the closest motion that keeps an environment contact (pivot, slide) into the first
        ``limit`` when none of them does: a greedy extension then uses the world, not only the air.
        When that motion slides, the closest one that sticks instead (a fixed contact, none
        sliding) is taken if it is at most (1 + stick_preference) times as far from the wanted
        motion: friction that holds costs the drones less than friction that is overcome."""
        def keeps(g):
            return any(any(m != "separate" for m in e) for e in g[3])

        if not groups or any(keeps(g) for g in groups[:limit]):
            return
        k = next((i for i, g in enumerate(groups) if keeps(g)), None)
        if k is None:
            return
        if stick_preference > 0 and not _any_sticks(groups[k][3]):
            k = next((i for i in range(k + 1, len(groups)) if _any_sticks(groups[i][3]) and
                      groups[i][0] <= (1.0 + stick_preference) * groups[k][0]), k)
        groups.insert(max(0, limit - 1), groups.pop(k))

    def extend_along(self, i_from: int, st: PoseState, env_modes: Tuple[str, ...], v_o, target,
                     kind: str, deadline=None, allow_duplicate: bool = False,
                     first=None, max_cost: float = math.inf, reach: Optional[float] = None,
                     even: bool = False, exact: bool = False) -> List[int]:
        """Follow one environment mode from node i_from towards target; return the nodes added.

        ``first``: the forces already found for the first step (modes, lambda, drones). The
        extension stops before a node whose cost would reach ``max_cost``, and after ``reach`` of
        travel (default: goal_extension towards the goal, max_extension elsewhere). ``even``:
        steps of equal length, at most a step each, onto the target (a shortcut's landing).
        ``exact``: the extension goes on to the target (a shortcut's, or the goal itself) where the
        search would stop on the way, within the goal radius or in the air where the tree already
        is."""
        added: List[int] = []
        parent = i_from
        prev_att, prev_drones = self._edge_state(self.nodes[i_from], len(st.att))
        prev_pose = self.edge_pose(self.nodes[i_from])  # where the prev_drones hold the object
        travelled = 0.0
        to_goal = np.array_equal(target, self.goal)
        if reach is None:
            reach = self.opt.goal_extension if to_goal else self.opt.max_extension
        size0 = len(self.nodes)
        last_v = None  # the twist of the last step taken
        while travelled < reach:
            if deadline is not None and deadline():
                break
            if added:
                v_d = self.steer(st.q, target, kind)
                v_o = self.mech.solve_velocity(st, env_modes, v_d)
                if v_o is None or abs(v_o).max() < self.opt.velocity_threshold:
                    break  # v_o = 0: the manifold's closest point to the target
            chosen = first if first is not None and not added else \
                self.forces_for(st, env_modes, prev_att, prev_drones, previous_pose=prev_pose)
            motion = None
            if chosen is None and self.opt.quasi_dynamic:
                chosen, motion = self.quasi_dynamic_step(st, env_modes, target, kind, prev_att,
                                                         prev_drones, prev_pose)
                v_o = motion[0] if motion is not None else v_o
            if chosen is None:
                if last_v is not None and self.nodes[added[-1]].motion is None:
                    # this pose cannot be held: reach the next contact event from the last one
                    added += self._land(added[-1], last_v)
                break
            if chosen[3]:  # the drones must move first: transfer waypoints at this pose
                moved = self.transfer(parent, st, chosen)
                if moved is None:
                    break
                added += moved
                parent = moved[-1]
                prev_drones, prev_pose = self.nodes[parent].drones.positions, st.q
            modes, lam, ds, _ = chosen
            length = self.twist_norm(v_o)
            if even and motion is None:  # equal steps onto the target: no sliver of a last step
                dt = self.opt.vb_time / max(1, math.ceil(self.opt.vb_time / self._step_time(v_o) - 1e-9))
            else:
                dt = min(self.opt.vb_time if motion is None else motion[1], self._step_time(v_o))
            event, clear = self._scan(st, v_o, dt, env_modes)
            if not clear:
                break
            if event is not None:
                dt = event  # stop on the pose where the contact set changes (6.1)
            q_new = se2.integrate(st.q, v_o, dt)
            new_state = self.check_validity(q_new) if motion is None else self.check_pose(q_new)
            if new_state is None or self._meets_on_corners(st, new_state):
                break
            last_v = v_o
            step_len = length * dt
            cost = self.nodes[parent].cost + self.edge_cost(step_len, ds.thrusts)
            if cost >= max_cost:
                break
            idx = self.add_node(Node(q_new, parent, modes, ds, lam, cost, motion), allow_duplicate)
            if idx is None:
                break
            added.append(idx)
            travelled += step_len
            parent, prev_att, prev_drones, prev_pose = idx, modes[len(env_modes):], ds.positions, st.q
            if event is not None:
                break  # a contact appeared: the next expansion picks the new modes
            if dt >= self.opt.vb_time - 1e-12 or se2.distance(q_new, target, self.opt.w_r) < 1e-9:
                break  # reached the target
            if not exact and se2.distance(q_new, self.goal, self.opt.w_r) < self.goal_radius and self.can_hold(idx):
                break  # a goal: the run loop takes it
            if to_goal and not exact and self.opt.goal_cover_radius > 0 and not new_state.env and \
                    self._covered(q_new, size0, i_from):
                break  # in the air where the tree already is: its own goal extensions were tried
            env_modes = _carry_modes(st, env_modes, new_state)
            if env_modes is None:
                break  # the contact set changed
            st = new_state
        return added

    def _step_time(self, v) -> float:
        """The time of one waypoint step along twist v: ``step`` of the metric (3.9), or
        ``translation_step`` where v does not turn the object (|omega| below 1e-6 rad per
        vb_time: the velocity problem's round-off)."""
        length = self.twist_norm(v)
        if self.opt.translation_step > 0 and abs(v[2]) < 1e-6:
            return self.opt.translation_step / length
        return self.opt.step / length

    def _covered(self, q, size: int, skip: int) -> bool:
        """Whether one of the first ``size`` nodes, other than ``skip``, is within goal_cover_radius
        of q."""
        d = se2.distances(self.poses[:size], q, self.opt.w_r)
        d[skip] = np.inf
        return bool(np.min(d) < self.opt.goal_cover_radius)

    def quasi_dynamic_step(self, st: PoseState, env_modes: Tuple[str, ...], target, kind: str,
                           previous_att: Optional[Modes], previous_drones: Optional[np.ndarray],
                           previous_pose=None):
        """The quasi-dynamic option (6.5) where no static forces hold the object: the forces whose
        unbalanced wrench moves it towards target within one time step h (mechanics
        .solve_quasi_dynamic), attachment modes by preference, drones valid and within
        max_drone_jump. Returns ((modes, lambda, drones, False), (v_o, h)) or (None, None). The wanted twist
        covers at most one ``step`` in the time step."""
        h = self.opt.qd_time_step
        v_d = self.steer(st.q, target, kind)
        norm = self.twist_norm(v_d)
        if norm < self.opt.velocity_threshold:
            return None, None
        v_d = v_d * min(1.0, self.opt.step / norm) / h
        for att in self.mech.attachment_candidates(st, tuple(env_modes), previous_att):
            modes = tuple(env_modes) + att
            sol = self.mech.solve_quasi_dynamic(st, modes, v_d, h)
            if sol is None or abs(sol[0]).max() * h < self.opt.velocity_threshold:
                continue
            ds = self.mech.drones(st, modes, sol[1], previous_drones)
            if not ds.valid or (previous_drones is not None and
                                not self.mech.flight_ok(previous_drones, ds.positions, self.opt.max_drone_jump,
                                                        previous_pose, st.q)):
                continue
            return (modes, sol[1], ds, False), (sol[0], h)
        return None, None

    def _scan(self, st: PoseState, v, dt_max: float,
              env_modes: Optional[Sequence[str]] = None) -> Tuple[Optional[float], bool]:
        """Walk the motion st.q exp(t v), 0 < t <= dt_max, every ``collision_substep``: returns
        (the earliest time the contact set changes, by bisection, or None; whether the motion up
        to then stays within max_penetration, at the probes and at the poses the checker tests of
        the edge that ends there: SWEEP_STEPS equal parts of it, check.SUBSTEPS; at those poses a
        shape the motion does not start on within _GRAZE: a corner grazed between two probes is a
        contact no waypoint has, and flown, the object catches on it; and the kept contacts
        supported there too). The contact set changes where a new environment contact touches,
        or where one of st's contacts that ``env_modes`` keep (not separate) loses its support
        (:meth:`_supported`): a box dragged over a block's edge loses it there, not at the step's
        end."""
        keep = [] if env_modes is None else [c for c, m in zip(st.env, env_modes) if m != "separate"]

        def probe(t: float):
            q = se2.integrate(st.q, v, t)
            cs = self.mech.detector.detect(q)
            changed = _touches_new(st, q, cs) or any(not self._supported(c, st.q, q) for c in keep)
            return changed, cs.max_depth

        def swept(end: float) -> bool:  # the checker's poses of the edge from st.q to the pose at end
            depths = self.mech.detector.shape_depths
            touched = set(depths(st.q))  # the shapes within the contact margin at st
            pen = self.sc.max_penetration
            for i in range(1, SWEEP_STEPS):
                q = se2.integrate(st.q, v, end * i / SWEEP_STEPS)
                for idx, d in depths(q).items():
                    if d > (pen if idx in touched else _GRAZE):
                        return False
                if not all(self._supported(c, st.q, q) for c in keep):
                    return False
            return True
        k = max(1, int(math.ceil(self.twist_norm(v) * dt_max / self.opt.collision_substep)))
        lo = 0.0
        for i in range(1, k + 1):
            hi = dt_max * i / k
            new, depth = probe(hi)
            if new:
                for _ in range(_EVENT_BISECTIONS):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if probe(mid)[0] else (mid, hi)
                return hi, probe(hi)[1] <= self.sc.max_penetration and swept(hi)
            if depth > self.sc.max_penetration:
                return None, False
            lo = hi
        return None, swept(dt_max)

    def _supported(self, c, q0, q) -> bool:
        """Whether contact c of the pose q0 is still there at pose q: its point of the object is on an
        environment shape (a corner sliding on a table), or its point in the world at q0 is on the
        object (a block's corner under the object's face), within _SUPPORT_GAP (Euclidean, also past
        a corner): the checker's test of an edge's inner poses (check._check_support), stricter."""
        bodies = self.mech.bodies
        px, py = float(c.point[0]), float(c.point[1])
        cs, sn = math.cos(q[2]), math.sin(q[2])
        if bodies.env.within(q[0] + cs * px - sn * py, q[1] + sn * px + cs * py, _SUPPORT_GAP):
            return True
        c0, s0 = math.cos(q0[2]), math.sin(q0[2])
        dx, dy = q0[0] + c0 * px - s0 * py - q[0], q0[1] + s0 * px + c0 * py - q[1]
        return bodies.obj.within(cs * dx + sn * dy, -sn * dx + cs * dy, _SUPPORT_GAP)

    def _meets_on_corners(self, old: PoseState, new: PoseState) -> bool:
        """Whether a contact the new state has and the old one does not puts a corner of the object
        on a corner of the environment: both within KNIFE_EDGE of the contact's point, and each a
        convex corner of its whole (:func:`_free_corner`: not a vertex two abutting shapes share,
        nor one on another shape's face, where the two meet in a notch)."""
        bodies = self.mech.bodies
        for c in new.env:
            if any(_same_contact(o, old.q, c, new.q) for o in old.env):
                continue
            pw = new.q[:2] + se2.rotation(new.q[2]) @ c.point
            if _free_corner(bodies.obj, self.sc.obj.polygons, c.point) and \
                    _free_corner(bodies.env, [e.vertices for e in self.sc.environment], pw):
                return True
        return False

    def _land(self, i_node: int, v) -> List[int]:
        """From the parent of node i_node, which the drones cannot hold, go on with the same motion
        to the next contact event (at most ``land_reach`` steps), and keep that pose when the drones
        can hold it motionless. The edge is the one that led to i_node (forces at the parent)."""
        node = self.nodes[i_node]
        parent = self.nodes[node.parent]
        self._fails[i_node] = max(self._fails[i_node], self.opt.dead_after or 1)
        st = self.mech.state(parent.pose)
        dt_max = self.opt.land_reach * self.opt.step / self.twist_norm(v)
        dt, clear = self._scan(st, v, dt_max, node.modes[:len(st.env)])
        if dt is None or not clear:
            return []
        q = se2.integrate(st.q, v, dt)
        if not _contacts_follow(st, node.modes, q, self.sc.max_penetration):
            return []  # a contact the motion keeps has left its surface on the way (slid off its end)
        landed = self.check_validity(q)
        if landed is None or self._meets_on_corners(st, landed) or \
                self.mech.end_hold(landed, node.modes, node.drones.positions, parent.pose,
                                   self.opt.max_drone_jump) is None:
            return []
        length = self.twist_norm(v) * dt
        idx = self.add_node(Node(q, node.parent, node.modes, node.drones, node.forces,
                                 parent.cost + self.edge_cost(length, node.drones.thrusts), node.motion))
        return [] if idx is None else [idx]


def _free_corner(index, polygons, p) -> bool:
    """Whether point p is, within KNIFE_EDGE, a vertex of exactly one of the polygons (``index``: their
    bodies.ShapeIndex) and within KNIFE_EDGE of no other: a corner of their union that stands free."""
    near = index.near_indices(p[0] - KNIFE_EDGE, p[1] - KNIFE_EDGE, p[0] + KNIFE_EDGE, p[1] + KNIFE_EDGE)
    at = [i for i in near if float(np.hypot(*(polygons[i] - p).T).min()) <= KNIFE_EDGE]
    return len(at) == 1 and not any(index.planes[i].contains(p[0], p[1], KNIFE_EDGE) for i in near if i != at[0])


def _contacts_follow(st: PoseState, modes: Sequence[str], q, tolerance: float) -> bool:
    """Whether the motion from st to pose q moves each environment contact as its mode says, as
    check.check_plan asks of consecutive waypoints: a fixed one stays (1e-5), a sliding one moves
    along its surface (within ``tolerance`` of it) in its direction."""
    r0, r1 = se2.rotation(st.q[2]), se2.rotation(q[2])
    for c, m in zip(st.env, modes):
        if m not in ("fixed", "right-slide", "left-slide"):
            continue
        d = (np.asarray(q[:2]) + r1 @ c.point) - (st.q[:2] + r0 @ c.point)
        n = r0 @ c.normal
        along = d[0] * n[1] - d[1] * n[0]  # along the contact frame's x axis (n_y, -n_x)
        if m == "fixed":
            if math.hypot(d[0], d[1]) > 1e-5:
                return False
        elif abs(d @ n) > tolerance or (along if m == "right-slide" else -along) <= 0.0:
            return False
    return True


def _touches_new(st: PoseState, q, cs) -> bool:
    """Whether the contact set cs at pose q touches (gap below _TOUCH) a contact that state st
    does not have: a contact event of a motion from st."""
    return any(c.depth >= -_TOUCH and not any(_same_contact(o, st.q, c, q) for o in st.env)
               for c in cs.contacts)


def _slides(env_modes: Sequence[str]) -> bool:
    """Some environment contact slides."""
    return any(m in ("right-slide", "left-slide") for m in env_modes)


def _sticks(env_modes: Sequence[str]) -> bool:
    """Some environment contact is fixed and none slides."""
    return "fixed" in env_modes and not _slides(env_modes)


def _any_sticks(mode_list) -> bool:
    """Some of a motion's environment modes stick (:func:`_sticks`)."""
    return any(_sticks(e) for e in mode_list)


def _same_contact(a, qa, b, qb) -> bool:
    """Two contacts (body frame, at poses qa and qb) are the same contact: the same normal, and the
    same object point (a corner on a face, also where it passes from one shape to an abutting one)
    or the same world point on the same environment shape (a vertex of the environment on a face of
    the object)."""
    if a.normal @ b.normal < 0.99:
        return False
    if math.hypot(a.point[0] - b.point[0], a.point[1] - b.point[1]) < _SAME_CONTACT:
        return True
    if a.shape != b.shape:
        return False
    wa = qa[:2] + se2.rotation(qa[2]) @ a.point
    wb = qb[:2] + se2.rotation(qb[2]) @ b.point
    return bool(np.linalg.norm(wa - wb) < _SAME_CONTACT)


def _carry_modes(old: PoseState, modes: Tuple[str, ...], new: PoseState) -> Optional[Tuple[str, ...]]:
    """The modes for the new pose's contacts when the contact set is the same (contacts that were
    separating may have gone); None when a contact appeared or a non-separating one was lost."""
    out = []
    matched = set()
    for c_new in new.env:
        j = next((k for k, c in enumerate(old.env) if k not in matched and _same_contact(c, old.q, c_new, new.q)),
                 None)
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
