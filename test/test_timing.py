"""Waypoint times (timing.py) and their check (check.check_timing)."""
import copy
import math

import numpy as np
import pytest

from uav_manip_planner import check, timing
from uav_manip_planner.scenario import load_scenario

from conftest import planned


def test_profile_is_rest_to_rest_within_every_bound():
    bounds = [(0.3, 1.0, 1.0), (0.15, 0.5, 0.5), (0.2, 1.0, 1.0)]
    for scale in (0.1, 1.0, 10.0):  # triangles and trapezoids
        b = [(d * scale, v, a) for d, v, a in bounds]
        T, V, A = timing.segment_profile(b)
        tau = np.linspace(0.0, T, 2001)
        s, ds, dds = timing.profile(tau, T, V, A)
        assert s[0] == pytest.approx(0.0) and s[-1] == pytest.approx(1.0)
        assert ds[0] == pytest.approx(0.0) and ds[-1] == pytest.approx(0.0, abs=1e-9)
        assert np.all(np.diff(s) >= -1e-12)
        assert np.allclose(np.gradient(s, tau), ds, atol=2 * A * (tau[1] - tau[0]))
        for d, v, a in b:
            assert d * ds.max() <= v * (1 + 1e-9)
            assert d * np.abs(dds).max() <= a * (1 + 1e-9)
        # the fastest: one bound is tight (speed or acceleration)
        assert max(max(d * V / v, d * A / a) for d, v, a in b) == pytest.approx(1.0)


def test_a_long_move_cruises_at_the_speed_limit():
    T, V, A = timing.segment_profile([(10.0, 1.0, 1.0)])
    assert T == pytest.approx(10.0 / 1.0 + 1.0 / 1.0)  # d / v + v / a
    assert 10.0 * V == pytest.approx(1.0)


def test_nothing_moving_takes_the_minimum_segment():
    T, V, A = timing.segment_profile([(0.0, 1.0, 1.0), (0.0, 0.5, 0.5)])
    assert T == timing.MIN_SEGMENT_S
    s, _, _ = timing.profile(np.array([0.0, T]), T, V, A)
    assert s.tolist() == pytest.approx([0.0, 1.0])


def test_drone_limits_come_from_the_model_with_documented_defaults(tmp_path):
    sc = load_scenario("square_on_surface", "1")
    assert all(d.max_speed == 1.0 and d.max_acceleration == 1.0 for d in sc.drones)
    text = (open(sc.source).read().replace("model: standard, attachment: [-0.5, 0.5]",
                                           "model: standard, max_speed: 0.2, attachment: [-0.5, 0.5]"))
    (tmp_path / "s.yaml").write_text(text)
    (tmp_path / "library.yaml").write_text(open(sc.source.replace("square_on_surface.yaml", "library.yaml")).read()
                                           .replace("max_acceleration: 1.0\n", ""))
    sc2 = load_scenario(str(tmp_path / "s.yaml"), "1")
    assert sc2.drones[0].max_speed == 0.2 and sc2.drones[1].max_speed == 1.0
    assert sc2.drones[0].max_acceleration == timing.DEFAULT_DRONE_MAX_ACCELERATION
    (tmp_path / "s.yaml").write_text(text.replace("max_speed: 0.2", "max_speed: -1"))
    with pytest.raises(ValueError, match=r"drones\[0\]\.max_speed: -1.0: must be > 0"):
        load_scenario(str(tmp_path / "s.yaml"), "1")


def test_object_limits_are_validated():
    with pytest.raises(ValueError, match="timing.max_turn_rate: 0.0"):
        timing.ObjectLimits(max_turn_rate=0.0)


@pytest.fixture(scope="module")
def timed():
    return planned("square_on_surface", "2", "default", 0).document


@pytest.mark.parametrize("scenario,variant", [("square_on_surface", "1"), ("square_on_surface", "2"),
                                              ("square_with_single_drone", "4")])
def test_plans_are_timed_by_runs_within_every_limit(scenario, variant):
    """Each run (between two waypoints with ``stop``) takes the time of its fastest trapezoid over
    every mover's bounds, shaped to the load's swing in the air; no mover is faster on average than
    its speed on any segment; the slides and carries of even steps are runs of several segments."""
    doc = planned(scenario, variant, "default", 0).document
    wps = doc["waypoints"]
    limits = timing.ObjectLimits(**doc["request"]["timing"])
    assert wps[0]["time"] == 0.0 and wps[0]["stop"] and wps[-1]["stop"]
    assert doc["stats"]["duration_s"] == wps[-1]["time"]
    periods = timing.swing_periods(doc)
    spans = timing.runs(doc, planned=True)
    assert spans == timing.runs(doc)  # the document's stops are the geometry's
    assert max(b - a for a, b in spans) >= 3
    for a, b in spans:
        T, V, A = timing.run_profile(doc, a, b, limits, periods[a])
        assert wps[b]["time"] - wps[a]["time"] == pytest.approx(T, abs=2e-9)
        for k in range(a + 1, b):
            assert wps[k]["time"] - wps[a]["time"] == pytest.approx(timing.profile_time((k - a) / (b - a), T, V, A),
                                                                    abs=2e-9)
        if periods[a] is not None and T > timing.MIN_SEGMENT_S:
            reach = max(np.linalg.norm(np.subtract(wps[k + 1]["drone_positions"][j], wps[k]["drone_positions"][j]))
                        for k in range(a, b) for j in range(len(doc["drones"]))) * (b - a)
            omega = 2 * math.pi / periods[a]
            # the acceleration lasts one swing, or is so gentle that the swing stays within SWING_TOL
            assert V / A == pytest.approx(periods[a]) or 2 * reach * A / omega ** 2 <= timing.SWING_TOL * (1 + 1e-9)
    for x, y in zip(wps, wps[1:]):
        dt = y["time"] - x["time"]
        assert dt > 0
        for d, v, acc in timing.segment_bounds(x, y, doc["drones"], doc["object"]["com"], limits):
            assert d / dt <= v + 1e-9
    assert check.check_timing(doc) == []
    if scenario == "square_with_single_drone":
        assert all(p is not None for p in periods[:-1])  # carried in the air all along


def test_a_tipping_plan_is_timed_by_its_turn_too(timed):
    wps = timed["waypoints"]
    turns = [abs(timing.angle_step(a["object_pose"][2], b["object_pose"][2])) for a, b in zip(wps, wps[1:])]
    assert max(turns) > 0.05
    assert check.check_timing(timed) == []


def test_a_change_of_contact_or_of_direction_stops_the_plan():
    doc = planned("square_on_surface", "1", "default", 0).document
    wps = doc["waypoints"]
    periods = timing.swing_periods(doc)
    for k in range(1, len(wps) - 1):
        same = [(c["type"], c["mode"]) for c in wps[k]["contacts"]] == \
            [(c["type"], c["mode"]) for c in wps[k - 1]["contacts"]]
        if not same:
            assert not timing.flies_through(wps, k, doc["object"]["com"], periods)
    turned = copy.deepcopy(wps)
    k = next(k for k in range(1, len(wps) - 1) if timing.flies_through(wps, k, doc["object"]["com"], periods))
    turned[k + 1]["drone_positions"][0] = (2 * np.asarray(turned[k]["drone_positions"][0])
                                           - np.asarray(turned[k - 1]["drone_positions"][0])
                                           + np.array([0.0, 0.5])).tolist()  # drone 0 turns up there
    assert not timing.flies_through(turned, k, doc["object"]["com"], periods)


def test_check_catches_fast_drones_and_bad_times(timed):
    fast = copy.deepcopy(timed)
    for w in fast["waypoints"]:
        w["time"] *= 0.5
    errs = check.check_timing(fast)
    assert any("faster than its limits allow" in e for e in errs)
    back = copy.deepcopy(timed)
    back["waypoints"][3]["time"] = back["waypoints"][2]["time"]
    assert any("waypoint 2->3: time does not increase" in e for e in check.check_plan(back))
    missing = copy.deepcopy(timed)
    del missing["waypoints"][4]["time"]
    assert check.check_timing(missing) == ["waypoint 4: no time (other waypoints have one)"]
    untimed = copy.deepcopy(timed)
    for w in untimed["waypoints"]:
        del w["time"]
    assert check.check_timing(untimed) == []
    slow = copy.deepcopy(timed)
    slow["drones"][0]["max_speed"] = 1e-3
    assert any(e.startswith("waypoint 0->1: drone_0 moves") for e in check.check_timing(slow))
    # the checker's rest-to-rest time is the profile's duration
    for d, v, a in ((0.05, 1.0, 1.0), (3.0, 1.0, 1.0), (0.4, 0.5, 2.0)):
        assert check.rest_to_rest_time(d, v, a) == pytest.approx(timing.segment_profile([(d, v, a)])[0])


def test_check_refuses_a_plan_flown_through_a_change_or_not_ending_at_rest():
    doc = planned("square_on_surface", "2", "default", 0).document
    wps = doc["waypoints"]
    k = next(k for k in range(1, len(wps) - 1)
             if [(c["type"], c["mode"]) for c in wps[k]["contacts"]] !=
             [(c["type"], c["mode"]) for c in wps[k - 1]["contacts"]])
    assert wps[k]["stop"]  # where a contact changes, the plan stops
    through = copy.deepcopy(doc)
    through["waypoints"][k]["stop"] = False
    assert any(e.startswith(f"waypoint {k}: flown through (stop false) where its contacts change")
               for e in check.check_timing(through))
    moving = copy.deepcopy(doc)
    moving["waypoints"][-1]["stop"] = False
    assert any("the plan starts and ends at rest" in e for e in check.check_timing(moving))
    old = copy.deepcopy(doc)  # a plan written before runs: no stops, every segment from rest to rest
    for w in old["waypoints"]:
        del w["stop"]
    assert any("faster than its limits allow" in e for e in check.check_timing(old)) == \
        any(not w["stop"] for w in doc["waypoints"])


def test_a_heavy_load_accelerates_within_the_thrust_its_drones_have_left(monkeypatch):
    """too_heavy_crate drag: an 8 kg crate slid by two drones near their thrust limit. Every run's
    acceleration needs of each drone no more than its thrust reserve (its share of the crate and
    itself, times the acceleration); so timed it flies within the tracking limits, timed by the
    object's and the drones' own limits alone it lags its reference beyond them."""
    from uav_manip_planner import flight
    doc = planned("too_heavy_crate", "drag", "default", 0).document
    limits = timing.ObjectLimits(**doc["request"]["timing"])
    wps = doc["waypoints"]
    for a, b, (T, V, A) in timing.run_profiles(doc, limits, planned=True):
        m = b - a
        for k in range(a, b):
            com = [timing.com_of(w["object_pose"], doc["object"]["com"]) for w in (wps[k], wps[k + 1])]
            d_com = float(np.linalg.norm(com[1] - com[0]))
            drone_d = np.linalg.norm(np.subtract(wps[k + 1]["drone_positions"], wps[k]["drone_positions"]), axis=1)
            for d, _, reserve in timing.thrust_reserve_bounds(wps[k], wps[k + 1], doc["drones"], d_com,
                                                              doc["object"]["mass"], drone_d):
                assert d * m * A <= reserve * (1 + 1e-9)
    assert flight.fly(doc).success
    monkeypatch.setattr(timing, "thrust_reserve_bounds", lambda *args: [])
    unbounded = copy.deepcopy(doc)
    timing.assign_times(unbounded, limits)
    assert unbounded["waypoints"][-1]["time"] < wps[-1]["time"]
    lagging = flight.fly(unbounded)
    assert lagging.max_pose_error > flight.FlightOptions().max_pose_error


def test_a_short_move_in_the_air_takes_a_gentle_profile_when_that_is_faster():
    """A run in the air is shaped to its swing period (acceleration and deceleration one period
    each, at least two periods in all); a move short enough may instead accelerate so gently that
    the load swings at most SWING_TOL (2 a / omega^2, a the drones' largest acceleration), where
    that is faster. Both stay within every bound."""
    doc = planned("square_with_single_drone", "4", "default", 0).document
    limits = timing.ObjectLimits(**doc["request"]["timing"])
    periods = timing.swing_periods(doc)
    short = copy.deepcopy(doc)
    short["waypoints"] = [copy.deepcopy(doc["waypoints"][0]), copy.deepcopy(doc["waypoints"][0])]
    for j in range(len(doc["drones"])):  # the drones and the load moved 2 cm to the right
        short["waypoints"][1]["drone_positions"][j][0] += 0.02
    short["waypoints"][1]["object_pose"][0] += 0.02
    T, V, A = timing.run_profile(short, 0, 1, limits, periods[0])
    shaped = timing.shaped(*timing.segment_profile(timing.segment_bounds(
        short["waypoints"][0], short["waypoints"][1], doc["drones"], doc["object"]["com"], limits,
        doc["object"]["mass"])), periods[0])
    assert T < shaped[0] and shaped[0] >= 2 * periods[0]
    omega = 2 * math.pi / periods[0]
    assert 2 * (0.02 * A) / omega ** 2 <= timing.SWING_TOL * (1 + 1e-9)
    long_run = timing.run_profiles(doc, limits, planned=True)[0]  # the carry itself: shaped
    assert long_run[2][1] / long_run[2][2] == pytest.approx(periods[0])
