"""The default planner: the report's chapter 6 built on the contact-mode RRT.

- Extension to the manifold (6.1). From the nearest node, each environment
  mode that gives a motion extends the tree step by step along that mode,
  re-aiming at the sample after every step, until the velocity problem gives
  v_o = 0 (the projection of the sample onto the mode's manifold is reached),
  the contact set changes (a contact appears, or a non-separating one is
  lost), a limit is hit (forces, drones, overlap, drone jump), the sample is
  reached, or ``max_extension`` (towards the goal: ``goal_extension``) has
  been travelled. Every step adds a node
  (waypoints ``step`` apart in the metric (3.9), ``translation_step`` apart
  where the object does not turn) and every step's motion is checked for
  overlap at ``collision_substep`` intervals.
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
  later waypoint, every new waypoint valid, and costs less. An effort pass
  (``lighten``) then gives each edge of the path the forces of least thrust
  that fit (the environment carries what it can), keeping poses and
  environment modes.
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
- Resting samples (better sampling). A random sample is lowered onto the
  environment with probability ``contact_samples`` (always where the
  variant requires contact): the pose at the sampled x and angle that rests
  on what is below it. Uniform samples are mostly in the air, where one or
  two cables cannot hold a turned object; resting ones pull the tree
  towards poses the world holds, and the rest in the air lead it over
  obstacles.
- Goal from the contact events. Once a path is found, the contact events of
  the tree near the goal (``event_radius`` goal radii) that cost less than
  the path are extended towards the goal, the closest first, and so are the
  events these extensions end on (at most ``event_goals`` extensions); the
  path becomes the cheapest to any goal node.
- Goal connection. After each extension towards a sample, the new node
  closest to the goal (angle weighted twice, ``goal_w_r``) is extended
  towards the goal. Such an extension stops
  where it comes, in the air, within ``goal_cover_radius`` of a node the tree
  already had: that node's goal extensions have been tried, and in free space
  the same carry would only be flown again.
- Dead ends. A node whose expansions failed ``dead_after`` times in a row is
  no longer chosen as nearest.
- No second way to the same place. A new node within ``merge_radius`` of a
  node that costs no more, is not a dead end and has its drones within
  ``max_drone_jump`` of the new node's is not added: the tree is there
  already, as cheaply, and a path through the dearer twin would go somewhere
  and come back (a square pivoted up and back down on the bump's edge).
"""
from __future__ import annotations

import heapq
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import se2
from . import mechanics as mc
from .mechanics import Modes, PoseState
from .planner import RRT, Node, dijkstra_path

_MERGE_TWIST = 1e-7
_SAME_CONTACT = 0.02
_TOUCH = 1e-5
_QUICK_PROBES = 3  # motion probes of a shortcut attempt before its first step is checked
_EVENT_BISECTIONS = 12  # halvings of a probe interval that finds a contact event


class ManifoldRRT(RRT):
    """Contact-mode RRT with extension to the manifold, pruned modes, costs, smoothing and shortcuts."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._fails: List[int] = [0]
        self._goal_tried = set()  # nodes already extended towards the goal
        w = self.sc.obj.mass + sum(d.mass for d in self.sc.drones)
        self._weight = max(1e-9, w * self.sc.gravity)

    # ---------------------------------------------------------------- tree bookkeeping
    def add_node(self, node: Node, allow_duplicate: bool = False) -> Optional[int]:
        """As the report's tree, and (``merge_radius``) not a node within merge_radius of a twin
        (``_twin``): the tree reaches that place already, as cheaply."""
        if not allow_duplicate and self.opt.merge_radius > 0 and self.nodes:
            near = np.flatnonzero(se2.distances(self.poses, node.pose, self.opt.w_r) < self.opt.merge_radius)
            if any(self._twin(i, node) for i in near):
                return None
        idx = super().add_node(node, allow_duplicate)
        if idx is not None:
            self._fails.append(0)
        return idx

    def _twin(self, i: int, node: Node) -> bool:
        """Whether node i, near the new node, stands for it: it costs no more, is not a dead end,
        and its drones are within max_drone_jump of the new node's (a drone placement one
        waypoint's move apart, not the other side of the object)."""
        other = self.nodes[i]
        if other.cost > node.cost or (self.opt.dead_after and self._fails[i] >= self.opt.dead_after):
            return False
        if other.drones is None or node.drones is None:
            return True
        return mc.drone_jump(other.drones.positions, node.drones.positions) <= self.opt.max_drone_jump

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
        effort = mc.total_thrust(thrusts) / self._weight
        return length * (1.0 + self.opt.effort_weight * effort)

    def sample(self) -> np.ndarray:
        """The first sample is the goal (a direct attempt first), then as the report's planner, but
        a sample that is not the goal is lowered onto the environment with probability
        ``contact_samples`` (contacts.ContactDetector.rest_height): a resting pose at the sampled
        x and angle."""
        if self.opt.goal_first and self.stats.sampled_nodes == 0:
            return self.goal.copy()
        q = super().sample()
        share = 1.0 if self.sc.require_contact else self.opt.contact_samples  # where every node touches
        if share > 0 and not np.array_equal(q, self.goal) and self.rng.random() < share:
            y = self.mech.detector.rest_height(q[0], q[2])
            if y is not None and self.in_bounds((q[0], y)):
                q[1] = y
        return q

    def expand(self, q_rand, deadline) -> List[int]:
        """Extend towards the sample; then, from the new node closest to the goal, towards the goal,
        again from the new closest node while that gets closer (at most goal_connect rounds): every
        iteration's progress is also pursued greedily, across contact changes."""
        added = super().expand(q_rand, deadline)
        best_d = math.inf
        for _ in range(self.opt.goal_connect):
            if not added or (deadline is not None and deadline()):
                break
            best = min(added, key=lambda i: self.goal_distance(self.nodes[i].pose))
            d = self.goal_distance(self.nodes[best].pose)
            if d >= best_d - 1e-9 or (d < self.goal_radius and self.can_hold(best)):
                break
            best_d = d
            new = self.extend(best, self.goal, deadline)
            added += new
            if not new:
                break
        return added

    def goal_distance(self, q) -> float:
        """(3.9) to the goal with the angle weighted by ``goal_w_r``: how the goal connection picks
        the node it extends and judges its progress (w_r when unset)."""
        return se2.distance(q, self.goal, self._goal_weight)

    @property
    def _goal_weight(self) -> float:
        return self.opt.w_r if self.opt.goal_w_r is None else self.opt.goal_w_r

    def motions_to_try(self, q_rand) -> int:
        """How many distinct motions one extension follows: towards the goal only the best few
        (greedy), towards a random sample every one (exploration)."""
        if np.array_equal(q_rand, self.goal):
            return self.opt.goal_motions
        return self.opt.modes_per_extension

    # ---------------------------------------------------------------- modes
    def env_mode_list(self, st: PoseState) -> List[Tuple[str, ...]]:
        """The environment modes that admit a motion at the state (mechanics.Mechanics.motion_modes:
        from the contact velocity arrangement, not all 4^n combinations), in the report's order."""
        return self.mech.motion_modes(st)

    def forces_for(self, st: PoseState, env_modes: Tuple[str, ...], previous_att: Optional[Modes],
                   previous_drones: Optional[np.ndarray], allow_jump: bool = False):
        """The first attachment modes (by preference) whose forces and drones are valid and whose
        drones stay within max_drone_jump of the previous ones: (modes, lambda, drones, jumps).
        With allow_jump, a valid choice that jumps is returned (jumps True) when none stays close."""
        jumping = None
        for att in self.mech.attachment_candidates(st, tuple(env_modes), previous_att):
            if self.out_of_time():
                break
            modes = tuple(env_modes) + att
            held = self.mech.hold_forces(st, modes, previous_drones)
            if held is None:
                continue
            lam, ds = held
            if not ds.valid:
                continue
            if previous_drones is not None and not self.mech.flight_ok(previous_drones, ds.positions,
                                                                      self.opt.max_drone_jump):
                jumping = jumping or (modes, lam, ds, True)
                continue
            return modes, lam, ds, False
        return jumping if allow_jump else None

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
        if not ds_a.valid or not self.mech.flight_ok(prev, ds_a.positions, self.opt.max_drone_jump):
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
            if not ds.valid or not np.allclose(ds.positions, pos) or not self.mech.flight_ok(last.positions, pos):
                undo()
                return None
            push(hold_a, lam_a, ds)
            last = ds
        # (2) forces from the hold to the next motion's, bisecting steps to bound the jumps
        hold_b = env + tuple("strained" if "strained" in (prev_att[j], modes_b[n_env + j]) else "loose"
                             for j in range(n_att))
        s = 0.0
        while not self.mech.flight_ok(last.positions, ds_b.positions, self.opt.max_drone_jump):
            if len(added) > 60:
                undo()
                return None
            hi = 1.0
            for _ in range(30):
                lam = (1.0 - hi) * lam_a + hi * lam_b
                ds = self.mech.drones(st, hold_b, lam, last.positions)
                if ds.valid and self.mech.flight_ok(last.positions, ds.positions, self.opt.max_drone_jump):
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

    def extend(self, i_near: int, q_rand, deadline: Optional[Callable[[], bool]] = None) -> List[int]:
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
                first = self.forces_for(st, env_modes, prev_att, prev_drones, allow_jump=True)
                if first is None and not self.opt.quasi_dynamic:
                    continue
                new = self.extend_along(i_near, st, env_modes, twists[env_modes], q_rand, kind, deadline,
                                        first=first)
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
                     even: bool = False) -> List[int]:
        """Follow one environment mode from node i_from towards target; return the nodes added.

        ``first``: the forces already found for the first step (modes, lambda, drones). The
        extension stops before a node whose cost would reach ``max_cost``, and after ``reach`` of
        travel (default: goal_extension towards the goal, max_extension elsewhere). ``even``:
        steps of equal length, at most a step each, onto the target (a shortcut's landing)."""
        added: List[int] = []
        parent = i_from
        prev_att, prev_drones = self._edge_state(self.nodes[i_from], len(st.att))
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
                self.forces_for(st, env_modes, prev_att, prev_drones)
            motion = None
            if chosen is None and self.opt.quasi_dynamic:
                chosen, motion = self.quasi_dynamic_step(st, env_modes, target, kind, prev_att,
                                                         prev_drones)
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
                prev_drones = self.nodes[parent].drones.positions
            modes, lam, ds, _ = chosen
            length = self.twist_norm(v_o)
            if even and motion is None:  # equal steps onto the target: no sliver of a last step
                dt = self.opt.vb_time / math.ceil(self.opt.vb_time / self._step_time(v_o) - 1e-9)
            else:
                dt = min(self.opt.vb_time if motion is None else motion[1], self._step_time(v_o))
            event, clear = self._scan(st, v_o, dt)
            if not clear:
                break
            if event is not None:
                dt = event  # stop on the pose where the contact set changes (6.1)
            q_new = se2.integrate(st.q, v_o, dt)
            new_state = self.check_validity(q_new) if motion is None else self.check_pose(q_new)
            if new_state is None:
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
            parent, prev_att, prev_drones = idx, modes[len(env_modes):], ds.positions
            if event is not None:
                break  # a contact appeared: the next expansion picks the new modes
            if dt >= self.opt.vb_time - 1e-12 or se2.distance(q_new, target, self.opt.w_r) < 1e-9:
                break  # reached the target
            if se2.distance(q_new, self.goal, self.opt.w_r) < self.goal_radius and self.can_hold(idx):
                break  # a goal: the run loop takes it
            if to_goal and self.opt.goal_cover_radius > 0 and not new_state.env and \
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
                           previous_att: Optional[Modes], previous_drones: Optional[np.ndarray]):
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
                                not self.mech.flight_ok(previous_drones, ds.positions, self.opt.max_drone_jump)):
                continue
            return (modes, sol[1], ds, False), (sol[0], h)
        return None, None

    def _scan(self, st: PoseState, v, dt_max: float) -> Tuple[Optional[float], bool]:
        """Walk the motion st.q exp(t v), 0 < t <= dt_max, every ``collision_substep``: returns
        (the earliest time a new environment contact touches, by bisection, or None; whether the
        motion up to then stays within max_penetration)."""
        def probe(t: float):
            q = se2.integrate(st.q, v, t)
            cs = self.mech.detector.detect(q)
            return _touches_new(st, q, cs), cs.max_depth
        k = max(1, int(math.ceil(self.twist_norm(v) * dt_max / self.opt.collision_substep)))
        lo = 0.0
        for i in range(1, k + 1):
            hi = dt_max * i / k
            new, depth = probe(hi)
            if new:
                for _ in range(_EVENT_BISECTIONS):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if probe(mid)[0] else (mid, hi)
                return hi, probe(hi)[1] <= self.sc.max_penetration
            if depth > self.sc.max_penetration:
                return None, False
            lo = hi
        return None, True

    def _land(self, i_node: int, v) -> List[int]:
        """From the parent of node i_node, which the drones cannot hold, go on with the same motion
        to the next contact event (at most ``land_reach`` steps), and keep that pose when the drones
        can hold it motionless. The edge is the one that led to i_node (forces at the parent)."""
        node = self.nodes[i_node]
        parent = self.nodes[node.parent]
        self._fails[i_node] = max(self._fails[i_node], self.opt.dead_after or 1)
        st = self.mech.state(parent.pose)
        dt_max = self.opt.land_reach * self.opt.step / self.twist_norm(v)
        dt, clear = self._scan(st, v, dt_max)
        if dt is None or not clear:
            return []
        q = se2.integrate(st.q, v, dt)
        landed = self.check_validity(q)
        if landed is None or self.mech.static_hold(landed, node.drones.positions, self.opt.max_drone_jump) is None:
            return []
        length = self.twist_norm(v) * dt
        idx = self.add_node(Node(q, node.parent, node.modes, node.drones, node.forces,
                                 parent.cost + self.edge_cost(length, node.drones.thrusts), node.motion))
        return [] if idx is None else [idx]

    # ---------------------------------------------------------------- shortcuts (6.3)
    def improve_path(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """The goal from the contact events near it, the shortcut pass, then the effort pass (6.3)."""
        if self.opt.event_goals:
            path = self._goal_from_events(path, deadline)
        if self.opt.shortcut and len(path) >= 3:
            path = self._shortcut(list(path), deadline)
        if self.opt.lighten:
            self._lighten(path)
        return path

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

    def _lighten(self, path: List[int]) -> None:
        """Effort pass (6.3). The poses and environment modes of the path stay; the edge into each
        waypoint keeps its forces or takes, for any attachment modes, the forces of least thrust
        (mechanics.solve_forces_min_thrust) where its drones are valid and fly with less thrust.
        The choice along the path is the one of least effort (thrust norms times the length of
        each edge, the metric of path_metrics) plus ``switch_cost`` per attachment-mode change
        between consecutive edges (no strained/loose flicker for a small gain, 6.4), in which
        consecutive drone positions stay within max_drone_jump, the last waypoint's static hold
        included: dynamic programming over the choices per edge. Quasi-dynamic edges and edges
        the path runs backwards keep their forces."""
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
                if lam is None:
                    continue
                ds = self.mech.drones(st, env + att, lam, prev)
                if ds.valid and mc.total_thrust(ds.thrusts) < mc.total_thrust(node.drones.thrusts) - 1e-9:
                    options[k].append((env + att, lam, ds))
        hold_at_goal = self.mech.state(self.nodes[path[-1]].pose)

        def step_cost(a, b) -> float:
            """Cost of choice b after choice a; inf when the drones jump too far."""
            (ma, _, da), (mb, _, db) = a, b
            if da is not None and not self.mech.flight_ok(da.positions, db.positions, self.opt.max_drone_jump):
                return math.inf
            switches = 0 if ma is None else sum(x != y for x, y in zip(ma[-n_att:], mb[-n_att:]))
            return self.opt.switch_cost * switches

        # best[k][c]: (least cost of the edges up to k with choice c at k, the choice at k - 1)
        best = [[(0.0, None)]]
        for k in range(1, n):
            row = []
            for b in options[k]:
                own = length[k] * mc.total_thrust(b[2].thrusts)
                row.append(min(((best[k - 1][p][0] + step_cost(a, b) + own, p)
                                for p, a in enumerate(options[k - 1])), default=(math.inf, None)))
            best.append(row)
        for c, (_, _, ds) in enumerate(options[-1]):
            if self.mech.static_hold(hold_at_goal, ds.positions, self.opt.max_drone_jump) is None:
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

    def _truncate(self, size: int) -> None:
        del self.nodes[size:]
        del self._fails[size:]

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
        below ``max_cost``, or None.

        The drones at the landing may not jump to those of the next edge (from target to node
        ``after``); without ``after`` (the path's end) they must allow the target's static hold
        within that bound. The extension's travel is not capped by max_extension: the target and
        the cost bound end it."""
        st = self.mech.state(self.nodes[a].pose)
        v_d = self.steer(st.q, target)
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
            first = self.forces_for(st, env_modes, prev_att, prev_drones)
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
                                      even=self.opt.even_steps)
            ok = added and se2.distance(self.nodes[added[-1]].pose, target, self.opt.w_r) < 1e-9
            if ok:
                landing = self.nodes[added[-1]].drones.positions
                if after is not None:
                    ok = self.mech.flight_ok(landing, self.nodes[after].drones.positions, self.opt.max_drone_jump)
                else:  # the goal: its static hold must follow from the new drones
                    ok = self.mech.static_hold(self.mech.state(target), landing, self.opt.max_drone_jump) is not None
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
        nb.modes, nb.drones, nb.forces, nb.motion = end.modes, end.drones, end.forces, end.motion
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
