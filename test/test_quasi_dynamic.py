"""The quasi-dynamic option (report 6.5): M v / h = G lambda + F_e, plan contract version 2."""
import copy

import numpy as np
import pytest

from uav_manip_planner import api
from uav_manip_planner.check import check_plan
from uav_manip_planner.mechanics import Mechanics
from uav_manip_planner.se2 import rotation
from uav_manip_planner.planner import PLANNERS
from uav_manip_planner.scenario import load_scenario

from conftest import planned

H = PLANNERS["quasidynamic"].qd_time_step


@pytest.fixture(scope="module")
def single():
    return Mechanics(load_scenario("square_with_single_drone", "5"))


def test_inertia_of_the_square_and_its_mass_matrix(single):
    obj = single.scenario.obj
    assert obj.inertia == pytest.approx(obj.mass * (1.0 + 1.0) / 12.0)  # a 1 m square: m (a^2 + b^2) / 12
    M = single.mass_matrix()
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    assert np.allclose(M, np.diag([obj.mass, obj.mass, obj.inertia]))  # body frame at the centre of mass


def test_inertia_about_the_centre_of_mass_does_not_depend_on_the_body_origin(tmp_path):
    base = load_scenario("square_with_single_drone", "5")
    text = ("name: shifted\n"
            "environment: {shapes: [{name: ground, friction: 0.5, vertices: [[-1, -1], [5, -1], [5, 0], [-1, 0]]}]}\n"
            "object: {mass: 2.0, friction: 1.0, polygons: [[[0, 0], [1, 0], [1, 1], [0, 1]]]}\n"
            "drones: [{name: d, mass: 0.5, max_thrust: 20, max_tilt: 0.7, cable_length: 1.0, attachment: [0.5, 1.0]}]\n"
            "bounds: {x: [-1, 5], y: [0, 3]}\n"
            "variants: {'1': {start: [1, 2, 0], goal: [3, 2, 0]}}\n")
    p = tmp_path / "shifted.yaml"
    p.write_text(text)
    sc = load_scenario(str(p), "1")
    assert np.allclose(sc.obj.com, [0.5, 0.5])
    assert sc.obj.inertia == pytest.approx(2.0 * base.obj.inertia)
    M = Mechanics(sc).mass_matrix()
    v = np.array([0.3, -0.2, 0.7])  # kinetic energy = 1/2 m |v_com|^2 + 1/2 I_c omega^2
    v_com = v[:2] + v[2] * np.array([-0.5, 0.5])
    assert 0.5 * v @ M @ v == pytest.approx(0.5 * 2.0 * v_com @ v_com + 0.5 * sc.obj.inertia * v[2] ** 2)


def test_single_cable_turns_the_square_with_newton_euler(single):
    """In the air one cable cannot hold a turned square (quasi-statically infeasible); quasi-
    dynamically its pull gives the twist v with m a = f + m g and I alpha = r x f (about the centre)."""
    st = single.state(np.array([1.0, 2.5, 0.0]))
    sol = single.solve_quasi_dynamic(st, ("strained",), np.array([0.0, 0.0, -1.0]), H)
    assert sol is not None
    v, lam = sol
    assert v[2] < -0.1  # it does turn clockwise
    f = single.world_forces(st, lam)[0]
    assert f[1] > 0 and np.linalg.norm(f) > 0  # the cable pulls
    m, I, g = single.scenario.obj.mass, single.scenario.obj.inertia, single.scenario.gravity
    a = rotation(st.q[2]) @ v[:2] / H
    assert np.allclose(m * a, f + np.array([0.0, -m * g]), atol=1e-6)
    r = rotation(st.q[2]) @ st.att[0].point
    assert I * v[2] / H == pytest.approx(r[0] * f[1] - r[1] * f[0], abs=1e-6)


def test_static_equilibrium_is_the_zero_motion_step():
    mech = Mechanics(load_scenario("square_on_surface", "1"))
    st = mech.state(np.array([0.5, 0.5, 0.0]))
    modes = ("fixed", "fixed", "strained", "strained")
    v, lam = mech.solve_quasi_dynamic(st, modes, np.zeros(3), H)
    assert np.allclose(v, 0.0, atol=1e-6)
    assert np.allclose(st.G @ lam + st.F_e, 0.0, atol=1e-6)


def test_quasi_dynamic_step_respects_cones_and_mode_velocities():
    mech = Mechanics(load_scenario("square_on_surface", "1"))
    st = mech.state(np.array([0.5, 0.5, 0.0]))
    modes = ("right-slide", "right-slide", "strained", "strained")
    v, lam = mech.solve_quasi_dynamic(st, modes, np.array([2.0, 0.5, 0.3]), H)
    assert v[0] > 0 and abs(v[1]) < 1e-9 and abs(v[2]) < 1e-9  # sliding right, on the table
    for i, c in enumerate(st.env):
        lx, ly = lam[2 * i:2 * i + 2]
        assert ly > 0 and lx == pytest.approx(-c.mu * ly)  # on the cone edge opposing the slide
    M = mech.mass_matrix()
    assert np.allclose(st.G @ lam + st.F_e, M @ v / H, atol=1e-6)


def _dynamic_plan():
    """The first of the seeds 0-15 whose quasidynamic plan of square_with_single_drone 5 takes a
    quasi-dynamic step (the planner takes one only where no static forces hold the square; seeds 9
    and 13 of 0-15 do, with samples in the air at any angle: with hang_samples they ask for the
    level hang one cable holds, and none of them does)."""
    options = api.planner_options("quasidynamic", hang_samples=False)
    for seed in range(16):
        r = api.plan("square_with_single_drone", "5", seed=seed, time_limit=120.0, options=options)
        assert r.success, r.reason
        if any("quasi_dynamic" in w for w in r.document["waypoints"]):
            return r
    pytest.fail("no quasi-dynamic step in 16 seeds of square_with_single_drone 5")


def test_quasi_dynamic_plan_is_valid_version_2():
    r = _dynamic_plan()
    doc = r.document
    dyn = [w for w in doc["waypoints"] if "quasi_dynamic" in w]
    assert dyn and doc["version"] == 2 and check_plan(doc) == []
    assert "quasi_dynamic" not in doc["waypoints"][-1]
    assert all(w["quasi_dynamic"]["time_step"] == H for w in dyn)
    # not static: the forces of a quasi-dynamic waypoint do not balance the weight
    k = doc["waypoints"].index(dyn[0])
    bad = copy.deepcopy(doc)
    del bad["waypoints"][k]["quasi_dynamic"]
    assert any(e.startswith(f"waypoint {k}: not in equilibrium") for e in check_plan(bad))
    # the twist and the forces must agree, and the twist must lead to the next waypoint
    bad = copy.deepcopy(doc)
    bad["waypoints"][k]["quasi_dynamic"]["velocity"][2] += 0.5
    errs = check_plan(bad)
    assert any("quasi-dynamic residual" in e for e in errs) and any("not reached by the twist" in e for e in errs)
    bad = copy.deepcopy(doc)
    bad["waypoints"][k]["quasi_dynamic"]["time_step"] = 1e-3 * H
    assert any("not reached by the twist" in e for e in check_plan(bad))


def test_default_plans_stay_static_version_1():
    r = planned("square_with_single_drone", "5", "default")
    assert r.document["version"] == 1
    assert not any("quasi_dynamic" in w for w in r.document["waypoints"])


def test_replay_labels_the_quasi_dynamic_waypoints():
    from uav_manip_planner.messages import state_markers
    doc = _dynamic_plan().document
    for k, w in enumerate(doc["waypoints"]):
        label = next(m["text"] for m in state_markers(doc, k, "world", 0)["markers"] if m["ns"] == "object/label")
        assert label.startswith(f"waypoint {k + 1}/") and (("quasi-dynamic" in label) == ("quasi_dynamic" in w))
