"""The environment modes that admit a motion, from the contact velocity arrangement (modes.py), are
exactly those of the report's 4^n enumeration whose velocity problem (3.22)-(3.25) has a non-zero
solution; and they grow polynomially with the number of contacts."""
import itertools
import math
import time

import numpy as np
import pytest

from uav_manip_planner import mechanics as mc
from uav_manip_planner import modes as md
from uav_manip_planner.contacts import Contact
from uav_manip_planner.qp import QPSolver
from uav_manip_planner.scenario import ENV_MODES, load_scenario


def brute_force(state) -> set:
    """Every combination of (3.22) whose velocity constraints admit a non-zero twist: with a strict
    inequality (a margin) any solution is non-zero; with equalities only, when their null space is."""
    solver = QPSolver()
    out = set()
    for modes in itertools.product(ENV_MODES, repeat=len(state.env)):
        A, b, C, l = mc.velocity_constraints(state, modes)
        if len(C):
            if solver.solve(np.eye(3), np.zeros(3), A, b, C, l) is not None:
                out.add(modes)
        elif np.linalg.matrix_rank(A) < 3 if len(A) else True:
            out.add(modes)
    return out


def random_state(rng, n: int, spread: float = math.pi):
    """n contacts at random points, normals at random angles within spread of straight up."""
    pts = rng.uniform(-1, 1, (n, 2))
    ang = 0.5 * math.pi + rng.uniform(-spread, spread, n)
    env = [Contact("environment", p, np.array([math.cos(a), math.sin(a)]), 0.5) for p, a in zip(pts, ang)]
    return mc.PoseState(np.zeros(3), env, [], mc.grasp_map(env), np.zeros(3), 0.0)


@pytest.mark.parametrize("seed", range(12))
def test_arrangement_equals_brute_force_on_random_contacts(seed):
    rng = np.random.default_rng(seed)
    st = random_state(rng, 1 + seed % 4)
    assert md.motion_modes(st.G, len(st.env)) == brute_force(st)


@pytest.mark.parametrize("pose", [[0.5, 0.5, 0.0], [1.0, 0.7071, 0.7854], [2.5, 0.5, 0.3]])
def test_arrangement_equals_brute_force_on_the_report_worlds(pose):
    sc = load_scenario("square_over_bump", "1")
    m = mc.Mechanics(sc)
    h = m.detector.rest_height(pose[0], pose[2])
    st = m.state([pose[0], h, pose[2]])
    assert st.env
    assert md.motion_modes(st.G, len(st.env)) == brute_force(st)


def test_symmetric_contacts_a_square_on_a_flat_table():
    """Two corners on a table: slide either way, lift, pivot on either corner (fixed or sliding) —
    and no motion with both fixed or one pressing in."""
    sc = load_scenario("square_on_surface", "1")
    m = mc.Mechanics(sc)
    got = md.motion_modes(m.state(sc.start).G, 2)
    assert ("right-slide", "right-slide") in got and ("left-slide", "left-slide") in got
    assert ("separate", "separate") in got and ("fixed", "separate") in got and ("separate", "fixed") in got
    assert ("fixed", "fixed") not in got and ("right-slide", "left-slide") not in got


def test_modes_grow_polynomially():
    """16 contacts under an object (normals within 0.6 rad of up): 4^16 = 4.3e9 combinations; the
    arrangement has some thousand directions."""
    rng = np.random.default_rng(0)
    st = random_state(rng, 16, spread=0.6)
    t0 = time.process_time()
    got = md.motion_modes(st.G, 16)
    assert time.process_time() - t0 < 5.0
    assert 0 < len(got) < 20000
    solver = QPSolver()  # every mode found does admit a motion
    for modes in list(got)[:200]:
        A, b, C, l = mc.velocity_constraints(st, modes)
        if len(C):
            assert solver.solve(np.eye(3), np.zeros(3), A, b, C, l) is not None


def test_ordered_follows_the_report_enumeration():
    got = md.ordered({("separate", "fixed"), ("fixed", "separate"), ("right-slide", "right-slide")})
    assert got == [("fixed", "separate"), ("separate", "fixed"), ("right-slide", "right-slide")]
    assert md.ordered({("separate", "separate"), ("fixed", "separate")}, require_contact=True) == \
        [("fixed", "separate")]
    assert md.ordered({("separate",), ("fixed",)}, allowed=("fixed", "right-slide")) == [("fixed",)]
