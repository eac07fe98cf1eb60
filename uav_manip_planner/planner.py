"""The contact-mode RRT of the report's chapter 4 (algorithms 1 and 2).

``plan_rrt(scenario, options)`` grows a tree of object poses from the start.
Each iteration samples a pose (the goal with probability ``goal_bias``),
takes the nearest tree node by (3.9), computes the direct body velocity
(3.8) and, for every contact mode at that node, solves the force problem
(3.21), the inverse configuration (3.15)-(3.16) and the velocity problem
(3.25); a mode whose three answers are valid moves the object (3.26) and,
when the new pose passes the validity check, adds a node and its edge.
The path is found by Dijkstra on the tree.

The option set named ``report`` is the report's planner as written (500
nodes, goal bias 0.2, goal radius 0.2, w_r = 1, fixed increments, every
mode tried). Two choices the report leaves open are made here and kept in
``report``: the fixed increment is a step of ``step`` in the metric (3.9)
(dt of (3.26) = step / |v_o|, capped at the sample), and a new pose is
also checked for overlap at ``collision_substep`` intervals along the
motion, so that consecutive waypoints never pass through an obstacle.
"""
from __future__ import annotations

import heapq
import math
import numbers
import time
from dataclasses import dataclass, replace
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from . import se2
from .errors import InputError
from .mechanics import DroneState, Mechanics, Modes, PoseState
from .qp import QPSolver, backend_problem
from .scenario import Scenario


@dataclass(frozen=True)
class PlannerOptions:
    """Options of the contact-mode RRT. ``PLANNERS`` holds the named sets."""
    name: str = "report"
    max_nodes: int = 500
    goal_bias: float = 0.2
    w_r: float = 1.0
    step: float = 0.15
    vb_time: float = 1.0
    velocity_threshold: float = 1e-3
    collision_substep: float = 0.05
    qp_backend: str = "daqp"
    dedupe_tolerance: float = 1e-6
    # The report's chapter 6 (``algorithm = "manifold"``, see manifold_planner.py)
    algorithm: str = "report"
    max_extension: float = 0.0
    max_drone_jump: float = float("inf")
    translation_steer: bool = False
    lift_steer: bool = False
    effort_weight: float = 0.0
    shortcut: bool = False
    refine_iterations: int = 0
    dead_after: int = 0
    modes_per_extension: int = 1_000_000
    land_reach: float = 0.0
    goal_connect: int = 0
    shortcut_tries: int = 0
    goal_motions: int = 1_000_000
    goal_first: bool = False
    goal_extension: float = 0.0
    contact_motion: bool = False
    goal_cover_radius: float = 0.0
    quasi_dynamic: bool = False
    qd_time_step: float = 0.3
    contact_samples: float = 0.0
    lighten: bool = False
    switch_cost: float = 0.0
    goal_w_r: Optional[float] = None
    stick_preference: float = 0.0
    stick_merge: float = 0.0
    translation_step: float = 0.0
    merge_radius: float = 0.0
    event_goals: int = 0
    event_radius: float = math.inf
    level_landing: float = 0.0
    shortcut_events: bool = False
    even_steps: bool = False
    goal_landing: bool = False
    friction_reserve: float = 0.0
    balance_samples: bool = False
    stable_slides: bool = False
    lean_cables: bool = False
    lighten_jump: float = 0.0  # the passes after the search move a taut drone at most this far (0: unbounded)
    hang_samples: bool = False  # samples in the air at angles the drones can hold the object at there

    def with_overrides(self, **kw) -> "PlannerOptions":
        """A copy with the given options; ValueError naming the option, the value and why, for an
        unknown option, a value of the wrong kind (a bool, a whole number, a number that is not
        NaN, a string, or for goal_w_r also None) or a number out of its option's range
        (_range_problem: a step of 0 or a negative node limit would make a search that cannot
        move, and say so only as a refusal of the start)."""
        unknown = sorted(set(kw) - set(self.__dataclass_fields__))
        if unknown:
            known = ", ".join(sorted(self.__dataclass_fields__))
            raise InputError(f"planner option {unknown[0]}: unknown (known: {known})")
        for name, value in kw.items():
            problem = _option_problem(self.__dataclass_fields__[name].type, value) or _range_problem(name, value) \
                or _choice_problem(name, value)
            if problem:
                raise InputError(f"planner option {name}: {value!r}: {problem}")
        return replace(self, **kw)


def _option_problem(kind: str, value) -> Optional[str]:
    """Why value does not fit an option of the annotated kind, or None."""
    if kind == "bool":
        return None if isinstance(value, bool) else "must be true or false"
    if kind == "str":
        return None if isinstance(value, str) else "must be a string"
    if kind == "Optional[float]" and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return "must be a number"
    if kind == "int" and not isinstance(value, numbers.Integral):
        return "must be a whole number"
    if math.isnan(value):
        return "must be a number, not NaN"
    return None


#: Options that must be above 0, or at least 1, or within [0, 1] (or [0, 1)); every other number
#: must be at least 0 (a length, a time, a weight, a count).
_POSITIVE = ("step", "vb_time", "collision_substep", "velocity_threshold", "qd_time_step", "w_r", "goal_w_r",
             "max_drone_jump")
_AT_LEAST_ONE = ("max_nodes", "modes_per_extension", "goal_motions")
_SHARE = ("goal_bias", "contact_samples")


def _range_problem(name: str, value) -> Optional[str]:
    """Why a number is out of its option's range, or None (non-numbers are _option_problem's)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    if name in _POSITIVE:
        return None if value > 0 else "must be > 0"
    if name in _AT_LEAST_ONE:
        return None if value >= 1 else "must be at least 1"
    if name in _SHARE:
        return None if 0 <= value <= 1 else "must be within [0, 1]"
    if name == "friction_reserve":
        return None if 0 <= value < 1 else "must be within [0, 1)"
    return None if value >= 0 else "must be >= 0"


#: The searches: the report's chapter 4 as written, and its chapter 6 (manifold_planner.py).
ALGORITHMS = ("report", "manifold")


def _choice_problem(name: str, value) -> Optional[str]:
    """Why a string option names nothing the planner has, or None."""
    if name == "algorithm" and value not in ALGORITHMS:
        return "must be 'report' (the report's chapter 4) or 'manifold' (its chapter 6)"
    if name == "qp_backend" and isinstance(value, str):
        return backend_problem(value)
    return None


PLANNERS: Dict[str, PlannerOptions] = {
    "report": PlannerOptions(),
    "default": PlannerOptions(name="default", algorithm="manifold", max_nodes=16000, step=0.15,
                              max_extension=1.0, max_drone_jump=1.0, translation_steer=True,
                              effort_weight=1.0, shortcut=True, refine_iterations=0, dead_after=3,
                              modes_per_extension=100, land_reach=4.0, goal_connect=6,
                              shortcut_tries=2, goal_motions=2, goal_first=True,
                              goal_extension=8.0, contact_motion=True, goal_cover_radius=0.15,
                              contact_samples=0.7, lighten=True, switch_cost=2.0, goal_w_r=2.0,
                              stick_preference=0.5, stick_merge=2e-3, translation_step=0.3,
                              merge_radius=0.02, event_goals=20, event_radius=3.0,
                              shortcut_events=True, level_landing=0.1, even_steps=True, lift_steer=True,
                              goal_landing=True, friction_reserve=0.2, balance_samples=True,
                              stable_slides=True, lean_cables=True, lighten_jump=0.4,
                              hang_samples=True),
}
# The quasi-dynamic option (6.5): the default planner, and where no static forces hold the object at a
# step, the forces that give it the step's motion (steering.Steering.quasi_dynamic_step).
PLANNERS["quasidynamic"] = PLANNERS["default"].with_overrides(name="quasidynamic", quasi_dynamic=True)


@dataclass
class Node:
    """A tree node: a pose and the edge from its parent (modes, drones, forces at the parent)."""
    pose: np.ndarray
    parent: Optional[int]
    modes: Optional[Modes] = None
    drones: Optional[DroneState] = None
    forces: Optional[np.ndarray] = None
    cost: float = 0.0
    motion: Optional[Tuple[np.ndarray, float]] = None  # quasi-dynamic edge: (body twist v_o, time step h)


@dataclass
class PlanStats:
    planning_time_s: float = 0.0
    tree_nodes: int = 0
    sampled_nodes: int = 0
    path_nodes: int = 0
    min_goal_distance: float = math.inf
    qp_solves: int = 0
    qp_seconds: float = 0.0


@dataclass
class TreeResult:
    """What a planner run returns: the tree, the node path (ids), success, reason, stats."""
    nodes: List[Node]
    path: List[int]
    success: bool
    reason: str
    stats: PlanStats
    goal: np.ndarray
    goal_radius: float
    start: np.ndarray
    max_drone_jump: float = math.inf  # the goal's static hold is within this of the last drones


ProgressFn = Callable[[int, int, float], None]
#: The share of a request's time limit the search may use; the rest is for building the plan...
TIME_LIMIT_SHARE = 0.97
#: ... and at least this much (s), within half of the limit: the documents of a tree of a thousand
#: nodes and the last step of the search take tens of ms whatever the limit.
TIME_LIMIT_RESERVE_S = 0.1


def search_budget(time_limit: float) -> float:
    """The seconds of a request's time limit the search may use (TIME_LIMIT_SHARE and
    TIME_LIMIT_RESERVE_S)."""
    return max(0.5 * time_limit, min(TIME_LIMIT_SHARE * time_limit, time_limit - TIME_LIMIT_RESERVE_S))


class RRT:
    """Algorithm 1 ("expand") over one scenario with one option set."""

    def __init__(self, scenario: Scenario, options: PlannerOptions, start, goal, goal_radius: float,
                 seed: int = 0, mechanics: Optional[Mechanics] = None):
        self.sc = scenario
        self.opt = options
        self.mech = mechanics or mechanics_for(scenario, options)
        self.start = np.array(start, float)
        self.goal = np.array(goal, float)
        self.goal_radius = float(goal_radius)
        self.rng = np.random.default_rng(seed)
        self.nodes: List[Node] = [Node(self.start.copy(), None)]
        self.deadline: Optional[Callable[[], bool]] = None  # True once the time limit or a cancel stops the work
        self._poses = np.zeros((max(16, min(options.max_nodes, 4096) * 4), 3))  # grown as needed (add_node)
        self._poses[0] = self.start
        self.stats = PlanStats()

    # ---------------------------------------------------------------- helpers
    @property
    def poses(self) -> np.ndarray:
        return self._poses[:len(self.nodes)]

    def sample(self) -> np.ndarray:
        """generate-random-node: the goal with probability goal_bias, else uniform in the bounds."""
        if self.rng.random() < self.opt.goal_bias:
            return self.goal.copy()
        (x0, x1), (y0, y1) = self.sc.bounds["x"], self.sc.bounds["y"]
        return np.array([self.rng.uniform(x0, x1), self.rng.uniform(y0, y1), self.rng.uniform(-math.pi, math.pi)])

    def nearest(self, q) -> int:
        """find-closest-node by the distance (3.9)."""
        return int(np.argmin(se2.distances(self.poses, q, self.opt.w_r)))

    def add_node(self, node: Node, allow_duplicate: bool = False) -> Optional[int]:
        """Add a node unless one is already at the same pose (the report's tree is keyed by pose)."""
        if not allow_duplicate and se2.distances(self.poses, node.pose, 1.0).min() < self.opt.dedupe_tolerance:
            return None
        if len(self.nodes) == len(self._poses):
            self._poses = np.vstack([self._poses, np.zeros_like(self._poses)])
        self._poses[len(self.nodes)] = node.pose
        self.nodes.append(node)
        return len(self.nodes) - 1

    def out_of_time(self) -> bool:
        """Whether the run's time limit or a cancel has stopped the work (never outside a run)."""
        return self.deadline is not None and self.deadline()

    def twist_norm(self, v) -> float:
        return math.hypot(v[0], v[1]) + self.opt.w_r * abs(v[2])

    # ---------------------------------------------------------------- validity
    def in_bounds(self, q) -> bool:
        (x0, x1), (y0, y1) = self.sc.bounds["x"], self.sc.bounds["y"]
        return x0 <= q[0] <= x1 and y0 <= q[1] <= y1

    def motion_clear(self, q0, v, dt) -> bool:
        """No overlap beyond max_penetration at the sub-steps of the motion q0 exp(t v), 0 < t < dt."""
        length = self.twist_norm(v) * dt
        k = int(math.ceil(length / self.opt.collision_substep))
        for i in range(1, k):
            q = se2.integrate(q0, v, dt * i / k)
            if self.mech.detector.detect(q).max_depth > self.sc.max_penetration:
                return False
        return True

    def check_pose(self, q_new) -> Optional[PoseState]:
        """The geometric part of check-validity: in the bounds, no overlap beyond the tolerance, and
        touching the environment where the scenario requires it. Returns the pose's state."""
        if not self.in_bounds(q_new):
            return None
        st = self.mech.state(q_new)
        if st.max_depth > self.sc.max_penetration:
            return None
        if self.sc.require_contact and not st.env:
            return None
        return st

    def check_validity(self, q_new) -> Optional[PoseState]:
        """check-validity (algorithm 2): no overlap beyond the tolerance, and static feasibility with
        every environment contact fixed and every cable strained. Returns the new pose's state."""
        st = self.check_pose(q_new)
        if st is None or self.mech.solve_forces(st, self.mech.static_modes(st)) is None:
            return None
        return st

    def move_object(self, q, v_o) -> Tuple[Optional[np.ndarray], float]:
        """move-object (algorithm 2) with a fixed increment: returns (q_new or None, dt)."""
        if np.max(np.abs(v_o)) < self.opt.velocity_threshold:
            return None, 0.0
        dt = min(self.opt.vb_time, self.opt.step / self.twist_norm(v_o))
        q_new = se2.integrate(q, v_o, dt)
        if not self.motion_clear(q, v_o, dt) or self.check_validity(q_new) is None:
            return None, dt
        return q_new, dt

    # ---------------------------------------------------------------- algorithm 1
    def extend(self, i_near: int, q_rand, deadline: Optional[Callable[[], bool]] = None) -> List[int]:
        """One iteration of algorithm 1's loop body from node i_near towards q_rand.

        ``deadline()`` returning True stops the loop over the modes early (time limit, cancel)."""
        near = self.nodes[i_near]
        st = self.mech.state(near.pose)
        v_d = se2.body_velocity(near.pose, q_rand, self.opt.vb_time)
        added = []
        previous = near.drones.positions if near.drones is not None else None
        for modes in self.mech.modes(st):
            if deadline is not None and deadline():
                break
            lam = self.mech.solve_forces(st, modes)
            if lam is None:
                continue
            ds = self.mech.drones(st, modes, lam, previous)
            if not ds.valid or (previous is not None and
                                not self.mech.flight_ok(previous, ds.positions, qa=self.edge_pose(near), qb=st.q)):
                continue
            v_o = self.mech.solve_velocity(st, modes[:len(st.env)], v_d)
            if v_o is None:
                continue
            q_new, dt = self.move_object(near.pose, v_o)
            if q_new is None:
                continue
            node = Node(q_new, i_near, modes, ds, lam, near.cost + self.twist_norm(v_o) * dt)
            idx = self.add_node(node)
            if idx is not None:
                added.append(idx)
        return added

    def expand(self, q_rand, deadline: Callable[[], bool]) -> List[int]:
        """Lines 4-24 of algorithm 1: extend the nearest node towards the sample."""
        return self.extend(self.nearest(q_rand), q_rand, deadline)

    def is_goal(self, idx: int) -> bool:
        """Node idx ends a plan: within goal_radius of the goal (3.9) and held motionless there."""
        return se2.distance(self.nodes[idx].pose, self.goal, self.opt.w_r) < self.goal_radius and self.can_hold(idx)

    def can_hold(self, idx: int) -> bool:
        """A goal node must be a valid last waypoint: held motionless within the drone limits."""
        node = self.nodes[idx]
        previous = node.drones.positions if node.drones is not None else None
        return self.mech.end_hold(self.mech.state(node.pose), node.modes, previous, self.edge_pose(node),
                                  self.opt.max_drone_jump) is not None

    def edge_pose(self, node: Node) -> Optional[np.ndarray]:
        """The object's pose where the drones of the edge into node hold it: its parent's (None at
        the root). A flight from those drones to the next ones starts there."""
        return None if node.parent is None else self.nodes[node.parent].pose

    def _closer(self, first: int, best: float, best_idx: int) -> Tuple[float, int]:
        """The tree's closest node to the goal ((3.9)) and its distance, given the closest among the
        nodes before ``first``: every node counts, also those an extension or the path's
        improvement adds on the way."""
        if first < len(self.nodes):
            d = se2.distances(self.poses[first:], self.goal, self.opt.w_r)
            k = int(np.argmin(d))
            if d[k] < best:
                return float(d[k]), first + k
        return best, best_idx

    def run(self, time_limit: Optional[float] = None, progress: Optional[ProgressFn] = None,
            should_stop: Optional[Callable[[], bool]] = None, started: Optional[float] = None) -> TreeResult:
        """Algorithm 1's loop: expand until the goal is reached (and ``refine_iterations`` more, to
        collect cheaper ways to it), the node limit, the time limit or a cancel.

        The time limit counts from ``started`` (a time.perf_counter() value: when the request came,
        default now), and the search stops at its search_budget, leaving the rest for writing the
        plan: a request is answered within its time limit. A search stopped by a limit without a
        goal says in its reason how close the tree came to the goal ((3.9)) and at which pose."""
        t0 = time.perf_counter()
        budget = None if time_limit is None else search_budget(float(time_limit))
        t_limit0 = t0 if started is None else started
        solver = self.mech.solver
        s0, sec0 = solver.stats.solves, solver.stats.seconds
        goals: List[int] = []
        reason = "node limit reached"
        best = se2.distance(self.start, self.goal, self.opt.w_r)
        best_idx = 0
        if self.is_goal(0):
            goals.append(0)
        last_report = -math.inf  # the first iteration reports at once, then every 0.5 s
        after_goal = 0
        stop = {"reason": None}

        def deadline() -> bool:
            if should_stop is not None and should_stop():
                stop["reason"] = "cancelled"
            elif time_limit is not None and time.perf_counter() - t_limit0 > budget:
                stop["reason"] = f"time limit of {time_limit:g} s reached"
            return stop["reason"] is not None

        self.deadline = deadline  # the inner loops (modes, attachment choices) stop on it too
        while len(self.nodes) < self.opt.max_nodes and not (goals and after_goal >= self.opt.refine_iterations):
            if deadline():
                reason = stop["reason"]
                break
            after_goal += bool(goals)
            elapsed = time.perf_counter() - t0
            q_rand = self.sample()
            self.stats.sampled_nodes += 1
            seen = len(self.nodes)
            for idx in self.expand(q_rand, deadline):
                if self.is_goal(idx):
                    goals.append(idx)
            best, best_idx = self._closer(seen, best, best_idx)
            if progress is not None and (elapsed - last_report > 0.5 or goals):
                last_report = elapsed
                progress(len(self.nodes), self.stats.sampled_nodes, best)
        path = dijkstra_path(self.nodes, 0, goals) if goals else []
        if goals:
            reason = "goal reached"
            if not stop["reason"]:
                seen = len(self.nodes)
                path = self.improve_path(path, deadline)
                best, best_idx = self._closer(seen, best, best_idx)
        elif reason != "cancelled":  # what the search got to, for the user to judge the request by
            closest = [round(float(v), 3) for v in self.nodes[best_idx].pose]
            reason += (f"; the tree came within {best:.3f} of the goal (pose distance, the report's (3.9)), "
                       f"closest at {closest}")
        st = self.stats
        st.planning_time_s = time.perf_counter() - t0
        st.tree_nodes = len(self.nodes)
        st.path_nodes = len(path)
        st.min_goal_distance = best
        st.qp_solves = solver.stats.solves - s0
        st.qp_seconds = solver.stats.seconds - sec0
        return TreeResult(self.nodes, path, bool(goals), reason, st, self.goal, self.goal_radius,
                          self.start, self.opt.max_drone_jump)

    def improve_path(self, path: List[int], deadline: Callable[[], bool]) -> List[int]:
        """Post-processing of the found path (none in the report's planner)."""
        return path


def dijkstra_path(nodes: List[Node], source: int, targets) -> List[int]:
    """Cheapest path from source to the cheapest of targets over the tree's edges (weights: cost increments)."""
    targets = {targets} if isinstance(targets, int) else set(targets)
    adj: Dict[int, List[Tuple[int, float]]] = {}
    for i, n in enumerate(nodes):
        if n.parent is not None:
            w = max(0.0, n.cost - nodes[n.parent].cost)
            adj.setdefault(n.parent, []).append((i, w))
            adj.setdefault(i, []).append((n.parent, w))
    dist = {source: 0.0}
    prev: Dict[int, int] = {}
    heap = [(0.0, source)]
    target = None
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist.get(u, math.inf):
            continue
        if u in targets:
            target = u
            break
        for v, w in adj.get(u, []):
            nd = d + w
            if nd < dist.get(v, math.inf):
                dist[v], prev[v] = nd, u
                heapq.heappush(heap, (nd, v))
    if target is None:
        return []
    path = [target]
    while path[-1] != source:
        path.append(prev[path[-1]])
    return path[::-1]


def mechanics_for(scenario: Scenario, options: PlannerOptions) -> Mechanics:
    """The mechanics an option set plans with: its QP backend, and its cable leaning."""
    return Mechanics(scenario, QPSolver(options.qp_backend), options.lean_cables)


def make_planner(scenario: Scenario, options: PlannerOptions, start, goal, goal_radius: float, seed: int,
                 mechanics: Optional[Mechanics] = None) -> RRT:
    """The planner object for an option set."""
    if options.algorithm == "manifold":
        from .manifold_planner import ManifoldRRT
        return ManifoldRRT(scenario, options, start, goal, goal_radius, seed, mechanics)
    problem = _choice_problem("algorithm", options.algorithm)  # options made without with_overrides
    if problem:
        raise InputError(f"planner option algorithm: {options.algorithm!r}: {problem}")
    return RRT(scenario, options, start, goal, goal_radius, seed, mechanics)
