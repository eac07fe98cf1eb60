"""The flight check (flight.py): a good plan flies, wrong plans fail it, the simulated world is the plan's."""
import copy
import math

import numpy as np
import pytest

from uav_manip_planner import check, flight, plan_io, se2, timing
from uav_manip_planner.scenario import load_scenario

from conftest import planned


@pytest.fixture(scope="module")
def lift():
    """square_on_surface 3: lifted off the table and carried, turned, into the air (flies well)."""
    return planned("square_on_surface", "3", "default", 0).document


@pytest.fixture(scope="module")
def lift_flight(lift):
    return flight.fly(lift)


def test_a_good_plan_flies_to_its_goal(lift, lift_flight):
    r = lift_flight
    assert r.success, r.reason
    assert r.goal_reached and r.goal_distance < lift["request"]["goal_radius"]
    assert r.max_pose_error < 0.1 and r.final_pose_error < 0.05
    assert r.slack_events == 0 and r.unplanned_contacts == 0
    # the simulation covers the timed plan and the hold after it, at 240 Hz
    assert r.duration_s == pytest.approx(lift["waypoints"][-1]["time"] + flight.FlightOptions().settle_s, abs=0.01)
    assert r.steps >= 240 * r.duration_s - 1
    # within the drone limits: thrust and tilt are saturated, and used as planned
    for j, d in enumerate(lift["drones"]):
        planned_peak = max(np.linalg.norm(w["thrusts"][j]) for w in lift["waypoints"])
        assert 0.8 * planned_peak < r.peak_thrust[j] <= d["max_thrust"] + 1e-9
        assert r.peak_tilt[j] <= d["max_tilt"] + 1e-9
    # the cables carry the object's and the drones' weights at the end (tension from the joints)
    g = lift["gravity"]
    end_tension = r.trace["tensions"][-1].sum()
    assert end_tension == pytest.approx(lift["object"]["mass"] * g, rel=0.05)


def test_halved_thrusts_fail_the_flight_check(lift):
    wrong = copy.deepcopy(lift)
    for w in wrong["waypoints"]:
        w["thrusts"] = [[0.5 * x for x in t] for t in w["thrusts"]]
    r = flight.fly(wrong)
    assert not r.success
    # the drones must make up half their thrust by feedback the whole way
    assert max(r.max_correction) > 0.8  # of a feed-forward that is half of what holds the object
    assert "corrects the planned thrust" in r.reason


def test_cables_shorter_than_planned_fail_the_flight_check(lift):
    world = copy.deepcopy(lift)
    for d in world["drones"]:
        d["cable_length"] *= 0.8
    r = flight.fly(lift, world=world)
    assert not r.success
    assert r.max_pose_error > 0.1 or r.max_drone_error > 0.15
    assert r.slack_events >= 1  # the drones start where the plan's longer cables put them


def _sideways_hold():
    """A plan that holds the square on the table while both cables pull up and to the right,
    (1.2, 2.0) N each: the fixed corners carry 2.4 N sideways by friction, 0.41 of their normal force
    (mu = 0.5 allows it; ice, 0.05, does not). Forces by hand, re-checked by check.check_plan."""
    sc = load_scenario("square_on_surface", "1")
    g = sc.gravity
    pull = np.array([1.2, 2.0])
    # moments about the left corner (0, 0): weight -4.905, cables -1.2 and +0.8, right corner N_1
    n1 = 0.5 * sc.obj.mass * g + 1.2 - 0.8
    n0 = sc.obj.mass * g - 2 * pull[1] - n1
    env = [[-0.2, n0], [-2.2, n1]]
    drones = plan_io.drone_entries(sc)
    att = [np.array([0.0, 1.0]), np.array([1.0, 1.0])]
    u = pull / np.linalg.norm(pull)
    contacts = [{"type": "environment", "point": [float(i), 0.0], "normal": [0.0, 1.0], "mode": "fixed",
                 "mu": 0.5, "force": env[i]} for i in range(2)]
    contacts += [{"type": "attachment", "drone": j, "point": att[j].tolist(), "mode": "strained",
                  "force": pull.tolist()} for j in range(2)]
    wp = {"object_pose": sc.start.tolist(), "contacts": contacts,
          "drone_positions": [(att[j] + d["cable_length"] * u).tolist() for j, d in enumerate(drones)],
          "thrusts": [(pull + [0.0, d["mass"] * g]).tolist() for d in drones]}
    doc = {"format": "uav_manip_planner/plan", "success": True, "gravity": g, "max_penetration": 0.01,
           "request": {"start": sc.start.tolist(), "goal": sc.start.tolist(), "goal_radius": 0.2, "w_r": 1.0,
                       "timing": timing.ObjectLimits().as_dict()},
           "object": {"mass": sc.obj.mass, "com": sc.obj.com.tolist(), "inertia": sc.obj.inertia,
                      "friction": sc.obj.friction, "polygons": [p.tolist() for p in sc.obj.polygons]},
           "drones": drones,
           "environment": [{"name": s.name, "friction": s.friction, "vertices": s.vertices.tolist()}
                           for s in sc.environment],
           "waypoints": [copy.deepcopy(wp), copy.deepcopy(wp)]}
    timing.assign_times(doc)
    assert check.check_plan(doc) == []
    return doc


def test_a_fixed_contact_moved_onto_ice_fails_the_flight_check():
    doc = _sideways_hold()
    held = flight.fly(doc, flight.FlightOptions(settle_s=3.0))
    assert held.success, held.reason
    assert held.max_pose_error < 0.02 and not any(e.kind == "slip" for e in held.events)
    ice = copy.deepcopy(doc)
    ice["environment"][0]["friction"] = 0.05 / doc["object"]["friction"]  # mu = mu_obj * mu_env = 0.05
    r = flight.fly(doc, flight.FlightOptions(settle_s=3.0), world=ice)
    assert not r.success
    assert any(e.kind == "slip" for e in r.events)
    assert "corrects the planned thrust" in r.reason  # the drones hold what friction does not


def test_reference_passes_every_waypoint_at_rest_where_it_stops(lift):
    wps = lift["waypoints"]
    t = np.array([w["time"] for w in wps])
    ref = flight.reference(lift, t)
    assert any(not w["stop"] for w in wps)  # its carry is flown through some
    for k, w in enumerate(wps):
        assert np.allclose(ref["drone_positions"][k], w["drone_positions"], atol=1e-9)
        assert ref["object_pose"][k] == pytest.approx(w["object_pose"], abs=1e-9)
        if w["stop"]:
            assert np.abs(ref["drone_velocities"][k]).max() < 1e-9
        else:  # flown through: each drone's velocity changes there by at most the tolerance of a run
            before = flight.reference(lift, np.array([t[k] - 1e-6]))["drone_velocities"][0]
            after = ref["drone_velocities"][k]
            jump = np.linalg.norm(after - before, axis=1)
            larger = np.maximum(np.linalg.norm(after, axis=1), np.linalg.norm(before, axis=1))
            assert np.all(jump <= timing.THROUGH_TOLERANCE * larger + 1e-6)
            assert larger.max() > 0.01
    # between two waypoints the drones move within their speed limit
    dense = flight.reference(lift, np.linspace(0.0, t[-1], 4001))
    speed = np.linalg.norm(dense["drone_velocities"], axis=2).max(axis=0)
    assert np.all(speed <= np.array([d["max_speed"] for d in lift["drones"]]) + 1e-9)


def test_the_simulated_object_has_the_plan_mass_and_friction():
    """With the cables' drones commanded to the plan's hold, the resting square neither moves nor
    sinks; without drones the contact carries mu * N before sliding (mu_obj * mu_env)."""
    doc = _sideways_hold()
    space, body, drones, joints, names = flight._world(doc, flight.FlightOptions())
    for j in joints:
        space.remove(j)
    for b in drones:
        space.remove(b)
    push = 0.9 * 0.5 * doc["object"]["mass"] * doc["gravity"]  # below mu N: sticks
    for _ in range(240):
        body.apply_force_at_local_point((push, 0.0), (0.0, 0.0))
        space.step(1 / 240)
    assert abs(body.position.x - doc["waypoints"][0]["object_pose"][0]) < 2e-3
    for _ in range(240):
        body.apply_force_at_local_point((1.5 * push / 0.9, 0.0), (0.0, 0.0))  # 1.5 mu N: slides at 0.5 mu g
        space.step(1 / 240)
    assert body.velocity.x == pytest.approx(0.5 * 0.5 * doc["gravity"] * 1.0, rel=0.1)


def test_saturation_keeps_the_drone_limits():
    fx, fy = flight._saturate(30.0, 10.0, 20.0, 0.7)
    assert math.atan2(fx, fy) == pytest.approx(0.7)
    assert math.hypot(*flight._saturate(0.0, 50.0, 20.0, 0.7)) == pytest.approx(20.0)
    assert flight._saturate(1.0, -5.0, 20.0, 0.7) == (0.0, 0.0)  # a thrust cannot pull down


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="rate_hz: 100.0: must be at least 240 Hz"):
        flight.FlightOptions(rate_hz=100.0)
    with pytest.raises(ValueError, match="waypoints"):
        flight.fly({"format": "uav_manip_planner/plan", "waypoints": []})


def test_a_plan_with_a_missing_or_malformed_field_is_refused_naming_it(lift):
    assert flight.document_problem(lift) is None
    for change, expected in ((lambda d: d["waypoints"][3].pop("drone_positions"), "waypoints[3].drone_positions: missing"),
                             (lambda d: d["waypoints"][2].__setitem__("object_pose", [1.0, "x", 0.0]),
                              "waypoints[2].object_pose: [1.0, 'x', 0.0]: must be three numbers (x, y, theta)"),
                             (lambda d: d["waypoints"][1].__setitem__("thrusts", [[0.0, 1.0]]),
                              "waypoints[1].thrusts: [[0.0, 1.0]]: must be 2 pairs of numbers, one per drone"),
                             (lambda d: d["drones"][1].pop("cable_length"), "drones[1].cable_length: missing"),
                             (lambda d: d["object"].pop("inertia"), "object.inertia: missing")):
        wrong = copy.deepcopy(lift)
        change(wrong)
        assert flight.document_problem(wrong) == expected
        with pytest.raises(ValueError) as e:
            flight.fly(wrong)
        assert str(e.value) == expected


def test_a_box_sliding_past_the_tables_corner_is_no_unplanned_contact():
    """Taken off a table's edge (test/data/table_edge.yaml), the box's bottom face slides past the
    table's corner: a contact that stays in the world, its point on the box moving. The flight check
    counts it as the plan's contact, not as an unplanned one, while the plan lists it."""
    from pathlib import Path
    from uav_manip_planner import api
    doc = api.plan(str(Path(__file__).parent / "data" / "table_edge.yaml"), "off-the-edge", seed=0,
                   time_limit=60).document
    corner = np.array([1.0, 0.6])
    wps = doc["waypoints"]

    def at_corner(w):  # the body point of the waypoint's contact at the table's corner (the detector's
        for c in w["contacts"]:  # point of it, within the checker's contact gap), or None
            if c["type"] == "environment" and np.linalg.norm(np.subtract(c["point"], corner)) < check.CONTACT_GAP:
                q = w["object_pose"]
                return np.round(se2.rotation(q[2]).T @ (corner - np.asarray(q[:2])), 3)
        return None
    windows = [(a["time"], b["time"]) for a, b in zip(wps, wps[1:])
               if at_corner(a) is not None and at_corner(b) is not None
               and np.linalg.norm(at_corner(a) - at_corner(b)) > flight.CONTACT_TOL]
    assert windows  # the box slides past the corner, more than the contact tolerance on the box
    report = flight.fly(doc)
    unplanned = [e for e in report.events if e.kind == "unplanned contact"
                 and np.linalg.norm(np.subtract(e.point, corner)) < flight.CONTACT_TOL
                 and any(t0 <= e.time <= t1 for t0, t1 in windows)]
    assert unplanned == []


def test_a_carry_timed_for_its_swing_flies_within_the_limits_where_stops_swing_it_beyond():
    """square_with_single_drone 4 carries the square through the air on one cable. Timed by runs
    whose accelerations last one swing period (timing.py, swing.py), it flies within the pose
    error limit; the same plan timed from rest to rest at every waypoint (as plans without stops)
    swings beyond it."""
    doc = planned("square_with_single_drone", "4", "default", 0).document
    assert any(not w["stop"] for w in doc["waypoints"])
    shaped = flight.fly(doc)
    assert shaped.success, shaped.reason
    stops = copy.deepcopy(doc)
    limits = timing.ObjectLimits(**doc["request"]["timing"])
    t = 0.0
    for k, w in enumerate(stops["waypoints"]):
        del w["stop"]
        if k:
            t += timing.segment_profile(timing.segment_bounds(stops["waypoints"][k - 1], w, doc["drones"],
                                                              doc["object"]["com"], limits))[0]
        w["time"] = t
    assert check.check_timing(stops) == []
    swinging = flight.fly(stops)
    assert swinging.max_pose_error > flight.FlightOptions().max_pose_error > shaped.max_pose_error
