import itertools
import math

import numpy as np
import pytest

from conftest import front_corner_modes
from uav_manip_planner import mechanics as mc
from uav_manip_planner import se2
from uav_manip_planner.contacts import ContactDetector
from uav_manip_planner.qp import QPSolver
from uav_manip_planner.scenario import ENV_MODES, load_scenario

rng = np.random.default_rng(3)


def cross(p, f):
    return p[0] * f[1] - p[1] * f[0]


def test_contact_map_is_force_and_moment_at_the_point():
    for _ in range(20):
        p = rng.normal(size=2)
        n = rng.normal(size=2)
        n /= np.linalg.norm(n)
        lam = rng.normal(size=2)
        f_body = mc.contact_rotation(n) @ lam
        expected = np.array([f_body[0], f_body[1], cross(p, f_body)])
        assert np.allclose(mc.contact_map(p, n) @ lam, expected)
        # the written-out map is the product (3.10)-(3.12)
        ad = se2.adjoint(se2.inverse(mc.contact_transform(p, n)))
        assert np.allclose(mc.contact_map(p, n), ad.T @ np.vstack([np.eye(2), np.zeros((1, 2))]), atol=1e-12)
        # (3.11): the contact frame's y axis is the normal, right-handed
        R = mc.contact_rotation(n)
        assert np.allclose(R[:, 1], n) and np.isclose(np.linalg.det(R), 1.0)


def test_grasp_map_transpose_gives_contact_velocities_3_14():
    p, n = np.array([0.5, -0.5]), np.array([0.0, 1.0])
    G = mc.grasp_map([type("C", (), {"point": p, "normal": n})()])
    v_b = np.array([0.2, 0.1, 0.4])
    v_point = v_b[:2] + v_b[2] * np.array([-p[1], p[0]])  # v + omega x p, body frame
    assert np.allclose(G.T @ v_b, mc.contact_rotation(n).T @ v_point)


@pytest.fixture(scope="module")
def surface():
    sc = load_scenario("square_on_surface", "1")
    return sc, mc.Mechanics(sc)


def test_resting_square_has_its_two_bottom_corners_as_contacts(surface):
    sc, m = surface
    st = m.state(sc.start)
    pts = sorted(c.point.tolist() for c in st.env)
    assert np.allclose(pts, [[-0.5, -0.5], [0.5, -0.5]])
    assert all(np.allclose(c.normal, [0, 1]) and c.mu == pytest.approx(0.5) for c in st.env)
    assert st.max_depth == pytest.approx(0.0, abs=1e-9)
    sunk = m.state(sc.start - [0, 0.03, 0])
    assert sunk.max_depth == pytest.approx(0.03, abs=1e-6)
    assert m.state(sc.start + [0, 0.5, 0]).env == []


def test_abutting_zones_make_no_side_contact():
    sc = load_scenario("slide_square_on_rugged_surface", "1")
    det = ContactDetector(sc)
    cs = det.detect([2.5, 0.5, 0.0])  # left corner exactly on the blue/red seam
    assert all(np.allclose(c.normal, [0, 1]) for c in cs.contacts)
    assert {round(c.mu, 3) for c in det.detect([3.0, 0.5, 0.0]).contacts} == {0.8}


def test_corner_on_a_seam_is_not_a_deep_overlap():
    """An object corner a few 1e-16 m short of the corner where two zones meet: pymunk reports
    the blue zone's whole width (4.5 m) as the depth there; the separating-axis depth of the two
    convex polygons bounds it, so the resting square is not an overlap."""
    sc = load_scenario("slide_square_on_rugged_surface", "1")
    det = ContactDetector(sc)
    x = np.nextafter(2.5, 0.0)
    for q in ([x, 0.5, 0.0], [2.5, 0.5, 0.0], [np.nextafter(2.5, 3.0), 0.5, 0.0]):
        cs = det.detect(q)
        assert cs.max_depth == pytest.approx(0.0, abs=1e-9), q
        assert {tuple(c.normal.round(9)) for c in cs.contacts} == {(0.0, 1.0)}
    assert det.detect([x, 0.48, 0.0]).max_depth == pytest.approx(0.02, abs=1e-9)


def test_sat_depth_of_convex_polygons():
    from uav_manip_planner.contacts import sat_depth
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert sat_depth(square, square + [0.0, 0.9]) == pytest.approx(0.1)
    assert sat_depth(square, square + [0.7, 0.95]) == pytest.approx(0.05)
    assert sat_depth(square, square + [1.2, 0.0]) == pytest.approx(-0.2)
    assert sat_depth(square, square[::-1] + [0.5, 0.0]) == pytest.approx(0.5)  # either orientation
    turned = (square - 0.5) @ se2.rotation(math.pi / 4).T + [0.5, 1.0 + math.sqrt(0.5) - 0.1]
    assert sat_depth(square, turned) == pytest.approx(0.1)  # a corner 0.1 into a face
    # the detector's way: body-frame normals turned with the object, the environment's kept
    from uav_manip_planner.contacts import edge_normals
    body = square - 0.5
    r = se2.rotation(math.pi / 4)
    axes = np.vstack([edge_normals(body) @ r.T, edge_normals(square)])
    assert sat_depth(turned, square, axes) == pytest.approx(sat_depth(turned, square)) == pytest.approx(0.1)


def residual(st, lam):
    return st.G @ lam + st.F_e


@pytest.mark.parametrize("theta", [0.0, 0.2, -0.35])
def test_every_solved_mode_satisfies_its_constraints(surface, theta):
    sc, m = surface
    q = np.array([1.0, 0.5, theta])
    if theta:
        q[1] = 0.5 * (math.cos(theta) + math.sin(abs(theta)))  # resting on one corner
    st = m.state(q)
    solved = 0
    for modes in m.modes(st):
        lam = m.solve_forces(st, modes)
        if lam is None:
            continue
        solved += 1
        assert np.linalg.norm(residual(st, lam)) < 1e-6, modes
        for i, (c, mode) in enumerate(zip(st.contacts, modes)):
            lx, ly = lam[2 * i:2 * i + 2]
            if mode in ("separate", "loose"):
                assert abs(lx) < 1e-6 and abs(ly) < 1e-6
            elif mode == "fixed":
                assert ly >= mc.FORCE_MARGIN - 1e-6 and abs(lx) <= c.mu * ly + 1e-6
            elif mode == "right-slide":
                assert ly > 0 and lx == pytest.approx(-c.mu * ly, abs=1e-6)
            elif mode == "left-slide":
                assert ly > 0 and lx == pytest.approx(c.mu * ly, abs=1e-6)
            elif mode == "strained":
                assert ly <= -mc.FORCE_MARGIN + 1e-6
    assert solved > 0


def test_force_qp_is_least_norm(surface):
    sc, m = surface
    st = m.state(sc.start)
    modes = ("separate", "separate", "strained", "strained")
    lam = m.solve_forces(st, modes)
    # lifted by two cables: each carries half the weight, straight up
    assert np.allclose(lam[4:], [0, -4.905, 0, -4.905], atol=1e-6)


def test_single_cable_cannot_hold_a_turned_square_in_the_air():
    sc = load_scenario("square_with_single_drone", "4")
    m = mc.Mechanics(sc)
    assert m.solve_forces(m.state([1.0, 2.0, 0.0]), ("strained",)) is not None
    assert m.solve_forces(m.state([1.0, 2.0, 0.05]), ("strained",)) is None


def test_velocity_qp_modes(surface):
    sc, m = surface
    st = m.state(sc.start)
    v_d = np.array([1.0, 0.3, 0.4])
    v = m.solve_velocity(st, ("fixed", "fixed"), v_d)
    assert np.allclose(v, 0, atol=1e-8)
    v = m.solve_velocity(st, ("right-slide", "right-slide"), v_d)
    assert v[0] >= mc.VELOCITY_MARGIN - 1e-9 and abs(v[1]) < 1e-8 and abs(v[2]) < 1e-8
    assert m.solve_velocity(st, ("left-slide", "left-slide"), v_d)[0] <= -mc.VELOCITY_MARGIN + 1e-9
    v = m.solve_velocity(st, ("separate", "separate"), v_d)
    vc = st.G[:, :4].T @ v
    assert vc[1] >= mc.VELOCITY_MARGIN - 1e-9 and vc[3] >= mc.VELOCITY_MARGIN - 1e-9
    # pivot about the right corner: that corner does not move
    v = m.solve_velocity(st, ("separate", "fixed"), np.array([0.2, 0.0, -0.5]))
    assert np.allclose((st.G[:, 2:4].T @ v), 0, atol=1e-8) and v[2] < 0
    # contradictory modes: left corner slides right while the right one slides left
    assert m.solve_velocity(st, ("right-slide", "left-slide"), v_d) is None


def test_no_separate_on_a_flat_face_forbids_rotation(surface):
    """Why 2-on-surface is 'the object never leaves the surface' (docs/decisions.md)."""
    sc, m = surface
    st = m.state(sc.start)
    for modes in m.modes(st, env_modes=("fixed", "right-slide", "left-slide")):
        v = m.solve_velocity(st, modes[:2], np.array([0.3, 0.0, -1.0]))
        if v is not None:
            assert abs(v[2]) < 1e-8


def test_inverse_configuration_and_thrust(surface):
    sc, m = surface
    st = m.state(sc.start)
    modes = ("right-slide", "right-slide", "strained", "strained")
    lam = m.solve_forces(st, modes)
    ds = m.drones(st, modes, lam)
    assert ds.valid
    for j, d in enumerate(sc.drones):
        p = sc.start[:2] + d.attachment
        assert np.linalg.norm(ds.positions[j] - p) == pytest.approx(d.cable_length)  # (3.16)
        f = ds.cable_forces[j]
        assert np.allclose((ds.positions[j] - p) / d.cable_length, f / np.linalg.norm(f))
        assert np.allclose(ds.thrusts[j], f + [0, d.mass * sc.gravity])  # (3.15)
    loose = ("separate", "separate", "strained", "loose")
    lam = m.solve_forces(st, loose)
    assert lam is None  # one cable at a corner cannot lift the square alone


def test_limits_are_enforced():
    sc = load_scenario("square_with_single_drone", "4")
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    lam = m.solve_forces(st, ("strained",))
    assert m.drones(st, ("strained",), lam).valid
    sc.drones[0].max_thrust = 10.0  # weight 9.81 + drone 4.905 N
    assert "thrust" in m.drones(st, ("strained",), lam).reason
    sc.drones[0].max_thrust = 20.0
    # dragging on the table needs a tilted thrust; forbid tilt
    sc2 = load_scenario("square_with_single_drone", "1")
    m2 = mc.Mechanics(sc2)
    st2 = m2.state(sc2.start)
    # with mu = 0.5 a pull at the top tips the square: N_left = 0, so drag on the right corner
    assert m2.solve_forces(st2, ("right-slide", "right-slide", "strained")) is None
    modes = ("separate", "right-slide", "strained")
    lam2 = m2.solve_forces(st2, modes)
    assert m2.drones(st2, modes, lam2).valid
    sc2.drones[0].max_tilt = 0.01
    assert "tilt" in m2.drones(st2, modes, lam2).reason


def test_loose_drone_stays_within_cable_length(surface):
    sc, m = surface
    st = m.state(sc.start)
    modes = ("fixed", "fixed", "loose", "loose")
    lam = m.solve_forces(st, modes)
    ds = m.drones(st, modes, lam)
    for j, d in enumerate(sc.drones):
        assert np.linalg.norm(ds.positions[j] - (sc.start[:2] + d.attachment)) <= d.cable_length
        assert np.allclose(ds.thrusts[j], [0, d.mass * sc.gravity])
    # with a previous position still in reach, a loose drone keeps it
    prev = ds.positions + [0.1, 0.0]
    kept = m.drones(st, modes, lam, prev)
    assert np.allclose(kept.positions, prev)


def test_modes_enumeration_counts():
    assert len(mc.enumerate_modes(2, 2)) == 4 ** 2 * 2 ** 2
    assert len(mc.enumerate_modes(2, 1, ("fixed", "right-slide", "left-slide"))) == 9 * 2
    with_contact = mc.enumerate_modes(2, 1, require_contact=True)
    assert len(with_contact) == (16 - 1) * 2 and all(m[:2] != ("separate", "separate") for m in with_contact)


def test_qpsolvers_backend_agrees_with_proxsuite(surface):
    sc, _ = surface
    a, b = mc.Mechanics(sc, QPSolver("proxsuite")), mc.Mechanics(sc, QPSolver("qpsolvers:daqp"))
    st_a, st_b = a.state([1.0, 0.55, 0.1]), b.state([1.0, 0.55, 0.1])
    for modes in a.modes(st_a):
        la, lb = a.solve_forces(st_a, modes), b.solve_forces(st_b, modes)
        assert (la is None) == (lb is None), modes
        if la is not None:
            assert np.allclose(la, lb, atol=1e-5)
    with pytest.raises(ValueError, match="not installed"):
        QPSolver("qpsolvers:nope")


def test_reduced_constraints_serve_any_objective():
    """QPSolver.reduce once, solve_reduced per objective: the same optimum as a full solve, and
    an inconsistent equality system is infeasible without a solver call."""
    solver = QPSolver()
    A = np.array([[1.0, 1.0, 0.0], [2.0, 2.0, 0.0]])  # redundant rows
    b = np.array([1.0, 2.0])
    C = np.array([[0.0, 0.0, 1.0]])
    l = np.array([0.5])
    red = solver.reduce(A, b, C, l)
    for _ in range(10):
        g = rng.normal(size=3)
        x = solver.solve_reduced(red, np.eye(3), g)
        assert np.allclose(x, solver.solve(np.eye(3), g, A, b, C, l), atol=1e-9)
        assert abs(x[0] + x[1] - 1.0) < 1e-9 and x[2] >= 0.5 - 1e-9
        # the optimum: projection of -g onto x0 + x1 = 1, x2 >= 0.5
        t = 0.5 * (1.0 - (-g[0] - g[1]))
        assert np.allclose(x, [-g[0] + t, -g[1] + t, max(0.5, -g[2])], atol=1e-7)
    assert solver.reduce(A, np.array([1.0, 3.0]), C, l) is None


def test_memoised_results_equal_fresh_ones(surface):
    """Mechanics memoises states by pose, forces and velocity constraints by problem: a second
    query returns what a fresh Mechanics computes, and a caller changing a returned force changes
    no memo."""
    sc, m = surface
    q = [1.0, 0.5, 0.0]
    st = m.state(q)
    assert m.state(np.array(q)) is st and m.state([1.0, 0.5, 1e-12]) is not st
    modes = ("fixed", "fixed", "strained", "strained")
    lam = m.solve_forces(st, modes)
    lam[:] = 0.0
    fresh = mc.Mechanics(sc)
    fst = fresh.state(q)
    assert np.allclose(m.solve_forces(st, modes), fresh.solve_forces(fst, modes), atol=1e-12)
    for v_d in ([0.3, 0.0, 0.0], [0.2, 0.1, -0.5]):
        for env in (("separate", "fixed"), ("right-slide", "right-slide")):
            direct = QPSolver().solve(np.eye(3), -np.asarray(v_d), *mc.velocity_constraints(st, env))
            assert np.allclose(m.solve_velocity(st, env, v_d), direct, atol=1e-12)
    # least-norm and least-thrust forces share one elimination: either order gives the same answers
    thrust_first = mc.Mechanics(sc)
    tst = thrust_first.state(q)
    light = thrust_first.solve_forces_min_thrust(tst, modes)
    assert np.allclose(m.solve_forces_min_thrust(st, modes), light, atol=1e-12)
    assert np.allclose(thrust_first.solve_forces(tst, modes), fresh.solve_forces(fst, modes), atol=1e-12)
    assert not np.allclose(light, fresh.solve_forces(fst, modes), atol=1e-3)  # two objectives, two answers
    # a state made by hand (no key) is solved as it is, not answered from the memo
    import dataclasses
    heavy = dataclasses.replace(st, F_e=2.0 * st.F_e, key=b"")
    assert np.allclose(m.solve_forces(heavy, modes), 2.0 * fresh.solve_forces(fst, modes), atol=1e-9)
    assert np.allclose(residual(heavy, m.solve_forces(heavy, modes)), 0.0, atol=1e-9)
    from uav_manip_planner.memo import Memo
    memo = Memo(3)
    for k in range(5):
        memo.put(k, k)
    assert [k in memo for k in range(5)] == [False, False, True, True, True]


def test_translated_states_share_their_problems(surface):
    """The force and velocity problems depend on the angle and the body-frame contacts, not on x
    and y (mechanics.problem_key): the square resting at x = 1 and at x = 2.3 shares one key, and
    the memoised forces of one hold the other (equilibrium residual, the modes' cones) as a fresh
    Mechanics' do; a turned pose, or one with other contacts, has another key."""
    sc, m = surface
    a, b = m.state([1.0, 0.5, 0.0]), m.state([2.3, 0.5, 0.0])
    assert a is not b and a.key == b.key and len(a.env) == 2
    modes = ("fixed", "fixed", "strained", "strained")
    lam_a = m.solve_forces(a, modes)
    lam_b = m.solve_forces(b, modes)
    fresh = mc.Mechanics(sc)
    assert np.allclose(lam_b, fresh.solve_forces(fresh.state([2.3, 0.5, 0.0]), modes), atol=1e-9)
    for st, lam in ((a, lam_a), (b, lam_b)):
        assert np.allclose(residual(st, lam), 0.0, atol=1e-9)
        A, bb, C, l = mc.force_constraints(st, modes)
        assert (C @ lam - l).min() >= -1e-9
    v_d = [0.3, 0.0, 0.0]
    assert np.allclose(m.solve_velocity(b, ("right-slide", "right-slide"), v_d),
                       fresh.solve_velocity(fresh.state([2.3, 0.5, 0.0]), ("right-slide", "right-slide"), v_d),
                       atol=1e-9)
    assert m.state([1.0, 0.5, 0.01]).key != a.key  # turned: another weight in the body frame
    air = m.state([1.0, 2.0, 0.0])
    assert not air.env and air.key != a.key and m.state([3.0, 2.5, 0.0]).key == air.key


def test_loose_drone_clears_a_vertical_face():
    """The square turned a quarter clockwise, lying on the bump with one corner at its edge: the
    lower hook is at the bottom of the right face, and straight above it is the square itself.
    The loose drone hovers out and up instead, within its cable, clear of the square; with the
    other cable pulling, the square is held (3.19)."""
    sc = load_scenario("square_over_bump", "1")
    m = mc.Mechanics(sc)
    st = m.state([2.789, 0.696, -1.583])
    modes = ("fixed", "separate", "strained", "loose")
    lam = m.solve_forces(st, modes)
    assert lam is not None and np.allclose(residual(st, lam), 0.0, atol=1e-9)
    ds = m.drones(st, modes, lam)
    assert ds.valid, ds.reason
    q = st.q
    hook = q[:2] + se2.rotation(q[2]) @ st.att[1].point
    above = hook + np.array([0.0, mc.SLACK_FRACTION * sc.drones[1].cable_length])
    assert not m._position_free(1, above, q)  # straight above is inside the square
    assert np.linalg.norm(ds.positions[1] - hook) <= sc.drones[1].cable_length
    assert ds.positions[1][0] > hook[0] + 0.1 and ds.positions[1][1] > hook[1]  # out of the face, up
    assert np.allclose(ds.thrusts[1], [0.0, sc.drones[1].mass * sc.gravity])


def test_static_hold_within_a_jump_of_the_drones(surface):
    """With max_jump, the hold's drones stay within that distance of the previous ones: a hold
    whose drones would jump is passed over for one that keeps them (loose cables stay put),
    or there is none."""
    sc, m = surface
    st = m.state(sc.start)
    free = m.static_hold(st)
    assert free is not None and free[0][len(st.env):] == ("strained", "strained")
    previous = free[2].positions + np.array([0.3, -0.2])  # every drone moved, still within cable reach
    far = m.static_hold(st, previous)
    assert np.linalg.norm(far[2].positions - previous, axis=1).max() > 0.3  # unbounded: a strained cable moves its drone
    near = m.static_hold(st, previous, max_jump=0.3)
    assert near is not None and np.linalg.norm(near[2].positions - previous, axis=1).max() <= 0.3
    assert near[0] != far[0] and "loose" in near[0]  # a slack cable keeps its drone where it was
    assert np.allclose(residual(st, near[1]), 0.0, atol=1e-9)
    assert m.static_hold(st, previous + np.array([0.0, 5.0]), max_jump=0.3) is None  # out of cable reach


def test_modes_admitting_a_twist_are_those_whose_velocity_problem_returns_it(surface):
    """mechanics.modes_admitting: a slide to the right admits right-slide at both bottom corners,
    a lift separate, a pivot about the right corner fixed there and separate at the left; and for
    every mode combination, admitted exactly when (3.25) gives back the twist itself."""
    sc, m = surface
    st = m.state(sc.start)
    left, right = sorted(range(2), key=lambda i: st.env[i].point[0])
    assert mc.modes_admitting(st, [0.2, 0.0, 0.0]) == [{"right-slide"}, {"right-slide"}]
    assert mc.modes_admitting(st, [0.0, 0.2, 0.0]) == [{"separate"}, {"separate"}]
    pivot = np.array([0.1, 0.1, -0.2])  # clockwise about the right corner (0.5, -0.5): v = -omega x p
    got = mc.modes_admitting(st, pivot)
    assert got[right] == {"fixed"} and got[left] == {"separate"}
    rng = np.random.default_rng(0)
    twists = [rng.normal(size=3) * 0.2 for _ in range(20)] + [np.array([0.2, 0, 0]), np.array([0, 0.2, 0]), pivot]
    for v in twists:
        admitted = mc.modes_admitting(st, v)
        for modes in itertools.product(ENV_MODES, repeat=2):
            v_o = m.solve_velocity(st, modes, v)
            back = v_o is not None and np.abs(v_o - v).max() < 1e-7
            assert back == all(x in a for x, a in zip(modes, admitted)), (v, modes)


def test_thrust_sector_is_inside_the_limits():
    """Every thrust the polygon admits is within max_thrust and max_tilt, and it reaches within
    cos(max_tilt / chords) of both."""
    rng = np.random.default_rng(1)
    for tmax, phi in ((20.0, 0.7), (10.0, 0.2), (15.0, 1.5), (15.0, 2.5)):
        N, lo = mc.thrust_sector_rows(tmax, phi)
        T = rng.uniform(-tmax, tmax, (20000, 2))
        inside = np.all(T @ N.T >= lo, axis=1)
        assert inside.any()
        t = np.linalg.norm(T[inside], axis=1)
        assert t.max() <= tmax + 1e-9
        assert np.arccos(np.clip(T[inside][:, 1] / t, -1, 1)).max() <= min(phi, np.pi / 2) + 1e-9
        edge = tmax * np.cos(min(phi, np.pi / 2) / mc.SECTOR_CHORDS) * np.array([0.0, 1.0]) * 0.999
        assert np.all(N @ edge >= lo)


def test_forces_within_limits_where_least_norm_breaks_them():
    """A 6 kg crate on the table dragged by two drones: the least-norm forces of the slide ask more
    thrust than a drone has, forces within the limits exist, and they still balance (3.19)."""
    sc = load_scenario("square_on_surface", "1")
    sc.obj.mass = 6.0
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    modes = ("right-slide", "right-slide", "strained", "strained")
    lam = m.solve_forces(st, modes)
    ds = m.drones(st, modes, lam)
    within = m.solve_forces_within_limits(st, modes)
    assert not ds.valid and ds.over_limit and "thrust" in ds.reason
    assert within is not None
    assert np.allclose(residual(st, within), 0.0, atol=1e-9)
    ok = m.drones(st, modes, within)
    assert ok.valid, ok.reason
    for T, d in zip(ok.thrusts, sc.drones):
        assert np.linalg.norm(T) <= d.max_thrust + 1e-9 and mc.tilt_of(T) <= d.max_tilt + 1e-9
    lam2, ds2 = m.hold_forces(st, modes)
    assert ds2.valid and np.allclose(lam2, within)


def test_the_refusal_told_is_the_placement_closest_to_the_limits():
    """Of the drone placements refused in a watching_refusals block, closest_refusal names the one that
    came closest: the least relative excess, taken at the worst drone of each placement. Outside a
    block nothing is collected."""
    sc = load_scenario("square_on_surface", "1")
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    modes = m.static_modes(st)
    lam = m.solve_forces(st, modes)
    m.drones(st, modes, lam * 12.0)  # refused outside a block: not collected
    with m.watching_refusals():
        assert m.closest_refusal() is None
        worst = {}
        for k in (12.0, 7.0, 9.0):  # cable forces k times those that hold it: every placement breaks a limit
            ds = m.drones(st, modes, lam * k)
            assert not ds.valid
            worst[k] = max(float(np.linalg.norm(t)) / d.max_thrust for t, d in zip(ds.thrusts, sc.drones))
    assert min(worst, key=worst.get) == 7.0
    told = m.closest_refusal()
    ds = m.drones(st, modes, lam * 7.0)
    j = int(np.argmax(np.linalg.norm(ds.thrusts, axis=1)))
    assert told == f"{sc.drones[j].name}: thrust {np.linalg.norm(ds.thrusts[j]):.3f} N above max_thrust " \
                   f"{sc.drones[j].max_thrust} N, with the contacts fixed on 'ground' (2), the cables strained, strained"
    with m.watching_refusals():
        assert m.closest_refusal() is None


def test_a_tip_from_flat_by_the_top_middle_is_on_the_edge_of_its_cone():
    """square_with_single_drone: a unit square tipped about its front corner from flat by one cable at
    the top middle. About the corner, mg w/2 = F_x h + F_y w/2, and the corner carries F_x along and
    mg - F_y against the table: |f_t| / f_n = w / (2 h) = 0.5 whatever the cable does, which is mu
    (0.5). The forces use all of the corner's friction, and no forces keep a reserve; tipped by 0.3
    rad, the least-norm forces still use 90% of it, and forces of the same modes that keep a fifth
    in reserve exist."""
    sc = load_scenario("square_with_single_drone", "5")
    m = mc.Mechanics(sc)
    st = m.state([1.0, 0.5, 0.0])
    modes = front_corner_modes(st, "fixed")
    lam = m.solve_forces(st, modes)
    assert np.linalg.norm(residual(st, lam)) < 1e-6
    assert mc.friction_use(st, modes, lam) == pytest.approx(1.0, abs=1e-6)
    assert m.solve_forces_reserved(st, modes, 0.05) is None
    th = -0.3
    c = np.array([1.5, 0.0]) + se2.rotation(th) @ np.array([-0.5, 0.5])  # the front corner stays at (1.5, 0)
    tipped = m.state([c[0], c[1], th])
    assert len(tipped.env) == 1
    modes = ("fixed", "strained")
    reserved = m.solve_forces_reserved(tipped, modes, 0.2)
    assert reserved is not None and np.linalg.norm(residual(tipped, reserved)) < 1e-6
    assert mc.friction_use(tipped, modes, reserved) == pytest.approx(0.8, abs=1e-6)
    assert mc.friction_use(tipped, modes, m.solve_forces(tipped, modes)) > 0.85  # least norm: near the edge
