"""Plans re-checked against the plan contract by the independent checker (uav_manip_planner.check).

Besides these, every test that plans checks its own plan; test_benchmark checks every plan the
benchmark writes."""
import numpy as np
import pytest

from uav_manip_planner.check import check_plan

from conftest import planned

VARIANTS = [("square_on_surface", "1"), ("square_on_surface", "3"), ("square_on_surface", "2-on-surface"),
            ("square_with_single_drone", "1"), ("square_with_single_drone", "4"),
            ("slide_square_on_rugged_surface", "1-on-surface")]


@pytest.mark.parametrize("scenario,variant", VARIANTS)
def test_plan_is_valid_by_the_contract(scenario, variant):
    r = planned(scenario, variant)
    assert r.success, r.reason
    assert check_plan(r.document) == []
    # waypoint k's modes are those of the motion to k + 1: the last one is a motionless hold
    modes = {c["mode"] for c in r.document["waypoints"][-1]["contacts"]}
    assert modes <= {"fixed", "separate", "strained", "loose"}


def test_checker_overlap_depth_is_the_least_push_apart():
    """The checker's separating-axis depth of two convex polygons: the least translation along an edge
    normal of either that parts them; 0 when apart or touching, in any vertex order."""
    from uav_manip_planner.check import penetration
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert penetration(sq, sq + [0.7, 0.1]) == pytest.approx(0.3)
    assert penetration(sq, sq + [0.2, 0.9]) == pytest.approx(0.1)
    assert penetration(sq[::-1], sq + [0.7, 0.1]) == pytest.approx(0.3)
    assert penetration(sq, sq + [1.0, 0.0]) == 0.0
    assert penetration(sq, sq + [1.5, 0.3]) == 0.0
    # a triangle whose tip dips 0.05 into the square's top, and one whose slanted edge separates them
    tip = np.array([[0.4, 0.95], [0.6, 0.95], [0.5, 1.5]])
    assert penetration(sq, tip) == pytest.approx(0.05)
    slant = np.array([[1.05, 0.0], [2.0, 0.0], [2.0, 2.0]])
    assert penetration(sq, slant) == 0.0
