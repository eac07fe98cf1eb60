"""The default planner: the report's chapter 6 built on the contact-mode RRT.

The search lives here; how one extension moves the object is in steering.py
(extension to the manifold 6.1, drone transfers 6.4, static-aware steering,
use of the world, the quasi-dynamic option 6.5), and what is done to a found
path in path_improvement.py (the goal from contact events, shortcuts and the
effort pass of 6.3).

- Only feasible modes, few QPs. The velocity problem (3.25) depends only on
  the environment modes, so it is solved once per environment mode (not per
  attachment combination); an infeasible or zero velocity skips that mode's
  every attachment combination, and modes giving the same motion are merged.
  The force problem (3.21) is then solved for attachment modes in order of
  preference, stopping at the first that the drones can fly (see 6.4):
  ``forces_for``.
- Weighted planning (6.3). An edge costs its length times (1 +
  effort_weight * sum of thrust norms / total weight). After the goal is
  reached the search goes on for ``refine_iterations`` samples and the path
  is the cheapest to any goal node (Dijkstra).
- Resting samples (better sampling). A random sample is lowered onto the
  environment with probability ``contact_samples`` (always where the
  variant requires contact): the pose at the sampled x and angle that rests
  on what is below it. Uniform samples are mostly in the air, where one or
  two cables cannot hold a turned object; resting ones pull the tree
  towards poses the world holds, and the rest in the air lead it over
  obstacles. With ``balance_samples``, samples stay in the air while more
  than that share of the tree's edges move in contact: a tree that has
  filled the ground in front of an obstacle grows upwards. With
  ``hang_samples``, a sample in the air is turned to an angle the drones can
  hold the object at there (a box hung by one corner: about 45 degrees).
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

import math
from typing import List, Optional, Tuple

import numpy as np

from . import se2
from . import mechanics as mc
from . import stability
from .feasibility import HANG_ANGLES, held_angles
from .mechanics import Modes, PoseState
from .path_improvement import PathImprovement
from .planner import RRT, Node
from .steering import Steering


BALANCE_MIN_NODES = 20
"""balance_samples: below this many nodes a tree's share of contact has nothing to say (its first
slide alone is all of it)."""


class ManifoldRRT(Steering, PathImprovement, RRT):
    """Contact-mode RRT with extension to the manifold (Steering), pruned modes, costs, and
    smoothing and shortcuts of the found path (PathImprovement)."""
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._fails: List[int] = [0]
        self._goal_tried = set()  # nodes already extended towards the goal
        self._in_contact = 0  # nodes whose edge moves in contact (balance_samples)
        self._hang: Optional[List[float]] = None  # hang_samples: the angles held in the air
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
            self._in_contact += self._moves_in_contact(node)
        return idx

    def _moves_in_contact(self, node: Node) -> bool:
        """Whether the edge into node moves the object in contact (an environment mode other than
        separate)."""
        return node.modes is not None and any(m != "separate" for m in node.modes[:len(node.modes) - len(self.sc.drones)])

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
        x and angle. With ``balance_samples``, not while more than that share of the tree's edges
        move in contact: the samples then stay in the air until the tree's share falls back."""
        if self.opt.goal_first and self.stats.sampled_nodes == 0:
            return self.goal.copy()
        q = super().sample()
        share = 1.0 if self.sc.require_contact else self.opt.contact_samples  # where every node touches
        if self.opt.balance_samples and share < 1.0 and len(self.nodes) > BALANCE_MIN_NODES and \
                self._in_contact > share * len(self.nodes):
            share = 0.0  # the tree is in contact more than its share already: this sample stays in the air
        if share > 0 and not np.array_equal(q, self.goal) and self.rng.random() < share:
            y = self.mech.detector.rest_height(q[0], q[2])
            if y is not None and self.in_bounds((q[0], y)):
                q[1] = y
                return q
        if self.opt.hang_samples and not np.array_equal(q, self.goal):
            held = self._held_angles()
            if 0 < len(held) < HANG_ANGLES:  # some angles the drones cannot hold the object at in the air
                step = 2.0 * math.pi / HANG_ANGLES
                q[2] = se2.wrap(held[self.rng.integers(len(held))] + self.rng.uniform(-0.5, 0.5) * step)
        return q

    def _held_angles(self) -> List[float]:
        """The angles at which the drones can hold the object in the air (feasibility.held_angles),
        worked out at the first sample that needs them, within the time limit."""
        if self._hang is None:
            self._hang = held_angles(self.mech, self.out_of_time)
        return self._hang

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
                   previous_drones: Optional[np.ndarray], allow_jump: bool = False, previous_pose=None):
        """The first attachment modes (by preference) whose forces and drones are valid and whose
        drones stay within max_drone_jump of the previous ones and fly to them clear of everything
        (from the object's ``previous_pose``, where the previous drones held it, to st):
        (modes, lambda, drones, jumps).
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
            if self.opt.stable_slides and not stability.slide_holds(self.sc, st, modes, lam, ds.positions):
                continue
            if previous_drones is not None and not self.mech.flight_ok(previous_drones, ds.positions,
                                                                      self.opt.max_drone_jump, previous_pose, st.q):
                jumping = jumping or (modes, lam, ds, True)
                continue
            return modes, lam, ds, False
        return jumping if allow_jump else None

    def _truncate(self, size: int) -> None:
        self._in_contact -= sum(self._moves_in_contact(n) for n in self.nodes[size:])
        del self.nodes[size:]
        del self._fails[size:]
