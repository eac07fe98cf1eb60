"""Quasi-static mechanics of the object, cables and drones (report chapter 3).

- grasp map (3.11)-(3.14),
- contact-mode enumeration (section 4.2, n_modes = 4^n_env * 2^n_att),
- the force problem (3.17)-(3.21) and the velocity problem (3.22)-(3.25),
- inverse configuration (3.16) and thrust (3.15) with the drone limits of 3.2.3.

Strict inequalities. The report's QPs have strict inequalities, which a QP
solver cannot express. They become non-strict with a margin:
``lambda_y >= FORCE_MARGIN`` for a pushing environment contact and
``lambda_y <= -FORCE_MARGIN`` for a strained cable (1 mN), and
``v_y >= VELOCITY_MARGIN``, ``+-v_x >= VELOCITY_MARGIN`` for separating and
sliding contacts (1 mm/s at the body twist scale of (3.8) with dt = 1 s).
The friction cone of a fixed contact, ``-mu lambda_y < lambda_x < mu
lambda_y``, is kept non-strict: a force on the cone's edge still sticks in
the limit, and the strict form would forbid mu = 0.

Loose cables. (3.16) needs a force direction, which a loose cable has not.
A loose drone keeps its previous position when that is still within cable
length of its attachment point and valid; otherwise it hovers at
``SLACK_FRACTION`` of the cable length from the attachment point: straight
above it, or where that is not free (the face is vertical and the object
above the point), halfway between up and the face's outward normal, or along
that normal. Either way its distance to the attachment point is at most the
cable length and its thrust is its own weight.

Drone bodies. A drone is a disc of its model's radius: the placement of
(3.16) must keep the discs clear of everything and of each other, taut cables
must not cross or pass through anything, and the drones' straight flight from
one waypoint's placement to the next must keep them apart (bodies.py). Loose
drones are placed after the taut ones, clear of them.
"""
from __future__ import annotations

import contextlib
import itertools
import math
from dataclasses import dataclass
from typing import Iterator, List, Optional, Sequence, Tuple

import numpy as np

from .bodies import Bodies
from .contacts import Contact, ContactDetector, attachment_contacts
from . import modes as md
from .memo import Memo
from .qp import QPSolver
from .scenario import ATT_MODES, ENV_MODES, Scenario
from .se2 import rotation

FORCE_MARGIN = 1e-3
VELOCITY_MARGIN = 1e-3
SLACK_FRACTION = 0.9
SLACK_FAN = math.radians(30.0)
"""rad: the spacing of the directions a loose drone tries when up, its face's normal and halfway
between them are not free (mechanics.Mechanics._slack_position)."""
_SLACK_FAN_ANGLES = [s * k * SLACK_FAN for k in range(1, int(round(math.pi / 2 / SLACK_FAN)) + 1) for s in (1, -1)]

Modes = Tuple[str, ...]
MEMO_SIZE = 8192
_EYE3 = np.eye(3)


# --------------------------------------------------------------------------- grasp map

def contact_transform(p, n) -> np.ndarray:
    """(3.11): g_BC of the contact frame at point p with normal n (into the object), body frame."""
    return np.array([[n[1], n[0], p[0]], [-n[0], n[1], p[1]], [0.0, 0.0, 1.0]])


def contact_map(p, n) -> np.ndarray:
    """(3.12): G_i = Ad^T_{g_BC^-1} [I2; 0], mapping lambda_i (contact frame) to the body wrench.

    Written out: the force R_BC lambda_i and its moment p x (R_BC lambda_i) about the body
    origin, so G_i = [R_BC; p_x R_BC[1] - p_y R_BC[0]] (the product of (3.10)-(3.12) is tested
    equal)."""
    return grasp_map([Contact("environment", np.asarray(p, float), np.asarray(n, float))])


def grasp_map(contacts: Sequence[Contact]) -> np.ndarray:
    """(3.13): G = [G_1, ..., G_n], so that F^B = G lambda and v_c = G^T v_b (3.14); each G_i as
    in :func:`contact_map`."""
    G = np.zeros((3, 2 * len(contacts)))
    for i, c in enumerate(contacts):
        (px, py), (n0, n1) = c.point, c.normal
        G[:, 2 * i] = (n1, -n0, -px * n0 - py * n1)
        G[:, 2 * i + 1] = (n0, n1, px * n1 - py * n0)
    return G


def contact_rotation(n) -> np.ndarray:
    """R_BC of (3.11): columns are the contact frame's x axis and normal (y axis), body frame."""
    return np.array([[n[1], n[0]], [-n[0], n[1]]])


def body_mass_matrix(obj) -> np.ndarray:
    """The object's inertia for a body twist (v_x, v_y, omega) at the body origin, body frame: kinetic
    energy 1/2 v^T M v, with the centre of mass c and the inertia about it of the homogeneous
    polygons."""
    cx, cy = obj.com
    return obj.mass * np.array([[1.0, 0.0, -cy], [0.0, 1.0, cx], [-cy, cx, cx * cx + cy * cy]]) \
        + np.diag([0.0, 0.0, obj.inertia])


def external_wrench(q, scenario: Scenario) -> np.ndarray:
    """F_e^B(q) of (3.19): the object's weight at its centre of mass, as a body-frame wrench."""
    r = rotation(q[2])
    f = r.T @ np.array([0.0, -scenario.obj.mass * scenario.gravity])
    com = scenario.obj.com
    return np.array([f[0], f[1], com[0] * f[1] - com[1] * f[0]])


# --------------------------------------------------------------------------- modes

def iter_modes(n_env: int, n_att: int, env_modes: Sequence[str] = ENV_MODES,
               require_contact: bool = False) -> Iterator[Modes]:
    """All contact-mode combinations (section 4.2), one at a time: environment modes, then attachment
    modes (4^n_env 2^n_att of them: the report's enumeration, never held in memory at once).

    ``env_modes`` restricts the environment modes a scenario allows; with
    ``require_contact`` a combination in which every environment contact
    separates is left out (the object must keep touching the environment).
    """
    env = [m for m in ENV_MODES if m in env_modes]
    for e in itertools.product(env, repeat=n_env):
        if require_contact and n_env and all(m == "separate" for m in e):
            continue
        for a in itertools.product(ATT_MODES, repeat=n_att):
            yield tuple(e) + tuple(a)


def enumerate_modes(n_env: int, n_att: int, env_modes: Sequence[str] = ENV_MODES,
                    require_contact: bool = False) -> List[Modes]:
    """:func:`iter_modes` as a list (for few contacts)."""
    return list(iter_modes(n_env, n_att, env_modes, require_contact))


#: Up to this many cables every attachment-mode combination is tried (2^n of them, in order of
#: preference); beyond it a bounded list (:meth:`Mechanics.attachment_candidates`).
ATT_EXHAUSTIVE = 4
#: A motionless hold tries every fixed/separate and strained/loose combination up to this many.
HOLD_EXHAUSTIVE = 64
#: rad: with ``lean_cables``, how far a cable is leaned from its least-norm direction, in order...
LEAN_ANGLES = (0.25, -0.25, 0.5, -0.5, 0.75, -0.75, 1.0, -1.0, 1.25, -1.25)
#: ... of which at most this many that give the drone room are solved for (the nearest first).
LEAN_TRIES = 4
#: With ``lean_cables``, where several drones have no room: at most this many combinations of their
#: leaned cables (each a force problem).
LEAN_COMBINATIONS = 2


# --------------------------------------------------------------------------- state at a pose

@dataclass
class PoseState:
    """Contacts and grasp map at one object pose (``update-simulator-information``)."""
    q: np.ndarray
    env: List[Contact]
    att: List[Contact]
    G: np.ndarray
    F_e: np.ndarray
    max_depth: float
    key: bytes = b""  # problem_key(q, env): the force and velocity results here are memoised under it

    @property
    def contacts(self) -> List[Contact]:
        return self.env + self.att


def problem_key(q, env: Sequence[Contact]) -> bytes:
    """The data of the force problem (3.20), the least-thrust objective and the velocity problem
    (3.22)-(3.24) at pose q: the angle (F_e of (3.19) and the cable maps turn with it) and each
    environment contact's body-frame point, normal and friction (G of (3.13)); the attachments
    are the scenario's. Not x and y: poses one translation apart with the same contacts (a slide
    on a flat surface, a carry through the air) pose the same problems. Rounded to 1e-9 (m, rad),
    so the round-off of the contact detection does not tell them apart; a problem read for one
    from the other is off by that much, far within the QP's FEASIBILITY_TOL."""
    data = [float(q[2])] + [v for c in env for v in (*c.point, *c.normal, c.mu)]
    return np.round(np.array(data), 9).tobytes()


def _memoised(memo, state: PoseState, what: tuple, compute):
    """compute() once per (state, what) in memo (what: the modes, or the parameters of the
    problem); a state made by hand, not by Mechanics.state, has no key and is computed every time."""
    if not state.key:
        return compute()
    key = (state.key, what)
    if key not in memo:
        memo.put(key, compute())
    return memo.get(key)


def cable_force_maps(state: PoseState) -> List[np.ndarray]:
    """For each drone j, the (2, 2n) matrix S_j with f_j = S_j lambda: its cable's force on the
    object in the world frame (R_WB R_BC of (3.11) on the attachment's lambda)."""
    n, n_env = 2 * len(state.contacts), len(state.env)
    r = rotation(state.q[2])
    out = []
    for j, c in enumerate(state.att):
        S = np.zeros((2, n))
        S[:, 2 * (n_env + j):2 * (n_env + j) + 2] = r @ contact_rotation(c.normal)
        out.append(S)
    return out


def force_constraints(state: PoseState, modes: Modes, reserve: float = 0.0):
    """(3.17), (3.18), (3.19) as the system (3.20): A lambda = b, C lambda >= l.

    Per contact i (lambda_i = (x, y) in its frame): separate or loose, x = y = 0; fixed,
    y >= margin and -mu y <= x <= mu y; right-slide (left-slide), x = -mu y (x = mu y) and
    y >= margin; strained, -y >= margin. With ``reserve`` r, a fixed contact's cone is
    narrowed to (1 - r) mu."""
    n = 2 * len(state.contacts)
    eq, ineq = [], []  # (contact, coefficient of x, coefficient of y, bound)
    for i, (c, m) in enumerate(zip(state.contacts, modes)):
        mu = c.mu
        if m in ("separate", "loose"):
            eq += [(i, 1.0, 0.0), (i, 0.0, 1.0)]
        elif m == "fixed":
            mu_s = mu * (1.0 - reserve)
            ineq += [(i, 0.0, 1.0, FORCE_MARGIN), (i, -1.0, mu_s, 0.0), (i, 1.0, mu_s, 0.0)]
        elif m == "right-slide":
            eq.append((i, 1.0, mu))
            ineq.append((i, 0.0, 1.0, FORCE_MARGIN))
        elif m == "left-slide":
            eq.append((i, -1.0, mu))
            ineq.append((i, 0.0, 1.0, FORCE_MARGIN))
        elif m == "strained":
            ineq.append((i, 0.0, -1.0, FORCE_MARGIN))
        elif m == "rest":  # relaxed_modes: fixed, or carrying nothing
            ineq += [(i, 0.0, 1.0, 0.0), (i, -1.0, mu, 0.0), (i, 1.0, mu, 0.0)]
        elif m == "pull":  # relaxed_modes: strained, or slack
            ineq.append((i, 0.0, -1.0, 0.0))
        else:
            raise ValueError(f"contact {i}: unknown mode {m!r}")
    A = np.zeros((3 + len(eq), n))
    A[:3] = state.G
    for r, (i, cx, cy) in enumerate(eq, start=3):
        A[r, 2 * i], A[r, 2 * i + 1] = cx, cy
    C = np.zeros((len(ineq), n))
    for r, (i, cx, cy, _) in enumerate(ineq):
        C[r, 2 * i], C[r, 2 * i + 1] = cx, cy
    b = np.zeros(3 + len(eq))
    b[:3] = -state.F_e
    return A, b, C, np.array([row[3] for row in ineq], float)


# (3.22)-(3.24) per environment contact mode, on the contact velocity (v_cx, v_cy) = G_i^T v_o:
# the components that are zero, and (component, sign) with sign * component >= VELOCITY_MARGIN.
_VELOCITY_ROWS = {
    "separate": ((), ((1, 1.0),)),
    "fixed": ((0, 1), ()),
    "right-slide": ((1,), ((0, 1.0),)),
    "left-slide": ((1,), ((0, -1.0),)),
}


def velocity_constraints(state: PoseState, modes: Modes):
    """(3.22)-(3.24): A v_o = b, C v_o >= l, with v_c = G^T v_o (3.14) of the environment contacts."""
    zero, rows, signs = [], [], []
    for i, m in enumerate(modes[:len(state.env)]):
        if m not in _VELOCITY_ROWS:
            raise ValueError(f"environment contact {i}: unknown mode {m!r}")
        z, positive = _VELOCITY_ROWS[m]
        zero += [2 * i + k for k in z]
        for k, sign in positive:
            rows.append(2 * i + k)
            signs.append(sign)
    GT = state.G.T  # row 2i + k: v_cx (k = 0) or v_cy (k = 1) of contact i
    A = GT[zero] if zero else np.zeros((0, 3))
    C = GT[rows] * np.array(signs)[:, None] if rows else np.zeros((0, 3))
    return A, np.zeros(len(zero)), C, np.full(len(rows), VELOCITY_MARGIN)


def modes_admitting(state: PoseState, v, tol: float = 1e-8) -> List[set]:
    """Per environment contact, the modes whose velocity constraints (3.22)-(3.24) the body twist
    v itself meets to within tol: for modes made of these, (3.25) returns v."""
    vc = state.G[:, :2 * len(state.env)].T @ np.asarray(v, float)
    out = []
    for i in range(len(state.env)):
        u = vc[2 * i:2 * i + 2]
        out.append({m for m, (zero, positive) in _VELOCITY_ROWS.items()
                    if all(abs(u[k]) <= tol for k in zero) and
                    all(sign * u[k] >= VELOCITY_MARGIN - tol for k, sign in positive)})
    return out


@dataclass
class DroneState:
    """Drone positions (3.16), thrusts (3.15) and, when a limit is broken, the reason."""
    positions: np.ndarray  # (N, 2) world
    thrusts: np.ndarray  # (N, 2) world
    cable_forces: np.ndarray  # (N, 2) world, force of each cable on the object
    reason: Optional[str] = None
    over_limit: bool = False  # the reason is a thrust or tilt limit (other forces may respect it)

    @property
    def valid(self) -> bool:
        return self.reason is None


class Mechanics:
    """The report's ConstraintCalculator (4.1.6) for one scenario."""

    def __init__(self, scenario: Scenario, solver: Optional[QPSolver] = None, lean_cables: bool = False):
        self.scenario = scenario
        self.solver = solver or QPSolver()
        self.lean_cables = lean_cables  # hold_forces: lean a cable whose drone has no room where it points
        self.detector = ContactDetector(scenario)
        self.att = attachment_contacts(scenario)
        self.bodies = Bodies(scenario)
        self._cable_lengths = np.array([d.cable_length for d in scenario.drones], float)
        self._drone_weights = np.array([[0.0, d.mass * scenario.gravity] for d in scenario.drones]).reshape(-1, 2)
        obj = scenario.obj
        self._states = Memo(MEMO_SIZE)
        self._forces = Memo(MEMO_SIZE)
        self._force_reductions = Memo(MEMO_SIZE)
        self._thrust_objectives = Memo(MEMO_SIZE)
        self._velocity = Memo(MEMO_SIZE)
        self._motion_modes = Memo(MEMO_SIZE)
        self._unleaned = Memo(MEMO_SIZE)  # (pose, modes) where no leaned cable gave room
        self._refusal: Optional[Tuple[float, str]] = None  # closest_refusal: (excess, reason)
        self._watching = False  # inside watching_refusals
        self._mass_matrix = body_mass_matrix(obj)  # per scenario

    def state(self, q) -> PoseState:
        """Contacts, grasp map and external wrench at pose q (memoised by pose: a state is read-only)."""
        q = np.array(q, float)
        key = q.tobytes()
        st = self._states.get(key)
        if st is None:
            cs = self.detector.detect(q)
            contacts = cs.contacts + self.att
            st = PoseState(q, cs.contacts, self.att, grasp_map(contacts), external_wrench(q, self.scenario),
                           cs.max_depth, problem_key(q, cs.contacts))
            self._states.put(key, st)
        return st

    def modes(self, state: PoseState, env_modes=None, require_contact=None) -> Iterator[Modes]:
        """The report's enumeration (section 4.2) at the state, one combination at a time."""
        sc = self.scenario
        return iter_modes(len(state.env), len(state.att), sc.env_modes if env_modes is None else env_modes,
                          sc.require_contact if require_contact is None else require_contact)

    def attachment_candidates(self, state: PoseState, env_modes: Tuple[str, ...],
                              previous: Optional[Tuple[str, ...]] = None) -> List[Tuple[str, ...]]:
        """Attachment modes to try with the given environment modes, in order of preference: the
        previous edge's, then the most strained first. Up to ATT_EXHAUSTIVE cables, every
        combination; beyond, a list that grows linearly: all strained, the modes the relaxed force
        problem picks (:meth:`relaxed_modes`), and all strained but one."""
        n = len(state.att)
        if n <= ATT_EXHAUSTIVE:
            combos = sorted(itertools.product(ATT_MODES, repeat=n), key=lambda c: -sum(m == "strained" for m in c))
        else:
            relaxed = self.relaxed_modes(state, env_modes)
            combos = [("strained",) * n] + ([relaxed[len(env_modes):]] if relaxed else []) + \
                [("strained",) * j + ("loose",) + ("strained",) * (n - j - 1) for j in range(n)]
        if previous is not None and len(previous) == n:
            combos = [tuple(previous)] + [c for c in combos if c != tuple(previous)]
        return list(dict.fromkeys(combos))

    def relaxed_modes(self, state: PoseState, env_modes: Optional[Tuple[str, ...]] = None) -> Optional[Modes]:
        """The modes the force problem picks by itself: (3.21) with every cable pulling or slack
        (lambda_y <= 0, no margin) and, without ``env_modes``, every environment contact pressing or
        not (fixed with lambda_y >= 0); a cable or contact whose force is below FORCE_MARGIN is then
        loose or separate. One QP instead of trying every combination; None when nothing holds."""
        env = tuple(env_modes) if env_modes is not None else ("rest",) * len(state.env)
        lam = self.solve_forces(state, env + ("pull",) * len(state.att))
        if lam is None:
            return None
        n_env = len(state.env)
        out = []
        for i, m in enumerate(env):
            out.append(("separate" if lam[2 * i + 1] < FORCE_MARGIN else "fixed") if m == "rest" else m)
        for j in range(len(state.att)):
            out.append("loose" if -lam[2 * (n_env + j) + 1] < FORCE_MARGIN else "strained")
        return tuple(out)

    def motion_modes(self, state: PoseState, env_modes=None, require_contact=None) -> List[Tuple[str, ...]]:
        """The environment modes at the state that admit a motion (modes.motion_modes: polynomial in
        the number of contacts), those the scenario allows (or ``env_modes``, ``require_contact``), in
        the report's enumeration order; memoised per state."""
        sc = self.scenario
        found = _memoised(self._motion_modes, state, "motion", lambda: md.motion_modes(state.G, len(state.env)))
        return md.ordered(found, sc.env_modes if env_modes is None else env_modes,
                          sc.require_contact if require_contact is None else require_contact)

    def force_reduction(self, state: PoseState, modes: Modes):
        """The constraints (3.20) of the modes with the equalities eliminated (qp.Reduced, None when
        they contradict), memoised per state and modes: least-norm (3.21) and least-thrust forces
        at one state and modes share one elimination."""
        return _memoised(self._force_reductions, state, modes,
                         lambda: self.solver.reduce(*force_constraints(state, modes)))

    def solve_forces(self, state: PoseState, modes: Modes) -> Optional[np.ndarray]:
        """(3.21): the contact forces of least norm that hold the object in the given modes
        (memoised per state and modes)."""
        lam = _memoised(self._forces, state, modes, lambda: self._least_norm(self.force_reduction(state, modes)))
        return None if lam is None else lam.copy()

    def _least_norm(self, red) -> Optional[np.ndarray]:
        """The least-norm point (3.21) of constraints reduced by QPSolver.reduce (None: none, or the
        reduction found them contradictory)."""
        if red is None:
            return None
        n = len(red.x0)
        return self.solver.solve_reduced(red, np.eye(n), np.zeros(n))

    def solve_forces_within_limits(self, state: PoseState, modes: Modes) -> Optional[np.ndarray]:
        """(3.21) with the drone limits of section 3.2.3 as constraints: the least-norm forces of the
        modes whose thrusts (3.15) lie within max_thrust and max_tilt (:func:`thrust_sector_rows`, a
        polygon inside the limits), or None (memoised per state and modes)."""
        def within():
            A, b, C, l = force_constraints(state, modes)
            rows, bounds = [C], [l]
            g = self.scenario.gravity
            for j, (S, d) in enumerate(zip(cable_force_maps(state), self.scenario.drones)):
                if modes[len(state.env) + j] != "strained":
                    continue
                N, lo = thrust_sector_rows(d.max_thrust, d.max_tilt)
                rows.append(N @ S)  # N (f + m g e_y) >= lo
                bounds.append(lo - N @ np.array([0.0, d.mass * g]))
            return self._least_norm(self.solver.reduce(A, b, np.vstack(rows), np.concatenate(bounds)))
        lam = _memoised(self._forces, state, (modes, "within limits"), within)
        return None if lam is None else lam.copy()

    def hold_forces(self, state: PoseState, modes: Modes, previous: Optional[np.ndarray] = None):
        """The forces (3.21) of the modes and their drones: the least-norm forces, or where those ask a
        drone for more thrust or tilt than it has, the least-norm forces within the limits
        (:meth:`solve_forces_within_limits`). (lambda, DroneState), or None when no forces hold."""
        lam = self.solve_forces(state, modes)
        if lam is None:
            return None
        ds = self.drones(state, modes, lam, previous)
        if ds.over_limit:
            within = self.solve_forces_within_limits(state, modes)
            if within is not None:
                return within, self.drones(state, modes, within, previous)
        if self.lean_cables and not ds.valid and not ds.over_limit:
            key = (np.asarray(state.q, float).tobytes(), modes)  # the pose itself: room depends on where it is
            if key not in self._unleaned:
                leaned = self._leaned(state, modes, lam, previous)
                if leaned is not None:
                    return leaned
                self._unleaned.put(key, True)
        return lam, ds

    def _leaned(self, state: PoseState, modes: Modes, lam: np.ndarray, previous: Optional[np.ndarray]):
        """Forces of the modes with strained cables leaned by LEAN_ANGLES from where the least-norm
        forces point them (:meth:`solve_forces_towards`), towards room: a drone that has none there
        has its disc or its cable in the environment or the object (against a wall, under an
        overhang). First the cable of the first such drone alone (the others as they are), at the
        first LEAN_TRIES angles that give it room; where that leaves no valid placement and more
        than one drone has no room, every such cable at once, at most LEAN_COMBINATIONS
        combinations of their angles that give each room (the drones under a ceiling or a shelf).
        The first whose drones are valid, as (lambda, DroneState), or None (remembered per pose and
        modes: not tried again)."""
        forces = self.cable_forces(state, modes, lam)
        norm = np.hypot(forces[:, 0], forces[:, 1])
        units = forces / np.where(norm > 0.0, norm, 1.0)[:, None]
        attach = state.q[:2] + state_attachments(state) @ rotation(state.q[2]).T
        n_env = len(state.env)

        def room(j, u) -> bool:  # drone j a cable length along u: its disc and its cable clear
            p = attach[j] + self._cable_lengths[j] * u
            return self.bodies.drone_clear(j, p, state.q) and not self.bodies.cable_in_environment(attach[j], p)

        def placed(directions):
            leaned = self.solve_forces_towards(state, modes, directions)
            if leaned is None:
                return None
            ds = self.drones(state, modes, leaned, previous)
            return (leaned, ds) if ds.valid else None

        blocked = [j for j in range(len(state.att))
                   if modes[n_env + j] == "strained" and norm[j] > 0.0 and not room(j, units[j])]
        if not blocked:
            return None
        turned = {j: [rotation(a) @ units[j] for a in LEAN_ANGLES] for j in blocked}
        first = blocked[0]
        roomy_first = [u for u in turned[first] if room(first, u)]  # elsewhere no forces to look for
        for u in roomy_first[:LEAN_TRIES]:
            directions = units.copy()
            directions[first] = u
            found = placed(directions)
            if found is not None:
                return found
        if len(blocked) < 2:
            return None
        roomy = [roomy_first] + [[u for u in turned[j] if room(j, u)] for j in blocked[1:]]
        for combination in itertools.islice(itertools.product(*roomy), LEAN_COMBINATIONS):
            directions = units.copy()
            for j, u in zip(blocked, combination):
                directions[j] = u
            found = placed(directions)
            if found is not None:
                return found
        return None

    def solve_forces_reserved(self, state: PoseState, modes: Modes, reserve: float) -> Optional[np.ndarray]:
        """(3.21) with every fixed contact's force within (1 - reserve) mu of its normal force
        instead of mu (:func:`force_constraints`), or None."""
        return self._least_norm(self.solver.reduce(*force_constraints(state, modes, reserve)))

    def solve_forces_towards(self, state: PoseState, modes: Modes, directions: np.ndarray,
                             eps: float = 1e-6) -> Optional[np.ndarray]:
        """(3.21) with another objective: the forces whose cable forces point as close as possible
        along the given world directions (one unit vector per drone), least norm among those.

        min sum_j |f_j - t_j u_j|^2 + eps |lambda|^2 over (lambda, t >= 0), f_j the cable force of
        drone j in the world frame; the constraints of the modes as in (3.20)."""
        A, b, C, l = force_constraints(state, modes)
        n, m = A.shape[1], len(state.att)
        H = 2.0 * eps * np.eye(n + m)
        for j, S in enumerate(cable_force_maps(state)):
            rows = np.zeros((2, n + m))
            rows[:, :n] = S
            rows[:, n + j] = -np.asarray(directions[j], float)
            H += 2.0 * rows.T @ rows
        A2 = np.hstack([A, np.zeros((A.shape[0], m))])
        C2 = np.vstack([np.hstack([C, np.zeros((C.shape[0], m))]), np.hstack([np.zeros((m, n)), np.eye(m)])])
        l2 = np.concatenate([l, np.zeros(m)])
        x = self.solver.solve(H, np.zeros(n + m), A2, b, C2, l2)
        return None if x is None else x[:n]

    def solve_forces_min_thrust(self, state: PoseState, modes: Modes, eps: float = 1e-4) -> Optional[np.ndarray]:
        """(3.21) with the drones' effort as the objective: the contact forces of the given modes
        (constraints (3.20)) that minimise sum_j |T_j|^2 + eps |lambda|^2, T_j = f_j + m_j g e_y the
        thrust (3.15) of drone j and f_j its cable's force in the world frame. The environment
        then carries what it can; a loose cable's force is zero by its mode."""
        red = self.force_reduction(state, modes)
        if red is None:
            return None

        def objective():  # the same for every mode at the state
            n = len(red.x0)
            H = 2.0 * eps * np.eye(n)
            g = np.zeros(n)
            for S, d in zip(cable_force_maps(state), self.scenario.drones):
                H += 2.0 * S.T @ S
                g += 2.0 * S.T @ np.array([0.0, d.mass * self.scenario.gravity])
            return H, g
        return self.solver.solve_reduced(red, *_memoised(self._thrust_objectives, state, (eps,), objective))

    def solve_velocity(self, state: PoseState, modes: Modes, v_d) -> Optional[np.ndarray]:
        """(3.25): the body twist closest to v_d that the environment modes allow. The reduced
        constraints are memoised per state and modes: only the objective changes with v_d."""
        red = _memoised(self._velocity, state, modes,
                        lambda: self.solver.reduce(*velocity_constraints(state, modes)))
        return None if red is None else self.solver.solve_reduced(red, _EYE3, -np.asarray(v_d, float))

    def mass_matrix(self) -> np.ndarray:
        """The object's inertia for a body twist (v_x, v_y, omega) at the body origin: kinetic energy
        1/2 v^T M v, with the centre of mass c and the inertia about it of the homogeneous polygons
        (computed once per scenario)."""
        return self._mass_matrix.copy()

    def solve_quasi_dynamic(self, state: PoseState, modes: Modes, v_d, h: float,
                            eps: float = 1e-4) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """The quasi-dynamic step (6.1) with time step h: (v_o, lambda) or None.

        (3.19) becomes M v_o / h = G lambda + F_e: the object starts the step at
        rest and the unbalanced wrench gives it the body twist v_o (velocity
        products vanish at rest). One QP over (v_o, lambda): the twist closest
        to v_d, least-norm forces (weight eps), the contact modes' force
        constraints (3.17)-(3.18) and velocity constraints (3.22)-(3.24).
        """
        A_f, b_f, C_f, l_f = force_constraints(state, modes)
        A_v, b_v, C_v, l_v = velocity_constraints(state, modes[:len(state.env)])
        n = A_f.shape[1]
        z = lambda rows, cols: np.zeros((rows, cols))
        dyn = np.hstack([-self._mass_matrix / h, state.G])  # G lambda - M v / h = -F_e
        A = np.vstack([dyn, np.hstack([z(A_f.shape[0] - 3, 3), A_f[3:]]), np.hstack([A_v, z(A_v.shape[0], n)])])
        b = np.concatenate([b_f, b_v])
        C = np.vstack([np.hstack([z(C_f.shape[0], 3), C_f]), np.hstack([C_v, z(C_v.shape[0], n)])])
        l = np.concatenate([l_f, l_v])
        H = np.diag(np.concatenate([np.ones(3), np.full(n, eps)]))
        g = np.concatenate([-np.asarray(v_d, float), np.zeros(n)])
        x = self.solver.solve(H, g, A, b, C, l)
        return None if x is None else (x[:3], x[3:])

    def static_modes(self, state: PoseState) -> Modes:
        """The report's validity modes: every environment contact fixed, every cable strained."""
        return ("fixed",) * len(state.env) + ("strained",) * len(state.att)

    def end_hold(self, state: PoseState, modes: Optional[Modes], previous: Optional[np.ndarray],
                 previous_pose=None, max_jump: float = math.inf):
        """The motionless hold (:meth:`static_hold`) at the end of an edge: the plan's last waypoint.

        ``previous`` are the drones of the edge into the state (placed where it starts, at
        ``previous_pose``) and ``modes`` its modes. A loose cable of the hold keeps its drone where
        the edge's motion leaves it (:meth:`carried`), not where the edge started: a drone that
        pulled the load along its last edge has moved with it, and a hold with its drone still at
        the edge's start would have the load moved by a slack cable (docs/decisions.md, "The last
        waypoint's hold where the last motion ends")."""
        keep = self.carried(state, modes, previous, previous_pose)
        return self.static_hold(state, previous, max_jump, previous_pose, keep=keep)

    def carried(self, state: PoseState, modes: Optional[Modes], previous: Optional[np.ndarray],
                previous_pose=None) -> Optional[np.ndarray]:
        """Where an edge's motion from ``previous_pose`` to the state leaves its drones ``previous``:
        a drone whose cable the edge strains follows its hook (its cable's direction kept), 1 um
        inside its cable's length (slack enough for a loose cable, :meth:`drones`); a loose one
        stays. ``previous`` itself where there is no edge (the root, or no modes)."""
        if previous is None or previous_pose is None or modes is None:
            return previous
        att = state_attachments(state)
        cables = modes[len(modes) - len(att):]  # the edge's contacts may not be the state's: the cables are
        q0 = np.asarray(previous_pose, float)
        hooks0 = q0[:2] + att @ rotation(q0[2]).T
        hooks1 = state.q[:2] + att @ rotation(state.q[2]).T
        out = np.array(previous, float)
        for j in range(len(att)):
            if cables[j] != "strained":
                continue
            r = out[j] - hooks0[j]
            norm = math.hypot(r[0], r[1])
            scale = min(1.0, (self._cable_lengths[j] - 1e-6) / norm) if norm > 0.0 else 1.0
            out[j] = hooks1[j] + r * scale
        return out

    def static_hold(self, state: PoseState, previous: Optional[np.ndarray] = None, max_jump: float = math.inf,
                    previous_pose=None, keep: Optional[np.ndarray] = None):
        """A motionless equilibrium at the state within the drone limits: (modes, lambda, DroneState) or None.

        Modes tried: every environment contact fixed and every cable strained
        first, then every combination of fixed/separate and strained/loose (up to
        HOLD_EXHAUSTIVE of them; beyond, the relaxed problem's choice, :meth:`relaxed_modes`).
        With previous drone positions, the flight from them must be valid (:meth:`flight_ok`; with
        ``previous_pose``, the object's pose where the drones were there, clear of the object too).
        A loose cable's drone stays at ``keep`` (default ``previous``) where it can.
        """
        first = self.static_modes(state)
        n_env, n_att = len(state.env), len(state.att)
        if 2 ** (n_env + n_att) <= HOLD_EXHAUSTIVE:
            others = [m for m in enumerate_modes(n_env, n_att, ("fixed", "separate")) if m != first]
        else:  # the modes the relaxed problem picks, its environment with each cable's alternatives
            relaxed = self.relaxed_modes(state)
            others = [] if relaxed is None else [relaxed[:n_env] + att for att in
                                                 self.attachment_candidates(state, relaxed[:n_env], relaxed[n_env:])]
        keep = previous if keep is None else keep
        for modes in [first] + others:
            held = self.hold_forces(state, modes, keep)
            if held is None:
                continue
            lam, ds = held
            if ds.valid and (previous is None or self.flight_ok(previous, ds.positions, max_jump,
                                                                previous_pose, state.q)):
                return modes, lam, ds
        return None

    def flight_ok(self, a: np.ndarray, b: np.ndarray, max_jump: float = math.inf, qa=None, qb=None) -> bool:
        """The drones may fly straight from positions a to b between two waypoints: none moves more
        than max_jump, no two come closer than their bodies allow on the way, and none flies through
        the environment, nor (given the object's poses qa at a and qb at b) through the object,
        and no cable sweeps through the environment on the way (bodies.Bodies.flight_problem)."""
        return (max_jump == math.inf or drone_jump(a, b) <= max_jump) and \
            self.bodies.flight_problem(a, b, qa, qb) is None

    def world_forces(self, state: PoseState, lam: np.ndarray, first: int = 0) -> np.ndarray:
        """The force on the object in the world frame of each contact from index ``first`` on
        (environment contacts, then cables), (n - first, 2): R_WB R_BC lambda_i (3.11), all at once."""
        contacts = state.contacts[first:]
        if not contacts:
            return np.zeros((0, 2))
        n = np.array([c.normal for c in contacts], float)
        lx, ly = np.asarray(lam, float)[2 * first:2 * len(state.contacts)].reshape(-1, 2).T
        bx, by = n[:, 1] * lx + n[:, 0] * ly, n[:, 1] * ly - n[:, 0] * lx  # R_BC lambda, body frame
        c, s = math.cos(state.q[2]), math.sin(state.q[2])
        return np.stack([c * bx - s * by, s * bx + c * by], axis=1)

    def object_polygons_world(self, q) -> List[np.ndarray]:
        r = rotation(q[2])
        return [poly @ r.T + q[:2] for poly in self.scenario.obj.polygons]

    def cable_forces(self, state: PoseState, modes: Modes, lam: np.ndarray) -> np.ndarray:
        """Each cable's force on the object in the world frame, (N, 2): none on a loose cable."""
        n_env = len(state.env)
        forces = self.world_forces(state, lam, n_env)
        for j in range(len(forces)):
            if modes[n_env + j] != "strained":
                forces[j] = 0.0
        return forces

    def thrusts(self, state: PoseState, modes: Modes, lam: np.ndarray) -> np.ndarray:
        """(3.15) of every drone, (N, 2): the force its cable pulls the object with plus its weight, as in
        :meth:`drones`, without placing the drones."""
        return self.cable_forces(state, modes, lam) + self._drone_weights

    def drones(self, state: PoseState, modes: Modes, lam: np.ndarray,
               previous: Optional[np.ndarray] = None) -> DroneState:
        """Inverse configuration (3.16), thrusts (3.15), the limits of section 3.2.3 and the drone
        bodies (bodies.Bodies.placement_problem). Taut drones first, then loose ones clear of them."""
        sc = self.scenario
        q = state.q
        r = rotation(q[2])
        n_env = len(state.env)
        forces = self.cable_forces(state, modes, lam)
        n = len(sc.drones)
        attach = q[:2] + state_attachments(state) @ r.T
        taut = [modes[n_env + j] == "strained" for j in range(n)]
        # the taut drones all at once: a cable length from the attachment along the cable force
        norm = np.hypot(forces[:, 0], forces[:, 1])
        positions = attach + self._cable_lengths[:, None] * forces / np.where(norm > 0.0, norm, 1.0)[:, None]
        placed = [j for j in range(n) if taut[j]]
        for j, (d, c) in enumerate(zip(sc.drones, state.att)):
            if taut[j]:
                continue
            p_w = attach[j]
            keep = previous is not None and \
                math.hypot(previous[j][0] - p_w[0], previous[j][1] - p_w[1]) <= d.cable_length - 1e-9
            if keep and self._position_free(j, previous[j], q, positions, placed, p_w):
                positions[j] = previous[j]
            else:
                positions[j] = self._slack_position(j, p_w, -(r @ c.normal), d.cable_length, q, positions, placed)
            placed.append(j)
        thrusts = forces + self._drone_weights  # as thrusts()
        reason, over_limit, worst = None, False, None
        for j, d in enumerate(sc.drones):
            why, over, by = self._limit_violation(j, d, positions[j], thrusts[j], q)
            if why is None:
                continue
            if reason is None:  # the first drone that breaks a limit is the placement's reason
                reason, over_limit = why, over
            if not self._watching:
                break  # the search needs no more than that
            if worst is None or by > worst[0]:  # the one furthest beyond tells how far it is
                worst = (by, why)
        if reason is None:
            reason = self.bodies.placement_problem(q, attach, positions, taut)
            worst = None if reason is None else (math.inf, reason)
        if self._watching and worst is not None and (self._refusal is None or worst[0] < self._refusal[0]):
            self._refusal = (worst[0], f"{worst[1]}, {self.describe_modes(state, modes)}")
        return DroneState(positions, thrusts, forces, reason, over_limit)

    def describe_modes(self, state: PoseState, modes: Modes) -> str:
        """The modes in words, for a refusal: each environment contact's mode and shape, each cable's
        mode, e.g. "with the contacts right-slide on 'floor' (2), the cables strained, loose"."""
        names = [s.name for s in self.scenario.environment]
        env = [f"{m} on {names[c.shape]!r}" if 0 <= c.shape < len(names) else m
               for m, c in zip(modes[:len(state.env)], state.env)]
        grouped = [f"{e} ({env.count(e)})" if env.count(e) > 1 else e for e in dict.fromkeys(env)]
        cables = ", ".join(modes[len(state.env):])
        return (f"with the contacts {', '.join(grouped)}, " if env else "in the air, ") + f"the cables {cables}"

    @contextlib.contextmanager
    def watching_refusals(self) -> Iterator[None]:
        """Within the block, every refused drone placement is weighed (the worst drone of each) and the
        closest kept for :meth:`closest_refusal`; outside it a placement stops at its first broken
        limit, as the search needs."""
        self._refusal, self._watching = None, True
        try:
            yield
        finally:
            self._watching = False

    def closest_refusal(self) -> Optional[str]:
        """Why the drone placement that came closest to valid in the last :meth:`watching_refusals`
        block was refused: the least excess over a thrust or tilt limit (relative: 0.1 is 10% too
        much), the worst drone of each placement; a drone inside something or a body or cable clash
        only where no placement broke just a limit, with what to change. None when none was refused."""
        if self._refusal is None:
            return None
        excess, reason = self._refusal
        if excess == math.inf:  # no drone limit came close: the drones had no room
            reason += (" (no drone had room where its cable must pull from: a hook elsewhere on the object, "
                       "or a pose with room beside or above the hooks)")
        return reason

    def _slack_position(self, j: int, attach: np.ndarray, outward: np.ndarray, cable_length: float, q,
                        positions: np.ndarray, placed: Sequence[int]) -> np.ndarray:
        """Where loose drone j without a usable previous position hovers: SLACK_FRACTION of its cable
        length from the attachment point, straight above it, or where that is not free, halfway
        between up and the face's outward normal, or along that normal, or else the first free one
        of a fan of directions SLACK_FAN apart either side of up down to horizontal (an attachment
        in a corner, against a wall: the first free one, clear of the drones already ``placed``;
        straight above when none is)."""
        up = np.array([0.0, 1.0])
        half = up + outward
        for u in (up, half / max(1e-12, math.hypot(half[0], half[1])), outward):
            p = attach + SLACK_FRACTION * cable_length * u
            if self._position_free(j, p, q, positions, placed, attach):
                return p
        for a in _SLACK_FAN_ANGLES:
            p = attach + SLACK_FRACTION * cable_length * np.array([-math.sin(a), math.cos(a)])
            if self._position_free(j, p, q, positions, placed, attach):
                return p
        return attach + SLACK_FRACTION * cable_length * up

    def _position_free(self, j: int, p, q, positions: Optional[np.ndarray] = None,
                       placed: Sequence[int] = (), attach=None) -> bool:
        """Drone j at world point p is clear of the environment and of the object at q
        (bodies.Bodies.drone_clear), and of the drones already ``placed`` at ``positions``; with
        ``attach`` (world), its cable from there runs clear of both too (a loose cable, taken
        straight as bodies.Bodies.placement_problem does)."""
        radii = self.bodies.radii  # the other drones first: the cheapest test
        if not all(math.hypot(p[0] - positions[i][0], p[1] - positions[i][1]) >= radii[i] + radii[j]
                   for i in placed):
            return False
        if not self.bodies.drone_clear(j, p, q):
            return False
        return attach is None or not (self.bodies.cable_in_environment(attach, p) or
                                      self.bodies.cable_in_object(q, attach, p))

    def _limit_violation(self, j: int, d, pos, thrust, q) -> Tuple[Optional[str], bool, float]:
        """(why drone j at pos with the thrust breaks a limit of section 3.2.3 or is not clear, or None;
        whether it is the thrust or tilt limit; by how much, relative to the limit, inf for a
        position that is not clear)."""
        t = math.hypot(thrust[0], thrust[1])
        if t > d.max_thrust:
            return f"{d.name}: thrust {t:.3f} N above max_thrust {d.max_thrust} N", True, t / d.max_thrust - 1.0
        tilt = math.acos(max(-1.0, min(1.0, thrust[1] / t))) if t > 0 else 0.0
        if tilt > d.max_tilt:
            return (f"{d.name}: tilt {tilt:.3f} rad above max_tilt {d.max_tilt} rad", True,
                    tilt / max(d.max_tilt, 1e-12) - 1.0)
        if not self._position_free(j, pos, q):
            return (f"{d.name}: position {pos.round(3).tolist()}: its body (radius {d.radius:g} m) reaches into "
                    f"{self.bodies.what_is_hit(j, pos, q)}"), False, math.inf
        return None, False, 0.0


#: Chords of the thrust circle in thrust_sector_rows.
SECTOR_CHORDS = 8


def thrust_sector_rows(max_thrust: float, max_tilt: float, chords: int = SECTOR_CHORDS):
    """The drone limits of section 3.2.3, |T| <= max_thrust and tilt <= max_tilt, as linear
    constraints N T >= lo on the thrust T: a polygon inside the circular sector of allowed thrusts
    (its two edges at +-max_tilt from the vertical, and ``chords`` chords of its arc; the chords keep
    within cos(max_tilt / chords) of max_thrust). A tilt limit beyond a quarter turn counts as a
    quarter turn (the allowed sector is no longer convex there; its upper half is)."""
    phi = min(max_tilt, 0.5 * math.pi)
    rows = [(math.cos(phi), math.sin(phi)), (-math.cos(phi), math.sin(phi))]
    lo = [0.0, 0.0]
    half = phi / chords
    for k in range(chords):
        mid = -phi + (2 * k + 1) * half
        rows.append((-math.sin(mid), -math.cos(mid)))  # (sin m, cos m) . T <= max_thrust cos(half)
        lo.append(-max_thrust * math.cos(half))
    return np.array(rows), np.array(lo)


def friction_use(state: PoseState, modes: Modes, lam: np.ndarray) -> float:
    """The largest |f_t| / (mu f_n) over the fixed environment contacts (0 without any): 1 on the edge
    of a friction cone."""
    use = 0.0
    for i, m in enumerate(modes[:len(state.env)]):
        if m == "fixed":
            x, y = lam[2 * i], lam[2 * i + 1]
            use = max(use, abs(x) / max(state.env[i].mu * y, 1e-12))
    return use


def state_attachments(state: PoseState) -> np.ndarray:
    """The attachment points of a state's cables, body frame, (N, 2)."""
    return np.array([c.point for c in state.att]).reshape(-1, 2)


def total_thrust(thrusts) -> float:
    """Sum of the drones' thrust norms at one waypoint, (N, 2) thrusts."""
    return float(np.sum(np.linalg.norm(np.asarray(thrusts), axis=1)))


def drone_jump(a, b) -> float:
    """The largest distance a drone moves between two sets of drone positions, (N, 2) each."""
    d = np.asarray(a) - np.asarray(b)
    return float(np.sqrt((d * d).sum(axis=1)).max())


def tilt_of(thrust) -> float:
    """Banking angle phi = arccos(T_y / |T|) of section 3.2.3."""
    t = float(np.linalg.norm(thrust))
    return math.acos(max(-1.0, min(1.0, thrust[1] / t))) if t > 0 else 0.0
