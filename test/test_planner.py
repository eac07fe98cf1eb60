import json
import math
import time

import numpy as np
import pytest

from uav_manip_planner import api, se2
from uav_manip_planner.check import check_plan
from uav_manip_planner.planner import PLANNERS, Node, dijkstra_path

from conftest import planned

FAST = [("square_on_surface", "3"), ("square_with_single_drone", "4"), ("square_on_surface", "2-on-surface")]


@pytest.mark.parametrize("scenario,variant", FAST)
def test_report_planner_reaches_the_goal_with_a_valid_plan(scenario, variant):
    r = planned(scenario, variant)
    assert r.success, r.reason
    doc = r.document
    last = doc["waypoints"][-1]["object_pose"]
    assert se2.distance(last, doc["request"]["goal"]) < doc["request"]["goal_radius"]
    assert check_plan(doc) == []
    assert doc["stats"]["path_nodes"] == len(doc["waypoints"]) == len(r.tree["path"])
    assert doc["stats"]["tree_nodes"] == len(r.tree["nodes"])


def test_same_seed_same_plan_other_seed_other_tree():
    a = api.plan("square_on_surface", "3", planner="report", seed=4)
    b = api.plan("square_on_surface", "3", planner="report", seed=4)
    c = api.plan("square_on_surface", "3", planner="report", seed=5)
    strip = lambda d: {k: v for k, v in d.items() if k != "stats"}
    assert json.dumps(strip(a.document)) == json.dumps(strip(b.document))
    assert a.tree == b.tree
    assert a.tree != c.tree


def test_single_drone_in_the_air_only_moves_towards_the_goal():
    """Report 5.5.4: with theta exactly 0 only the goal samples move the object: tree == path."""
    r = planned("square_with_single_drone", "4")
    assert r.success
    assert all(abs(n["pose"][2]) < 1e-9 for n in r.tree["nodes"])
    assert len(r.tree["nodes"]) == len(r.tree["path"])


def test_report_planner_cannot_start_variant_5():
    """Report 5.5.5: from the air every sampled motion turns the square; no node is ever added."""
    r = api.plan("square_with_single_drone", "5", planner="report", time_limit=2.0)
    assert not r.success and r.document["stats"]["tree_nodes"] == 1
    assert r.document["waypoints"] == []
    assert r.document["stats"]["min_goal_distance"] == pytest.approx(
        se2.distance(r.scenario.start, r.scenario.goal))


def test_time_limit_and_cancel_are_honoured():
    t0 = time.perf_counter()
    r = api.plan("square_with_single_drone", "5", planner="report", time_limit=0.5)
    assert time.perf_counter() - t0 < 5.0 and "time limit" in r.reason
    calls = []
    r = api.plan("square_with_single_drone", "5", planner="report", should_stop=lambda: calls.append(1) or len(calls) > 3)
    assert r.reason == "cancelled" and not r.success


def test_a_search_that_runs_out_of_time_says_how_close_it_came_and_where():
    """A drag under a shelf the drones cannot reach under (test/data/overhang_corridor.yaml): the
    reason names the limit, the least distance (3.9) of any node of the tree to the goal and that
    node's pose."""
    from pathlib import Path
    path = str(Path(__file__).parent / "data" / "overhang_corridor.yaml")
    r = api.plan(path, "drag-through", seed=0, time_limit=1.0)
    assert not r.success and r.reason.startswith("time limit of 1 s reached; the tree came within")
    poses = np.array([n["pose"] for n in r.tree["nodes"]])
    assert len(poses) > 10
    d = np.array([se2.distance(p, r.scenario.goal) for p in poses])
    assert f"came within {d.min():.3f} of the goal" in r.reason
    assert str([round(float(v), 3) for v in poses[d.argmin()]]) in r.reason
    assert r.document["stats"]["min_goal_distance"] == pytest.approx(d.min())


@pytest.mark.parametrize("scenario,variant", FAST + [("square_over_hill", "1"), ("square_over_bump", "1")])
def test_the_closest_distance_is_over_every_node_of_the_tree(scenario, variant):
    """A plan's min_goal_distance is the least distance (3.9) to the goal of any node of its tree, the
    ones an extension adds on its way and the path improvement's too."""
    r = planned(scenario, variant, "default")
    d = se2.distances(np.array([n["pose"] for n in r.tree["nodes"]]), r.scenario.goal, r.document["request"]["w_r"])
    assert r.success and r.document["stats"]["min_goal_distance"] == pytest.approx(d.min(), abs=1e-12)


def test_progress_is_reported():
    seen = []
    api.plan("square_on_surface", "3", planner="report", progress=lambda n, s, d: seen.append((n, s, d)))
    assert seen and seen[-1][2] < 0.2 and all(a[0] <= b[0] for a, b in zip(seen, seen[1:]))
    assert seen[0][1] == 1   # the first sample's tree at once (a client sees the search begin), then every 0.5 s


def test_bad_requests_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="start.*overlaps"):
        api.plan("square_on_surface", "1", start=[1.0, 0.3, 0.0])
    with pytest.raises(ValueError, match="goal.*outside the scenario bounds"):
        api.plan("square_on_surface", "1", goal=[50.0, 0.5, 0.0])
    with pytest.raises(ValueError, match="start.*finite"):
        api.plan("square_on_surface", "1", start=[math.nan, 0.5, 0.0])
    with pytest.raises(ValueError, match="not in static equilibrium"):
        api.plan("square_with_single_drone", "4", start=[1.0, 2.0, 0.3])
    with pytest.raises(ValueError, match="goal_radius"):
        api.plan("square_on_surface", "1", goal_radius=-1.0)
    with pytest.raises(ValueError, match="planner 'fast': unknown"):
        api.plan("square_on_surface", "1", planner="fast")


@pytest.mark.parametrize("option,value,why", [
    ("level_landing", "0.1", "must be a number"), ("max_nodes", 2.5, "must be a whole number"),
    ("shortcut", 1, "must be true or false"), ("step", math.nan, "not NaN"),
    ("qp_backend", 3, "must be a string"), ("max_nodes", True, "must be a number"),
    ("no_such_option", 1, "unknown"), ("qp_backend", "nope", "'daqp', 'proxsuite' or 'qpsolvers:<solver>'"),
    ("algorithm", "nope", "must be 'report'")])
def test_bad_planner_options_are_refused_with_the_reason(option, value, why):
    with pytest.raises(ValueError, match=f"{option}.*{why}"):
        api.planner_options("default", **{option: value})


@pytest.mark.parametrize("argument,value,why", [
    ("goal", (True, 0.5, 0.0), "must be three numbers"), ("goal", [[4.5, 0.5, 0.0]], "must be three numbers"),
    ("goal", ("4.5", "0.5", "0"), "must be three numbers"), ("goal_radius", "0.2", r"must be a number in \(0, 1000\]"),
    ("goal_radius", 1e300, "must be a number in"), ("options", {"step": 0.1}, "must be planner options"),
    ("options", "default", "must be planner options"),
    ("start", [0.5, 0.5, -180.0], r"theta -180 is more than a full turn .* \(-180 degrees would be -3.1416\)")])
def test_api_arguments_of_the_wrong_kind_are_refused_not_coerced(argument, value, why):
    """A boolean, a string or a nested list is not a pose, nor a string a goal radius, nor a dict
    the planner options: refused naming the argument, not coerced (True planned as x = 1)."""
    with pytest.raises(ValueError, match=f"^{argument}: .*{why}"):
        api.plan("square_with_single_drone", "4", **{argument: value})


def test_a_node_limit_beyond_memory_plans_within_it():
    """max_nodes is a limit, not a size: 10^18 does not try to allocate 10^18 poses."""
    r = api.plan("square_with_single_drone", "4", options=api.planner_options("default", max_nodes=10 ** 18))
    assert r.success and check_plan(r.document) == []


def test_planner_options_of_the_right_kind_are_taken():
    opts = api.planner_options("default", max_nodes=np.int64(300), step=np.float64(0.1), goal_w_r=None,
                               max_drone_jump=math.inf, shortcut=False, qp_backend="proxsuite")
    assert (opts.max_nodes, opts.step, opts.goal_w_r, opts.shortcut) == (300, 0.1, None, False)
    assert api.planner_options("report", step=1).step == 1  # a whole number is a number


def test_dijkstra_finds_the_tree_path():
    nodes = [Node(np.zeros(3), None), Node(np.zeros(3), 0, cost=1.0), Node(np.zeros(3), 1, cost=2.0),
             Node(np.zeros(3), 0, cost=0.5), Node(np.zeros(3), 3, cost=3.0)]
    assert dijkstra_path(nodes, 0, 2) == [0, 1, 2]
    assert dijkstra_path(nodes, 0, 4) == [0, 3, 4]
    assert dijkstra_path(nodes, 0, [2, 4]) == [0, 1, 2]  # cost 2 < 3
    assert dijkstra_path(nodes, 0, [4, 3]) == [0, 3]


def test_report_options_are_the_reports():
    o = PLANNERS["report"]
    assert (o.max_nodes, o.goal_bias, o.w_r) == (500, 0.2, 1.0)
    assert api.load_scenario("square_on_surface", "1").goal_radius == 0.2


def test_checker_catches_broken_plans():
    """The contract checker the suite relies on fails on each kind of violation."""
    doc = planned("square_on_surface", "3").document

    def broken(edit):
        d = json.loads(json.dumps(doc))
        edit(d)
        return check_plan(d)

    def first_att(d):
        return next(c for c in d["waypoints"][3]["contacts"] if c["type"] == "attachment" and c["mode"] == "strained")

    assert check_plan(doc) == []
    assert any("equilibrium" in e for e in broken(lambda d: first_att(d)["force"].__setitem__(0, first_att(d)["force"][0] + 0.5)))
    assert any("cable" in e for e in broken(lambda d: d["waypoints"][3]["drone_positions"][0].__setitem__(1, 9.0)))
    assert any("thrust" in e for e in broken(lambda d: d["drones"][0].__setitem__("max_thrust", 1.0)))
    assert any("tilt" in e for e in broken(lambda d: d["drones"][1].__setitem__("max_tilt", 1e-4)) +
               broken(lambda d: d["drones"][0].__setitem__("max_tilt", 1e-4)))
    assert any("overlaps" in e or "passes through" in e
               for e in broken(lambda d: d["waypoints"][5]["object_pose"].__setitem__(1, 0.2)))
    assert any("goal" in e for e in broken(lambda d: d["request"].__setitem__("goal", [6.0, 3.0, 0.0])))
