"""The swing period of a load hanging from its cables (swing.py), against pendulums of known period."""
import math

import numpy as np
import pytest

from uav_manip_planner import stability, swing
from uav_manip_planner.planner import PLANNERS, mechanics_for

from conftest import planned

G = 9.81
SQUARE_I = 1.0 / 6.0  # a 1 kg unit square about its centre


@pytest.mark.parametrize("length,mass", [(1.0, 1.0), (2.0, 1.0), (1.0, 5.0)])
def test_two_parallel_cables_swing_as_a_simple_pendulum_of_their_length(length, mass):
    """Cables of equal length from the top corners, drones straight above: a parallelogram, the
    square translates on circles of the cable length, 2 pi sqrt(L / g) whatever its mass."""
    cables = [([-0.5, 0.5], [-0.5, 0.5 + length]), ([0.5, 0.5], [0.5, 0.5 + length])]
    p = swing.period(mass, mass * SQUARE_I, [0.0, 0.0], G, [0.0, 0.0, 0.0], cables)
    assert p == pytest.approx(2 * math.pi * math.sqrt(length / G), rel=1e-4)


def test_one_cable_swings_slower_than_its_length_alone():
    """From the top middle on a 1 m cable, the square swings as a double pendulum whose slowest mode
    is slower than a point on 1 m and than the compound pendulum of the cable and the square
    pivoting rigidly together would be faster: between 2 pi sqrt(1 / g) and 2 pi sqrt(1.5 / g) * 1.1."""
    p = swing.period(1.0, SQUARE_I, [0.0, 0.0], G, [0.0, 0.0, 0.0], [([0.0, 0.5], [0.0, 1.5])])
    rigid = 2 * math.pi * math.sqrt((1.5 ** 2 + SQUARE_I) / (1.5 * G))  # rod and square as one body
    assert 2 * math.pi * math.sqrt(1.0 / G) < p
    assert p == pytest.approx(rigid, rel=0.02)


def test_no_swing_where_the_cables_do_not_hold_it_or_hold_it_rigidly():
    off = [([0.0, 0.5], [0.5, 1.4])]  # a cable pulling sideways holds nothing still
    assert swing.period(1.0, SQUARE_I, [0.0, 0.0], G, [0.0, 0.0, 0.0], off) is None
    splayed = [([-0.5, 0.5], [-1.0, 1.3]), ([0.5, 0.5], [1.0, 1.3])]  # their lines meet at (0, -0.3)
    rigid = splayed + [([0.1, 0.5], [0.1, 1.5])]  # a third cable whose line misses that point
    assert swing.period(1.0, SQUARE_I, [0.0, 0.0], G, [0.0, 0.0, 0.0], rigid) is None
    concurrent = splayed + [([0.0, 0.5], [0.0, 1.5])]  # through it: the square may still turn about it
    assert swing.period(1.0, SQUARE_I, [0.0, 0.0], G, [0.0, 0.0, 0.0], concurrent) > 0.5


def test_a_waypoint_touching_the_ground_has_no_swing():
    doc = {"object": {"mass": 1.0, "inertia": SQUARE_I, "com": [0.0, 0.0]}, "gravity": G,
           "drones": [{"attachment": [-0.5, 0.5]}, {"attachment": [0.5, 0.5]}]}
    w = {"object_pose": [0.0, 0.0, 0.0], "drone_positions": [[-0.5, 1.5], [0.5, 1.5]],
         "contacts": [{"type": "attachment", "drone": 0, "mode": "strained"},
                      {"type": "attachment", "drone": 1, "mode": "strained"}]}
    assert swing.waypoint_period(doc, w) == pytest.approx(2 * math.pi * math.sqrt(1.0 / G), rel=1e-4)
    w["contacts"].append({"type": "environment", "mode": "fixed"})
    assert swing.waypoint_period(doc, w) is None


def test_many_parallel_cables_share_the_weight_as_the_plan_says_and_swing_as_one():
    """Six vertical cables under a plank (statically indeterminate: the plan's forces say how they
    share the weight): with any such share the plank swings as a parallelogram of the cables' length;
    tensions that do not hold it give no period."""
    cables = [([x, 0.05], [x, 1.05]) for x in (-1.25, -0.75, -0.25, 0.25, 0.75, 1.25)]
    weight = 2.0 * G
    for share in ([1 / 6] * 6, [0.3, 0.05, 0.15, 0.15, 0.05, 0.3]):
        p = swing.period(2.0, 0.5, [0.0, 0.0], G, [0.0, 0.0, 0.0], cables, [weight * f for f in share])
        assert p == pytest.approx(2 * math.pi * math.sqrt(1.0 / G), rel=1e-6)
    assert swing.period(2.0, 0.5, [0.0, 0.0], G, [0.0, 0.0, 0.0], cables, [weight / 12] * 6) is None


@pytest.mark.parametrize("scenario,variant", [("square_with_single_drone", "4"), ("square_on_surface", "3"),
                                              ("heavy_box_four_drones", "carry")])
def test_the_period_agrees_with_the_stability_tests_linearisation(scenario, variant):
    """swing.py works on the plan document alone (the flight check and the times need no mechanics);
    stability.restoring_rate linearises the same constrained dynamics from the mechanics' state, by
    differences of the accelerations. In the air the two give the same swing: 2 pi / sqrt(rate)."""
    r = planned(scenario, variant, "default", 0)
    mech = mechanics_for(r.scenario, PLANNERS["default"])
    compared = 0
    for w in r.document["waypoints"][:-1]:
        p = swing.waypoint_period(r.document, w)
        if p is None:
            continue
        st = mech.state(np.asarray(w["object_pose"], float))
        modes = tuple(c["mode"] for c in w["contacts"])
        lam = mech.solve_forces(st, modes)
        rate = stability.restoring_rate(r.scenario, st, modes, lam, np.asarray(w["drone_positions"], float))
        assert 2 * math.pi / math.sqrt(rate) == pytest.approx(p, rel=1e-3)
        compared += 1
    assert compared >= 3


def test_cables_nearly_parallel_swing_as_parallel_ones():
    """Four cables, the outer two leaned towards each other by 1e-6 or 0.02 rad (their lines no
    longer parallel to the inner two: a rigid hold of inextensible rods between fixed points)
    swing as the parallel ones: the drones at their ends give under a tracking controller."""
    xs = (-0.45, -0.15, 0.15, 0.45)
    parallel = [([x, 0.25], [x, 1.25]) for x in xs]
    p = swing.period(3.0, 0.125, [0.0, 0.0], G, [0.0, 0.0, 0.0], parallel)
    assert p == pytest.approx(2 * math.pi * math.sqrt(1.0 / G), rel=1e-6)
    for lean in (1e-6, 0.02):
        tilt = {0: lean, 3: -lean}
        leaned = [([x, 0.25], [x + math.sin(tilt.get(i, 0.0)), 0.25 + math.cos(tilt.get(i, 0.0))])
                  for i, x in enumerate(xs)]
        t = 3.0 * G / (2 * math.cos(lean) + 2)  # every cable the same tension: the weight balanced
        assert swing.period(3.0, 0.125, [0.0, 0.0], G, [0.0, 0.0, 0.0], leaned, [t] * 4) == pytest.approx(p, rel=0.02)
