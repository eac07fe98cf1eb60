"""The linearised stability of quasi-static equilibria (stability.py) against closed forms, and the
default planner's stable slides against the flight check."""
import math

import numpy as np
import pytest

from conftest import front_corner_modes
from uav_manip_planner import api, flight, mechanics as mc, stability
from uav_manip_planner.scenario import load_scenario


def _hanging(sc, m):
    """The unit square hung level from its top middle (square_with_single_drone 4's start)."""
    st = m.state([0.5, 2.0, 0.0])
    assert not st.env
    modes = ("strained",)
    lam = m.solve_forces(st, modes)
    return st, modes, lam, m.drones(st, modes, lam).positions


def test_a_square_hung_from_one_cable_swings_as_a_double_pendulum():
    """Cable length L (massless, its drone held), the body's centre of mass a below the attachment,
    mass m, inertia I about the centre: about the hanging pose, M phi'' = -K phi with
    M = [[m L^2, m L a], [m L a, I + m a^2]] and K = diag(m g L, m g a) in the cable's and the body's
    angles. The restoring rate is the smaller eigenvalue of M^-1 K (6.02 s^-2 for the unit square on
    a 1 m cable), and it is stable."""
    sc = load_scenario("square_with_single_drone", "4")
    m = mc.Mechanics(sc)
    st, modes, lam, drones = _hanging(sc, m)
    L, a, mass, inertia, g = sc.drones[0].cable_length, 0.5, sc.obj.mass, sc.obj.inertia, sc.gravity
    M = np.array([[mass * L * L, mass * L * a], [mass * L * a, inertia + mass * a * a]])
    K = np.diag([mass * g * L, mass * g * a])
    expected = float(np.min(np.linalg.eigvals(np.linalg.solve(M, K)).real))
    assert expected == pytest.approx(6.02, abs=0.01)
    rate = stability.restoring_rate(sc, st, modes, lam, drones)
    assert rate == pytest.approx(expected, rel=1e-4)
    assert stability.stable(sc, st, modes, lam, drones)


def test_a_square_pushed_from_below_by_its_cable_is_unstable():
    """The same double pendulum upside down (the drone below the attachment, which gravity cannot
    do with a rope; the linearisation does not know ropes from rods): K changes sign, so does the
    rate, and the equilibrium is unstable."""
    sc = load_scenario("square_with_single_drone", "4")
    m = mc.Mechanics(sc)
    st, modes, lam, drones = _hanging(sc, m)
    attach = st.q[:2] + np.array([0.0, 0.5])
    below = attach - (drones[0] - attach)
    assert stability.restoring_rate(sc, st, modes, -lam, [below]) < -1.0
    assert not stability.stable(sc, st, modes, -lam, [below])


def test_a_square_dragged_on_one_corner_by_its_top_middle_is_not_stable():
    """square_with_single_drone 1's old drag: the square's front corner slides on the table
    (mu 0.5), its back corner separate, one cable at the top middle. Constrained by the corner's
    normal and the cable it keeps one freedom, and about it the weight and the friction balance at
    every nearby angle: the rate is zero, below STABLE_RATE, and slide_holds refuses it. The
    same square resting on both corners with its drone's cable pulling up is rigidly held."""
    sc = load_scenario("square_with_single_drone", "1")
    m = mc.Mechanics(sc)
    st = m.state([2.0, 0.5, 0.0])
    modes = front_corner_modes(st, "right-slide")
    lam = m.solve_forces(st, modes)
    assert lam is not None
    drones = m.drones(st, modes, lam).positions
    assert abs(stability.restoring_rate(sc, st, modes, lam, drones)) < 0.05
    assert not stability.slide_holds(sc, st, modes, lam, drones)
    rest = ("fixed",) * len(st.env) + ("strained",)
    lam = m.solve_forces(st, rest)
    assert stability.restoring_rate(sc, st, rest, lam, m.drones(st, rest, lam).positions) == math.inf


def test_contacts_and_cables_that_carry_nothing_constrain_nothing():
    """A contact whose normal force is below CARRYING of the weight is about to leave: it is no
    constraint. The hanging square with a made-up contact carrying nothing under it stays the
    double pendulum."""
    sc = load_scenario("square_with_single_drone", "4")
    m = mc.Mechanics(sc)
    st, modes, lam, drones = _hanging(sc, m)
    assert len(stability.constraints(sc, st, modes, lam, drones)) == 1
    assert len(stability.constraints(sc, st, modes, np.zeros_like(lam), drones)) == 0


def test_the_default_planner_lifts_what_one_cable_cannot_drag_stably_and_the_flight_gets_there():
    """square_with_single_drone 1 by the default planner (stable_slides): no waypoint slides
    unstably, so the square is lifted, not dragged, and the flight check ends within the goal
    radius. The report's planner keeps its algorithm as written, without the test."""
    r = api.plan("square_with_single_drone", "1", seed=0, time_limit=20)
    assert r.success
    m = mc.Mechanics(r.scenario)
    slides = 0
    for w in r.document["waypoints"]:
        st = m.state(w["object_pose"])
        modes = tuple(c["mode"] for c in w["contacts"])
        slides += any(x in ("right-slide", "left-slide") for x in modes)
    assert slides == 0
    assert flight.fly(r.document).goal_reached
    assert not api.planner_options("report").stable_slides
