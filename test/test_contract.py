"""Plans re-checked against the plan contract by the independent checker (uav_manip_planner.check).

Besides these, every test that plans checks its own plan; test_benchmark checks every plan the
benchmark writes."""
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
