"""Drone path measures and the smoothing pass (drone_paths.py)."""
import math

import numpy as np
import pytest

from uav_manip_planner import api, check, drone_paths


def test_reversals_count_back_and_forth_not_small_jitter():
    path = np.array([[0, 0], [1, 0], [2, 0], [1.5, 0], [2.5, 0], [2.5, 1.0]], float)
    assert drone_paths.reversals(path) == 2  # forward, back, forward again; the turn up is 90 deg
    jitter = np.array([[0, 0], [1, 0], [0.995, 0], [2, 0]], float)
    assert drone_paths.reversals(jitter) == 0  # a 5 mm step back is below REVERSAL_MIN_MOVE
    assert drone_paths.polyline_length(path) == pytest.approx(1 + 1 + 0.5 + 1 + 1)


def test_shortest_through_discs():
    line = np.array([[0.1 * k, 0.0] for k in range(30)])
    # free ends: the path needs only to go from the first disc to the last
    assert drone_paths.shortest_through_discs(line, 1.0) == pytest.approx(0.1 * 29 - 2.0, abs=1e-6)
    zigzag = np.array([[k, (-1) ** k] for k in range(12)], float)
    best = drone_paths.shortest_through_discs(zigzag, 1.0)
    # never longer than the centre line y = 0 through the tangent points, and at least the gap
    # between the first and the last disc
    assert 11 - 2 <= best <= 9 + 2 * (math.sqrt(2) - 1) + 1e-9
    # on circles (strained cables) the drones cannot come closer than the cable length
    # on circles (strained cables) each point is exactly the radius from its centre
    sparse = np.array([[k, 0.0] for k in range(30)], float)
    ring = drone_paths.shortest_through_discs(sparse, 0.1, guess=sparse + [0.0, 0.1], on_circle=np.ones(30, bool))
    assert ring == pytest.approx(29 - 0.2, abs=5e-3)  # through (k - 0.1, 0) and (k + 0.1, 0)
    assert ring >= drone_paths.shortest_through_discs(sparse, 0.1) - 1e-9
    tight = drone_paths.shortest_through_discs(line, 1.0, guess=line + [0.0, 1.0], on_circle=np.ones(30, bool))
    assert best > 0 and tight >= drone_paths.shortest_through_discs(line, 1.0) - 1e-9
    # several polylines at once (one per drone, as measure does) give each one's length alone
    many = drone_paths.shortest_through_discs(np.stack([line, line, sparse]),
                                              [1.0, 1.0, 0.1], guess=np.stack([line, line + [0.0, 1.0],
                                                                               sparse + [0.0, 0.1]]),
                                              on_circle=np.array([[False] * 30, [True] * 30, [True] * 30]))
    assert many.tolist() == pytest.approx([drone_paths.shortest_through_discs(line, 1.0), tight, ring], abs=1e-12)


@pytest.fixture(scope="module")
def bump_plans():
    kw = dict(planner="default", seed=0, time_limit=120.0)
    return (api.plan("square_over_bump", "1", smooth_drones=False, **kw).document,
            api.plan("square_over_bump", "1", **kw).document)


def test_smoothing_removes_back_and_forth_and_keeps_the_plan_valid(bump_plans):
    raw, smooth = bump_plans
    s0, s1 = raw["stats"], smooth["stats"]
    assert s1["drone_smoothing"] == "smoothed"
    assert check.check_plan(smooth) == []
    # the same object motion and contact modes, waypoint for waypoint
    assert len(raw["waypoints"]) == len(smooth["waypoints"])
    for a, b in zip(raw["waypoints"], smooth["waypoints"]):
        assert a["object_pose"] == b["object_pose"]
        assert [c["mode"] for c in a["contacts"]] == [c["mode"] for c in b["contacts"]]
    # measured on the pictures: the unsmoothed drones go back and forth over the bump
    assert s0["drone_reversals"] >= 3 and s1["drone_reversals"] < s0["drone_reversals"]
    assert s1["drone_path_length"] < 0.97 * s0["drone_path_length"]
    assert s1["drone_path_length_unsmoothed"] == pytest.approx(s0["drone_path_length"])
    assert s1["drone_path_shortest"] == pytest.approx(s0["drone_path_shortest"])
    assert 1.0 <= s1["drone_path_ratio"] < s0["drone_path_ratio"]
    pos = np.array([w["drone_positions"] for w in smooth["waypoints"]])
    assert s1["drone_path_length"] == pytest.approx(np.linalg.norm(np.diff(pos, axis=0), axis=2).sum())
    # shorter drone paths are not flown slower: the timing follows the object's own limits and the
    # swing-free stops too (seeds 0-7: 28.85 to 29.48 s here, 2.2% longer at most, up to 10% shorter)
    assert s1["duration_s"] <= 1.03 * s0["duration_s"]


def test_smoothing_leaves_a_short_time_limit_alone(monkeypatch):
    """Less than SMOOTH_MIN_S of the time limit left after the search: the planner's drone paths,
    measured without the shortest lengths, so that the answer keeps to the limit."""
    raw = api.plan("square_on_surface", "2", seed=0, smooth_drones=False).document
    monkeypatch.setattr(api, "SMOOTH_MIN_S", 1e6)
    doc = api.plan("square_on_surface", "2", seed=0, time_limit=60.0).document
    assert doc["stats"]["drone_smoothing"] == "skipped (time limit)"
    assert "drone_path_shortest" not in doc["stats"]
    assert doc["stats"]["drone_reversals"] == raw["stats"]["drone_reversals"] >= 1
    assert [w["drone_positions"] for w in doc["waypoints"]] == [w["drone_positions"] for w in raw["waypoints"]]


def test_a_smoothed_plan_that_fails_the_check_is_not_kept(monkeypatch):
    import uav_manip_planner.check as check_mod
    monkeypatch.setattr(check_mod, "check_plan", lambda doc: ["rejected by the test"])
    kw = dict(planner="default", seed=0)
    doc = api.plan("square_on_surface", "2", **kw).document
    raw = api.plan("square_on_surface", "2", smooth_drones=False, **kw).document
    assert doc["stats"]["drone_smoothing"].startswith("kept unsmoothed")
    assert [w["drone_positions"] for w in doc["waypoints"]] == [w["drone_positions"] for w in raw["waypoints"]]


def test_benchmark_reports_drone_paths_and_flights():
    from uav_manip_planner.benchmark import summarize

    def row(seed, goal, passed, err):
        return {"scenario": "s", "variant": "1", "planner": "default", "seed": seed, "success": True,
                "planning_time_s": 0.1, "tree_nodes": 10, "path_nodes": 5, "sampled_nodes": 3,
                "min_goal_distance": 0.1, "valid": True, "qp_solves": 100, "qp_time_s": 0.004, "effort": 10.0,
                "drone_path_length": 4.0, "drone_path_length_unsmoothed": 5.0, "drone_path_shortest": 2.0,
                "drone_path_ratio": 2.0, "drone_reversals": 1, "drone_reversals_unsmoothed": 3, "duration_s": 20.0,
                "flight_success": passed, "flight_goal_reached": goal, "flight_max_pose_error": err,
                "flight_final_pose_error": err / 2, "flight_slack_events": 1, "flight_unplanned_contacts": 2,
                "flight_cpu_s": 0.3}
    rows = [row(0, True, True, 0.05), row(1, True, False, 0.2), row(2, False, False, 0.9)]
    table = summarize(rows, ["default"]).split("## Drone paths and flight")[1]
    line = next(l for l in table.splitlines() if l.startswith("| s | 1 | default |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[3:7] == ["4 (5)", "2", "2", "1 (3)"]
    assert cells[8:11] == ["2/3", "1/3", "0.2"]  # flown to goal, passed, median max pose error
