"""What is checked before any search: a request no plan can meet is refused at once, with the reason.

- The drones: each must carry at least its own weight.
- The start: in the bounds, no overlap beyond max_penetration, touching the
  environment where the variant requires it, and held motionless by some
  contact mode within the drone limits (mechanics.Mechanics.static_hold).
- The goal: the same, for some pose within the goal radius of it (the goal
  itself, the poses resting on the environment under it and beside it, the
  level hangs of a single cable, and a fixed set of poses spread over the
  goal ball). A plan must end held motionless, so a goal with no such pose
  near it has no plan.
- The goal is not walled off from the start (enclosure.py): a disc inside
  the object can get from the one to the other between the shapes.
- Some motion leaves the start: the planner's own extension from the start
  towards the goal and a dozen nearby poses adds a node (every contact mode
  is tried on each).
Where the object would hang in the air, the reason compares the drones'
total thrust with the weight they carry ("object 10 kg + drones 1 kg need
107.9 N; 2 drones give at most 40 N").
"""
from __future__ import annotations

import math
from typing import Callable, Dict, List, Optional

import numpy as np

from . import se2
from .contacts import sat_depth
from .enclosure import enclosed
from .errors import InputError
from .mechanics import Mechanics
from .scenario import ENV_MODES, Scenario

#: Poses spread over the goal ball that are tried when the goal pose itself is not held.
GOAL_SAMPLES = 48
#: How far (in the metric (3.9)) the motion probes reach from the start.
PROBE_REACH = 0.3


class Infeasible(InputError):
    """A request no plan can meet; the message names the pose or the part and says what to change."""


def _fmt(q) -> str:
    # Python's round, not np.round: that multiplies by 10^4 first and turns 1e308 into inf
    return str([round(float(v), 4) for v in np.asarray(q, float).reshape(-1)])


def air_thrust_problem(scenario: Scenario) -> Optional[str]:
    """Why the drones cannot hold the object in the air (their thrusts must carry it and themselves),
    or None."""
    g = scenario.gravity
    m_obj, m_dr = scenario.obj.mass, sum(d.mass for d in scenario.drones)
    need = (m_obj + m_dr) * g
    have = sum(d.max_thrust for d in scenario.drones)
    if have >= need:
        return None
    n = len(scenario.drones)
    return (f"object {m_obj:g} kg + drones {m_dr:g} kg need {need:.1f} N; "
            f"{n} drone{'s give' if n > 1 else ' gives'} at most {have:.1f} N")


def drone_problem(scenario: Scenario) -> Optional[str]:
    """Why some drone cannot even hover (its max_thrust below its own weight), or None: named as the
    other refusals of a scenario file are, by the file and the field where it is written, e.g.
    "x.yaml: drones[1].max_thrust: 3 N: below the own weight of drone 'weak' ..." (or the drone
    model's "library.yaml: drone_models.weak.max_thrust" when the drone takes it from there)."""
    where = f"{scenario.source}: " if scenario.source else ""
    for i, d in enumerate(scenario.drones):
        if d.max_thrust < d.mass * scenario.gravity:
            field = d.written.get("max_thrust", f"{where}drones[{i}].max_thrust")
            mass = d.written.get("mass", f"{where}drones[{i}].mass")
            return (f"{field}: {d.max_thrust:g} N: below the own weight of drone {d.name!r}, "
                    f"{d.mass * scenario.gravity:.4g} N ({mass}: {d.mass:g} kg, gravity {scenario.gravity:g} "
                    f"m/s^2): it cannot hover")
    return None


def pose_problem(mech: Mechanics, q) -> Optional[str]:
    """Why pose q cannot be a waypoint of a plan that ends or starts there, or None: out of the bounds,
    overlapping, not touching where the variant requires it, or held by no contact mode."""
    sc = mech.scenario
    (x0, x1), (y0, y1) = sc.bounds["x"], sc.bounds["y"]
    if not (x0 <= q[0] <= x1 and y0 <= q[1] <= y1):
        return f"outside the scenario bounds x {x0}..{x1}, y {y0}..{y1}"
    st = mech.state(q)
    if st.max_depth > sc.max_penetration:
        return (f"the object overlaps {_deepest_shape(mech, q)} by {st.max_depth:.4f} m "
                f"(more than {sc.max_penetration} m)")
    if sc.require_contact and not st.env:
        return "the variant requires contact with the environment and the object touches nothing there"
    with mech.watching_refusals():
        held = mech.static_hold(st)
    return hold_problem(mech, st) if held is None else None


def _deepest_shape(mech: Mechanics, q) -> str:
    """'environment shape NAME': the shape the object at q overlaps most (separating axes, the
    measure of contacts.sat_depth)."""
    env = mech.scenario.environment
    world = mech.object_polygons_world(np.asarray(q, float))
    depth = [max(sat_depth(p, e.vertices) for p in world) for e in env]
    return f"environment shape {env[int(np.argmax(depth))].name!r}"


def hold_problem(mech: Mechanics, st) -> str:
    """The reason no contact mode holds the object motionless at a state, as specific as it can be."""
    where = "in the air" if not st.env else f"on {len(st.env)} contact{'s' if len(st.env) > 1 else ''}"
    if not st.env:
        thrust = air_thrust_problem(mech.scenario)
        if thrust:
            return f"not in static equilibrium {where}: {thrust}"
        hang = hang_angle(mech.scenario, 0)
        off = se2.angle_difference(st.q[2], hang)
        if len(mech.scenario.drones) == 1 and abs(off) > 1e-6:
            return (f"not in static equilibrium {where}: one cable holds the object in the air only turned to "
                    f"{hang:.7f} rad (its attachment straight above the centre of mass), not {st.q[2]:.7f} rad "
                    f"({off:.2g} rad off)")
        if len(mech.scenario.drones) > 1:
            held = held_angles(mech)
            if not held:
                return (f"not in static equilibrium {where}: the drones cannot hold the object in the air "
                        f"at any angle (of {HANG_ANGLES} tried, within their thrust and tilt limits)")
            off = min(abs(se2.angle_difference(st.q[2], a)) for a in held)
            if off > math.pi / HANG_ANGLES + 1e-6:
                return (f"not in static equilibrium {where}: the drones hold the object in the air only "
                        f"turned to {_angle_ranges(held)}, not {st.q[2]:.4f} rad ({off:.2f} rad from the "
                        f"nearest)")
    detail = mech.closest_refusal() or "the cables cannot balance the object's weight and moment there"
    return (f"not in static equilibrium {where}: no contact mode holds it within the drone limits with the "
            f"drone placements tried ({detail})")


HANG_ANGLES = 36
"""The angles, 10 degrees apart, at which whether the drones can hold the object in the air is worked out
(held_angles)."""


def held_angles(mech: Mechanics, out_of_time: Optional[Callable[[], bool]] = None) -> List[float]:
    """The angles, of HANG_ANGLES evenly spaced ones and those at which each hook alone holds the object
    (its centre of mass straight below, :func:`hang_angle`), at which the cables can hold the object in
    the air within the drones' thrust and tilt limits: the forces of the relaxed modes
    (Mechanics.relaxed_modes) within the limits, high above the world; two QPs an angle, where the
    drones' placement is not tried. Stops early, with the angles found, when ``out_of_time()``."""
    sc = mech.scenario
    top = max([float(np.max(s.vertices[:, 1])) for s in sc.environment] + [sc.bounds["y"][1]])
    high = top + 2.0 * mech.bodies.obj_reach + max(d.cable_length for d in sc.drones) + 1.0
    x = 0.5 * sum(sc.bounds["x"])
    angles = [-math.pi + (k + 0.5) * 2.0 * math.pi / HANG_ANGLES for k in range(HANG_ANGLES)] + \
        [hang_angle(sc, j) for j in range(len(sc.drones))]
    held = []
    for a in dict.fromkeys(angles):  # hooks side by side hold it at one angle
        if out_of_time is not None and out_of_time():  # hundreds of drones: the search ends anyway
            break
        st = mech.state([x, high, a])
        modes = mech.relaxed_modes(st)
        if modes is not None and mech.solve_forces_within_limits(st, modes) is not None:
            held.append(a)
    return held


def _angle_ranges(angles: List[float]) -> str:
    """Held angles as ranges in words: "-0.79 to -0.44 rad" (neighbours 10 degrees apart or closer
    are one range)."""
    gap = 2.0 * math.pi / HANG_ANGLES + 1e-6
    runs: List[List[float]] = []
    for a in sorted(angles):
        if runs and a - runs[-1][-1] <= gap:
            runs[-1].append(a)
        else:
            runs.append([a])
    if len(runs) > 1 and runs[0][0] + 2.0 * math.pi - runs[-1][-1] <= gap:  # across pi
        runs[0] = runs.pop() + runs[0]
    words = [f"{r[0]:.2f}" if len(r) == 1 else f"{r[0]:.2f} to {r[-1]:.2f}" for r in runs]
    return ", ".join(words) + " rad"


def hang_angle(scenario: Scenario, j: int) -> float:
    """The object angle at which drone j's attachment is straight above the centre of mass: the one
    angle a single cable holds the object at in the air."""
    r = scenario.drones[j].attachment - scenario.obj.com
    return se2.wrap(math.atan2(r[0], r[1]))


def goal_candidates(mech: Mechanics, goal, radius: float, w_r: float) -> List[np.ndarray]:
    """Poses within the goal radius (3.9) that a plan may end on, the likeliest first: the goal, the
    poses resting on the environment under it at angles within the radius and, at its angle, beside
    it (a goal against a wall, where the drones cannot hang: a pose a little off it can be held),
    the level hangs of each single cable (attachment straight above the centre of mass), and
    GOAL_SAMPLES poses spread over the ball (a fixed sequence)."""
    sc = mech.scenario
    goal = np.asarray(goal, float)
    out = [goal]
    turn = radius / max(w_r, 1e-9)
    resting = [(goal[0], se2.wrap(goal[2] + dth)) for dth in np.linspace(-turn, turn, 9) * 0.999]
    resting += [(goal[0] + dx, goal[2]) for dx in np.linspace(-radius, radius, 9) * 0.999 if dx]
    for x, th in resting:
        y = mech.detector.rest_height(x, th)
        if y is not None:
            out.append(np.array([x, y, th]))
    for j in range(len(sc.drones)):
        out.append(np.array([goal[0], goal[1], hang_angle(sc, j)]))
    rng = np.random.default_rng(0)
    for _ in range(GOAL_SAMPLES):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u[:2]) + w_r * abs(u[2]) + 1e-12
        out.append(goal + rng.uniform(0, 0.999 * radius) * u)
    return [q for q in out if se2.distance(q, goal, w_r) < radius]


def goal_problem(mech: Mechanics, goal, radius: float, w_r: float,
                 out_of_time: Callable[[], bool] = lambda: False, own: Optional[str] = None) -> Optional[str]:
    """Why no plan can end within the goal radius: the goal's own problem (``own``, its pose_problem,
    worked out when not given) when no pose near it is held either; None when some pose there is
    a valid last waypoint, or when ``out_of_time()`` before every candidate was tried (undecided:
    the search will tell)."""
    own = pose_problem(mech, goal) if own is None else own
    if own is None:
        return None
    for q in goal_candidates(mech, goal, radius, w_r)[1:]:
        if out_of_time() or pose_problem(mech, q) is None:
            return None
    return f"{own}; nor is any pose within the goal radius {radius:g} of it"


def check(scenario: Scenario, mech: Mechanics, start, goal, radius: float, w_r: float = 1.0,
          out_of_time: Callable[[], bool] = lambda: False, names: Optional[Dict[str, str]] = None) -> List[str]:
    """Raise :class:`Infeasible` when the request has no plan for a reason found without searching
    (the goal's neighbourhood only as far as ``out_of_time`` lets it be tried). ``names``: what to
    call the start and the goal in the message (default "start", "goal"; api.plan names the
    scenario file's fields for poses taken from it). Returns notes on a request that can be
    planned: a goal that is no valid last waypoint itself, where poses within its radius are."""
    names = {"start": "start", "goal": "goal", **(names or {})}
    problem = drone_problem(scenario)
    if problem:
        raise Infeasible(problem)
    problem = pose_problem(mech, start)
    if problem:
        raise Infeasible(f"{names['start']}: {_fmt(start)}: {problem}")
    own = pose_problem(mech, goal)
    problem = None if own is None else goal_problem(mech, goal, radius, w_r, out_of_time, own)
    if problem:
        raise Infeasible(f"{names['goal']}: {_fmt(goal)}: {problem}")
    walled = enclosed(scenario, start, goal, radius, w_r)
    if walled is not None:
        raise Infeasible(f"{names['goal']}: {_fmt(goal)}: walled off from the start: not even a disc of radius "
                         f"{walled:.3f} m inside the object gets from the start to within the goal radius "
                         f"{radius:g} of it between the environment's shapes (an opening that wide is needed)")
    return [] if own is None else [f"{names['goal']}: {_fmt(goal)}: {own}; the plan is to end at a pose within "
                                   f"the goal radius {radius:g} instead"]


def motion_problem(planner, start, goal) -> Optional[str]:
    """Why no motion leaves the start, or None: the extension of a fresh planner (make_planner's, not
    the one that will search) from its root towards the goal and the poses PROBE_REACH away along
    each axis and some diagonals adds no node. None too when the planner's deadline stops the probes
    first (undecided)."""
    start = np.asarray(start, float)
    targets = [np.asarray(goal, float)]
    for axis in np.vstack([np.eye(3), [[1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1]]]):
        step = PROBE_REACH * axis / (np.linalg.norm(axis[:2]) + abs(axis[2]))
        targets += [start + step, start - step]
    with planner.mech.watching_refusals():
        for t in targets:
            if planner.extend(0, t, planner.deadline) or planner.out_of_time():
                return None  # a motion, or undecided in the time the checks have
    detail = (planner.mech.closest_refusal() or
              "every contact mode that moves the object needs forces the cables cannot give")
    limits = _variant_limits(planner.sc)
    if limits:
        return f"no motion leaves it within the variant's limits ({limits}; change them to allow more): {detail}"
    return f"no motion leaves it ({detail})"


def _variant_limits(scenario: Scenario) -> str:
    """What the variant itself rules out, for a refusal of motion: its env_modes where they are not
    all four, and require_contact ("" when it rules out nothing)."""
    parts = []
    if set(scenario.env_modes) != set(ENV_MODES):
        parts.append(f"env_modes allows only {', '.join(scenario.env_modes)}")
    if scenario.require_contact:
        parts.append("require_contact keeps the object touching")
    return "; ".join(parts)
