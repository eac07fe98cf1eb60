"""Flight check: fly a timed plan in a rigid-body simulation (pymunk) and report how it went.

The report's chapter 6 asks for execution in a physics simulator. The world
of the plan document, nothing else:

- the object: one rigid body with the plan's mass, centre of mass and
  moment of inertia about it (``object.inertia``, from the homogeneous
  polygons), its polygons as its shapes;
- the environment: static polygons; pymunk multiplies the two shapes'
  friction coefficients, so a contact has mu = mu_obj * mu_env as in the plan;
- each cable: a rope, a pymunk SlideJoint from the attachment point to the
  drone with maximum length ``cable_length`` (it pulls only when taut);
- each drone: a point body of its mass under gravity, driven by a tracking
  controller

      T = T_k + m a_ref + m_o a_o / n + K_p (p_ref - p) + K_d (v_ref - v)
          + K_o (x_ref - x) + K_od (u_ref - u),

  the feed-forward T_k the plan's thrust (3.15) at the waypoint k the
  segment starts from (its forces move the object along the segment), plus
  the drone's and (for a strained cable, in equal shares over the n strained
  ones) the object's reference acceleration times mass; p_ref, v_ref the
  reference drone trajectory of the timed plan (timing.py: every run of
  segments rest to rest on one profile s(t), through the waypoints between,
  shaped to the load's swing in the air; drones on straight lines, the object
  along each segment's constant body twist (3.7)-(3.8)); x, u the position
  and velocity of the drone's attachment point against the object's
  reference (strained cables only); then saturated to a thrust within
  max_tilt of vertical and at most max_thrust (3.2.3). No integral action:
  where the plan's forces are wrong, the feedback has to make up for them
  the whole time, which is measured.

The simulation steps at ``rate_hz`` (240 by default) over the plan's duration,
then holds the last waypoint for ``settle_s``. Measured along the way
(sampled at ``sample_hz``): the object's pose error against the reference in
the metric (3.9) (max, and final after the hold), each drone's position
error, peak thrust and tilt used, cable tensions, slack events (a cable the
plan strains going slack by more than ``SLACK_TOL``) and contacts the plan did
not have: a ``slip`` (a fixed contact sliding faster than ``SLIP_SPEED``), a
``lift-off`` (a contact the plan keeps that is not there), an ``unplanned
contact`` (a touch where the plan has none, on the object or in the world:
_close). Each event is counted once per
episode of at least ``EVENT_MIN_S``.

The flight passes when the object ends within the goal radius of the goal,
its pose error never exceeds ``max_pose_error``, no drone is more than
``max_drone_error`` from its reference, and the feedback's thrust correction,
averaged over ``CORRECTION_WINDOW_S``, stays within ``max_correction`` of the
feed-forward thrust (the plan's forces hold the object).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from . import se2, timing
from .plan_document import document_problem

SLACK_TOL = 0.005
"""m: a cable shorter than its length by more than this is slack."""
CONTACT_TOL = 0.03
"""m: a simulated contact within this of a planned contact point (object frame) is that contact."""
SLIP_SPEED = 0.02
"""m/s: a planned fixed contact whose object point slides faster than this slips."""
EVENT_MIN_S = 0.05
"""s: an event lasts at least this long to count."""
CORRECTION_WINDOW_S = 1.0
"""s: the thrust correction of the feedback is averaged over this long (a plan whose forces are right
needs corrections only while it accelerates or meets a disturbance)."""


def _window_mean(x: np.ndarray, n: int) -> np.ndarray:
    c = np.cumsum(np.concatenate([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    return (c[n:] - c[:-n]) / n


def sustained_correction(thrusts: np.ndarray, feed_forward: np.ndarray, sample_hz: float) -> List[float]:
    """Per drone, the largest thrust correction of the feedback (applied thrust less the feed-forward,
    both (n_samples, N, 2)) averaged over CORRECTION_WINDOW_S, relative to the feed-forward's norm
    over the same window: 0.5 where the feed-forward gives half of what the drone needs."""
    n = min(len(thrusts), max(1, int(round(CORRECTION_WINDOW_S * sample_hz))))
    corr = np.linalg.norm(_window_mean(thrusts - feed_forward, n), axis=2)
    ff = np.linalg.norm(_window_mean(feed_forward, n), axis=2)
    return (corr / np.maximum(ff, 1e-6)).max(axis=0).tolist()


@dataclass(frozen=True)
class FlightOptions:
    """Simulation and controller settings of the flight check."""
    rate_hz: float = 240.0
    sample_hz: float = 60.0
    settle_s: float = 2.0
    kp: float = 80.0   # N/m, drone position gain
    kd: float = 20.0   # N s/m, drone velocity gain
    ko: float = 60.0   # N/m, gain on the object's position error at the drone's attachment point
    kod: float = 20.0  # N s/m, gain on its velocity error there
    iterations: int = 20
    max_pose_error: float = 0.1   # (3.9), over the whole flight
    max_drone_error: float = 0.15  # m
    max_correction: float = 0.2   # sustained thrust correction of the feedback / feed-forward thrust

    def __post_init__(self):
        for k in ("rate_hz", "sample_hz", "iterations", "max_pose_error", "max_drone_error", "max_correction"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"flight option {k}: {v!r}: must be a finite number > 0")
        for k in ("settle_s", "kp", "kd", "ko", "kod"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"flight option {k}: {v!r}: must be a finite number >= 0")
        if self.rate_hz < 240.0:
            raise ValueError(f"flight option rate_hz: {self.rate_hz!r}: must be at least 240 Hz")


@dataclass
class FlightEvent:
    """A slack cable or a contact the plan did not have: kind, start time, duration, where."""
    kind: str          # "slack", "slip", "lift-off", "unplanned contact"
    time: float
    duration: float
    where: str         # the drone or the environment shape
    point: List[float]  # world point (the attachment point for a slack cable)


@dataclass
class FlightReport:
    """What the flight check measured; ``trace`` holds the sampled time series (numpy arrays)."""
    success: bool
    reason: str
    duration_s: float
    steps: int
    cpu_time_s: float
    max_pose_error: float
    max_pose_error_time: float
    final_pose_error: float
    goal_distance: float
    goal_radius: float
    goal_reached: bool
    max_drone_error: float
    max_correction: List[float]
    peak_thrust: List[float]
    peak_tilt: List[float]
    slack_events: int
    unplanned_contacts: int
    events: List[FlightEvent] = field(default_factory=list)
    trace: Dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def as_dict(self) -> Dict[str, Any]:
        """The JSON form (flight.json): the numbers and the events, not the trace."""
        out = {k: v for k, v in self.__dict__.items() if k not in ("trace", "events")}
        out["events"] = [e.__dict__ for e in self.events]
        return out


# --------------------------------------------------------------------------- reference trajectory

def timed(doc: dict) -> dict:
    """The document itself when its waypoints have times, else a copy timed by timing.py."""
    wps = doc["waypoints"]
    if wps and all("time" in w for w in wps):
        return doc
    out = dict(doc)
    out["waypoints"] = [dict(w) for w in wps]
    timing.assign_times(out, timing.ObjectLimits(**((doc.get("request") or {}).get("timing") or {})))
    return out


def reference(doc: dict, t: np.ndarray) -> Dict[str, np.ndarray]:
    """The timed plan's reference at times t (s from the first waypoint; beyond the end it holds):
    object pose (n, 3), drone positions, velocities, accelerations (n, N, 2), the feed-forward
    thrusts (n, N, 2: those of the waypoint a segment starts at, whose forces move the object along
    it, and the last waypoint's hold from its time on), the index of the segment each time is in and
    the segment's phase s."""
    wps = doc["waypoints"]
    times = np.array([w["time"] for w in wps], float)
    poses = np.array([w["object_pose"] for w in wps], float)
    pos = np.array([w["drone_positions"] for w in wps], float)
    thr = np.array([w["thrusts"] for w in wps], float)
    limits = timing.ObjectLimits(**((doc.get("request") or {}).get("timing") or {}))
    t = np.asarray(t, float)
    n_seg = max(0, len(wps) - 1)
    k, s, ds, dds = timing.phase(doc, limits, t)
    obj = np.zeros((len(t), 3))
    dp = np.zeros_like(pos)
    if n_seg:
        dp[:-1] = pos[1:] - pos[:-1]
        twists = np.array([se2.body_velocity(poses[i], poses[i + 1]) for i in range(n_seg)])
        for i in range(len(t)):
            obj[i] = se2.integrate(poses[k[i]], twists[k[i]], s[i])
    else:
        obj[:] = poses[0]
    kk = np.minimum(k, len(wps) - 1)
    return {"object_pose": obj, "drone_positions": pos[kk] + s[:, None, None] * dp[kk],
            "drone_velocities": ds[:, None, None] * dp[kk], "drone_accelerations": dds[:, None, None] * dp[kk],
            "thrusts": np.where(t[:, None, None] < times[-1], thr[kk], thr[-1]), "segment": k, "phase": s}


# --------------------------------------------------------------------------- the simulated world

def _world(doc: dict, options: FlightOptions):
    import pymunk
    space = pymunk.Space()
    space.gravity = (0.0, -float(doc["gravity"]))
    space.iterations = int(options.iterations)
    space.collision_slop = 1e-4
    obj = doc["object"]
    q0 = doc["waypoints"][0]["object_pose"]
    inertia = float(obj.get("inertia") or 0.0)
    if inertia <= 0.0:
        inertia = sum(pymunk.moment_for_poly(obj["mass"], [tuple(v) for v in p]) for p in obj["polygons"])
    body = pymunk.Body(float(obj["mass"]), inertia)
    body.center_of_gravity = tuple(obj["com"])
    body.position = (float(q0[0]), float(q0[1]))
    body.angle = float(q0[2])
    shapes = []
    for p in obj["polygons"]:
        sh = pymunk.Poly(body, [tuple(v) for v in p])
        sh.friction = float(obj["friction"])
        sh.elasticity = 0.0
        shapes.append(sh)
    space.add(body, *shapes)
    env_names = {}
    for e in doc["environment"]:
        sh = pymunk.Poly(space.static_body, [tuple(v) for v in e["vertices"]])
        sh.friction = float(e["friction"])
        sh.elasticity = 0.0
        space.add(sh)
        env_names[sh] = e["name"]
    drones, joints = [], []
    p0 = doc["waypoints"][0]["drone_positions"]
    for j, d in enumerate(doc["drones"]):
        b = pymunk.Body(float(d["mass"]), math.inf)
        b.position = tuple(p0[j])
        joint = pymunk.SlideJoint(body, b, tuple(d["attachment"]), (0.0, 0.0), 0.0, float(d["cable_length"]))
        joint.collide_bodies = False
        space.add(b, joint)
        drones.append(b)
        joints.append(joint)
    return space, body, drones, joints, env_names


def _saturate(fx: float, fy: float, max_thrust: float, max_tilt: float):
    """The thrust closest in direction to (fx, fy) within max_tilt of vertical and max_thrust (3.2.3)."""
    if fy < 0.0:
        fy = 0.0
    lim = fy * math.tan(max_tilt)
    if fx > lim:
        fx = lim
    elif fx < -lim:
        fx = -lim
    n = math.hypot(fx, fy)
    if n > max_thrust:
        fx, fy = fx * max_thrust / n, fy * max_thrust / n
    return fx, fy


def _cell(p) -> tuple:
    """An object-frame point rounded to CONTACT_TOL: one event key per place on the object."""
    return tuple(np.round(np.asarray(p, float) / CONTACT_TOL).astype(int).tolist())


def _planned_contacts(w: dict):
    """The waypoint's environment contacts that are kept (not separate), as (body-frame point,
    world point, mode), and every environment contact it lists, as (body-frame point, world point).
    A contact stays at its body point where a corner of the object touches a face, and at its world
    point where a corner of the environment touches a face of the object (the object slides past it)."""
    q = w["object_pose"]
    r = se2.rotation(q[2])
    kept, listed = [], []
    for c in w["contacts"]:
        if c["type"] != "environment":
            continue
        world = np.asarray(c["point"], float)
        body = r.T @ (world - np.asarray(q[:2], float))
        listed.append((body, world))
        if c["mode"] != "separate":
            kept.append((body, world, c["mode"]))
    return kept, listed


class _Episodes:
    """Events as episodes: a key (kind, ...) active at consecutive samples is one event, kept when it
    lasted at least EVENT_MIN_S."""

    def __init__(self):
        self.open: Dict[tuple, list] = {}
        self.events: List[FlightEvent] = []

    def update(self, active: Dict[tuple, tuple], t: float) -> None:
        """``active`` maps each key active at time t to (where, world point)."""
        for key, (where, point) in active.items():
            ev = self.open.get(key)
            if ev is None:
                self.open[key] = [t, t, where, [float(point[0]), float(point[1])]]
            else:
                ev[1] = t
        for key in [k for k in self.open if k not in active]:
            ev = self.open.pop(key)
            if ev[1] - ev[0] >= EVENT_MIN_S:
                self.events.append(FlightEvent(key[0], ev[0], ev[1] - ev[0], ev[2], ev[3]))

    def close(self, t: float) -> List[FlightEvent]:
        self.update({}, t)
        return sorted(self.events, key=lambda e: e.time)


def _controller_inputs(doc: dict, ref: Dict[str, np.ndarray], dt: float) -> Dict[str, Any]:
    """Per step of the reference: each drone's cable force (3.15, the plan's thrust less the drone's
    weight, plus its share of the object's mass times the reference acceleration of its centre of
    mass), its weight plus mass times reference acceleration, and the reference position and
    velocity of its attachment point; which cables the plan strains at each waypoint."""
    drones = doc["drones"]
    n_d = len(drones)
    strained = np.array([timing.strained_drones(w, n_d) for w in doc["waypoints"]],
                        bool).reshape(len(doc["waypoints"]), n_d)
    q = ref["object_pose"]
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])

    def world(points):  # body-frame points (k, 2) at every reference pose: (n, k, 2)
        points = np.asarray(points, float).reshape(-1, 2)
        return q[:, None, :2] + np.stack([c[:, None] * points[None, :, 0] - s[:, None] * points[None, :, 1],
                                          s[:, None] * points[None, :, 0] + c[:, None] * points[None, :, 1]], axis=2)
    att_ref = world([d["attachment"] for d in drones])
    com_acc = np.gradient(np.gradient(world(doc["object"]["com"])[:, 0], dt, axis=0), dt, axis=0)
    pulling = strained[ref["segment"]]
    shares = pulling / np.maximum(1, pulling.sum(axis=1))[:, None]
    m_d = np.array([d["mass"] for d in drones], float)[None, :, None]
    weight = np.zeros((1, n_d, 2))
    weight[0, :, 1] = m_d[0, :, 0] * float(doc["gravity"])
    cable = ref["thrusts"] - weight + float(doc["object"]["mass"]) * shares[:, :, None] * com_acc[:, None, :]
    return {"cable": cable.tolist(), "own": (weight + m_d * ref["drone_accelerations"]).tolist(),
            "attachment": att_ref.tolist(), "attachment_velocity": np.gradient(att_ref, dt, axis=0).tolist(),
            "strained": strained.tolist()}


def _close(body_point, world_point, pairs) -> bool:
    """Some (body point, world point) of ``pairs`` is within CONTACT_TOL of the first on the object
    or of the second in the world."""
    return any(np.linalg.norm(b - body_point) <= CONTACT_TOL or np.linalg.norm(w - world_point) <= CONTACT_TOL
               for b, w in pairs)


def _contact_events(body, env_names: Dict[Any, str], kept, listed, active: Dict[tuple, tuple]) -> list:
    """The object's contacts with the environment now, as (shape name, world point); adds to
    ``active`` the unplanned contacts (not near any of ``listed`` on the object or in the world),
    lift-offs (a ``kept`` contact, (body point, world point, mode), not touching near either) and
    slips (a kept fixed contact moving)."""
    contacts = []

    def collect(arb):
        shape = next((s for s in arb.shapes if s in env_names), None)
        if shape is None:
            return
        for cp in arb.contact_point_set.points:
            p = cp.point_a if arb.shapes[0] is shape else cp.point_b
            contacts.append((env_names[shape], np.array(tuple(p))))
    body.each_arbiter(collect)
    here = [(np.array(body.world_to_local(tuple(p))), p) for _, p in contacts]
    for (name, wp), (lp, _) in zip(contacts, here):
        if not _close(lp, wp, listed):
            active[("unplanned contact", name, _cell(lp))] = (name, tuple(wp))
    for cpt, wpt_plan, mode in kept:
        wpt = body.local_to_world(tuple(cpt))
        if not _close(cpt, wpt_plan, here):
            active[("lift-off", _cell(cpt))] = ("environment", wpt)
        elif mode == "fixed":
            v = body.velocity_at_world_point(wpt)
            if math.hypot(v.x, v.y) > SLIP_SPEED:
                active[("slip", _cell(cpt))] = ("environment", wpt)
    return contacts


def fly(doc: dict, options: FlightOptions = FlightOptions(), world: Optional[dict] = None) -> FlightReport:
    """Fly the plan document (timed by timing.py where it has no times) and return the report.

    ``world``: a plan document whose object, environment and drones (masses, frictions, cable
    lengths) are the simulated world, when it is not the plan's own (a plan checked against a world
    other than the one it was made for); the controller knows only the plan. A document (or world)
    document_problem refuses is a ValueError naming the field, before anything is built."""
    problem = document_problem(doc)
    if problem is None and world is not None:
        problem = document_problem(world)
        problem = problem and f"world: {problem}"
    if problem:
        raise ValueError(problem)
    doc = timed(doc)
    wps = doc["waypoints"]
    drones_doc = doc["drones"]
    n_d = len(drones_doc)
    cpu0 = time.process_time()
    dt = 1.0 / options.rate_hz
    plan_end = float(wps[-1]["time"])
    n_steps = int(math.ceil((plan_end + options.settle_s) / dt))
    every = max(1, int(round(options.rate_hz / options.sample_hz)))
    t_steps = np.arange(1, n_steps + 1) * dt  # the state after step i is at t_steps[i]
    ref = reference(doc, np.concatenate([[0.0], t_steps]))
    inputs = _controller_inputs(doc, ref, dt)
    fc, wa, ar, avr, strained = (inputs[k] for k in ("cable", "own", "attachment", "attachment_velocity",
                                                      "strained"))
    pr, vr = ref["drone_positions"].tolist(), ref["drone_velocities"].tolist()
    obj_ref, seg = ref["object_pose"], ref["segment"]
    space, body, bodies, joints, env_names = _world(world if world is not None else doc, options)
    kp, kd, ko, kod = options.kp, options.kd, options.ko, options.kod
    limits = [(float(d["max_thrust"]), float(d["max_tilt"])) for d in drones_doc]
    att_body = [tuple(d["attachment"]) for d in drones_doc]
    planned = [_planned_contacts(w) for w in wps]
    samples: Dict[str, list] = {k: [] for k in ("t", "object_pose", "reference_pose", "drone_positions",
                                                "reference_drones", "thrusts", "tensions", "pose_error",
                                                "drone_error", "contacts", "feed_forward")}
    peak_thrust = [0.0] * n_d
    peak_tilt = [0.0] * n_d
    episodes = _Episodes()
    w_r = float((doc.get("request") or {}).get("w_r", 1.0))

    for i in range(n_steps):
        p_i, v_i, f_i, a_i, av_i, w_i = pr[i], vr[i], fc[i], ar[i], avr[i], wa[i]
        pull = strained[int(seg[i])]
        thrusts_now = []
        for j, b in enumerate(bodies):
            (px, py), (vx, vy) = b.position, b.velocity
            fx = f_i[j][0] + w_i[j][0] + kp * (p_i[j][0] - px) + kd * (v_i[j][0] - vx)
            fy = f_i[j][1] + w_i[j][1] + kp * (p_i[j][1] - py) + kd * (v_i[j][1] - vy)
            if pull[j]:  # the object's error at the attachment point, pulled along by its cable
                wx, wy = body.local_to_world(att_body[j])
                ux, uy = body.velocity_at_local_point(att_body[j])
                fx += ko * (a_i[j][0] - wx) + kod * (av_i[j][0] - ux)
                fy += ko * (a_i[j][1] - wy) + kod * (av_i[j][1] - uy)
            fx, fy = _saturate(fx, fy, *limits[j])
            b.force = (fx, fy)
            thrusts_now.append((fx, fy))
        space.step(dt)
        for j, (fx, fy) in enumerate(thrusts_now):
            n = math.hypot(fx, fy)
            peak_thrust[j] = max(peak_thrust[j], n)
            peak_tilt[j] = max(peak_tilt[j], math.atan2(abs(fx), fy) if n > 0 else 0.0)
        if (i + 1) % every and i + 1 != n_steps:
            continue
        t = float(t_steps[i])
        q = np.array([body.position.x, body.position.y, se2.wrap(body.angle)])
        k_seg = int(seg[i + 1]) if t <= plan_end else len(wps) - 1
        dpos = np.array([tuple(b.position) for b in bodies])
        samples["t"].append(t)
        samples["object_pose"].append(q)
        samples["reference_pose"].append(obj_ref[i + 1])
        samples["pose_error"].append(se2.distance(q, obj_ref[i + 1], w_r))
        samples["drone_positions"].append(dpos)
        samples["reference_drones"].append(np.asarray(pr[i + 1]))
        samples["drone_error"].append(float(np.linalg.norm(dpos - np.asarray(pr[i + 1]), axis=1).max()))
        samples["thrusts"].append(np.array(thrusts_now))
        samples["feed_forward"].append(np.add(fc[i], wa[i]))
        samples["tensions"].append([abs(jt.impulse) / dt for jt in joints])
        active: Dict[tuple, tuple] = {}
        for j, b in enumerate(bodies):
            a_w = body.local_to_world(att_body[j])
            if strained[k_seg][j] and drones_doc[j]["cable_length"] - (b.position - a_w).length > SLACK_TOL:
                active[("slack", j)] = (drones_doc[j]["name"], a_w)
        kept, listed = planned[k_seg]
        if k_seg + 1 < len(wps):
            listed = listed + planned[k_seg + 1][1]
        samples["contacts"].append(_contact_events(body, env_names, kept, listed, active))
        episodes.update(active, t)
    end_t = float(t_steps[-1]) if n_steps else 0.0
    events = episodes.close(end_t)
    trace = {k: np.array(v, dtype=object if k == "contacts" else float) for k, v in samples.items()}
    final = np.array([body.position.x, body.position.y, se2.wrap(body.angle)])
    return _report(doc, options, trace, final, w_r, events, peak_thrust, peak_tilt, n_steps, end_t,
                   time.process_time() - cpu0)


def _report(doc, options, trace, final, w_r, events, peak_thrust, peak_tilt, n_steps, end_t, cpu) -> FlightReport:
    """The numbers of a flight and its verdict (module docstring)."""
    err = trace["pose_error"]
    radius = float(doc["request"]["goal_radius"])
    goal_d = se2.distance(final, doc["request"]["goal"], w_r)
    i_max = int(np.argmax(err))
    max_err, max_derr = float(err.max()), float(trace["drone_error"].max())
    correction = sustained_correction(trace["thrusts"], trace["feed_forward"], options.sample_hz)
    reasons = []
    if goal_d >= radius:
        reasons.append(f"ends {goal_d:.3f} from the goal (radius {radius})")
    if max_err > options.max_pose_error:
        reasons.append(f"pose error {max_err:.3f} at {trace['t'][i_max]:.2f} s (limit {options.max_pose_error})")
    if max_derr > options.max_drone_error:
        j_t = int(np.argmax(trace["drone_error"]))
        reasons.append(f"a drone {max_derr:.3f} m from its reference at {trace['t'][j_t]:.2f} s "
                       f"(limit {options.max_drone_error})")
    if max(correction) > options.max_correction:
        reasons.append(f"the feedback corrects the planned thrust by {100 * max(correction):.0f}% over "
                       f"{CORRECTION_WINDOW_S} s (limit {100 * options.max_correction:.0f}%)")
    return FlightReport(
        success=not reasons, reason="; ".join(reasons) or "flown to the goal within the tracking limits",
        duration_s=end_t, steps=n_steps, cpu_time_s=cpu,
        max_pose_error=max_err, max_pose_error_time=float(trace["t"][i_max]), final_pose_error=float(err[-1]),
        max_correction=[float(c) for c in correction],
        goal_distance=goal_d, goal_radius=radius, goal_reached=goal_d < radius, max_drone_error=max_derr,
        peak_thrust=peak_thrust, peak_tilt=peak_tilt,
        slack_events=sum(e.kind == "slack" for e in events),
        unplanned_contacts=sum(e.kind != "slack" for e in events), events=events, trace=trace)


def summary_text(report: FlightReport) -> str:
    """The flight section of summary.txt."""
    r = report
    lines = [
        f"flight: {'passed' if r.success else 'FAILED'} ({r.reason})",
        f"  flown {r.duration_s:.2f} s in {r.steps} steps, {r.cpu_time_s:.2f} s of CPU",
        f"  object pose error (3.9): max {r.max_pose_error:.4f} at {r.max_pose_error_time:.2f} s, "
        f"final {r.final_pose_error:.4f}",
        f"  goal: {r.goal_distance:.4f} from it (radius {r.goal_radius}): "
        f"{'reached' if r.goal_reached else 'not reached'}",
        f"  drone tracking error: max {r.max_drone_error:.4f} m",
        "  sustained thrust correction [% of the planned thrust]: "
        + ", ".join(f"{100 * x:.0f}" for x in r.max_correction),
        "  peak thrust [N]: " + ", ".join(f"{x:.2f}" for x in r.peak_thrust),
        "  peak tilt [rad]: " + ", ".join(f"{x:.3f}" for x in r.peak_tilt),
        f"  slack events: {r.slack_events}; contacts the plan did not have: {r.unplanned_contacts}",
    ]
    for e in r.events:
        lines.append(f"    {e.time:7.2f} s  {e.kind} ({e.where}) for {e.duration:.2f} s at "
                     f"{np.round(e.point, 3).tolist()}")
    return "\n".join(lines) + "\n"
