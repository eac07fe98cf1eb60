import math

import numpy as np
import pytest

from uav_manip_planner import se2


def expm_series(a, terms=40):
    out, term = np.eye(3), np.eye(3)
    for k in range(1, terms):
        term = term @ a / k
        out = out + term
    return out


rng = np.random.default_rng(7)
TWISTS = [rng.normal(size=3) * [1, 1, 1.2] for _ in range(20)] + [np.array([0.3, -0.2, 0.0]), np.array([0, 0, 1e-12])]


@pytest.mark.parametrize("xi", TWISTS)
def test_exp_matches_matrix_series(xi):
    assert np.allclose(se2.exp(xi), expm_series(se2.wedge(xi)), atol=1e-10)


@pytest.mark.parametrize("xi", TWISTS)
def test_log_inverts_exp(xi):
    xi = xi.copy()
    xi[2] = se2.wrap(xi[2])
    assert np.allclose(se2.log(se2.exp(xi)), xi, atol=1e-9)


def test_wedge_vee_round_trip():
    for xi in TWISTS:
        assert np.allclose(se2.vee(se2.wedge(xi)), xi)


def test_pose_matrix_round_trip_and_wrap():
    for _ in range(50):
        q = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-10, 10)])
        back = se2.matrix_to_pose(se2.pose_to_matrix(q))
        assert -math.pi <= back[2] < math.pi
        assert np.allclose(back[:2], q[:2]) and abs(se2.wrap(back[2] - q[2])) < 1e-12


def test_body_velocity_integrates_back():
    q0, q1 = np.array([0.5, 1.0, 0.3]), np.array([2.0, -0.5, -2.8])
    v = se2.body_velocity(q0, q1, dt=2.0)
    q = se2.integrate(q0, v, 2.0)
    assert np.allclose(q[:2], q1[:2]) and abs(se2.wrap(q[2] - q1[2])) < 1e-12
    # half way along the same twist is half the rotation (3.7)
    assert abs(se2.wrap(se2.integrate(q0, v, 1.0)[2] - q0[2]) - se2.wrap(q1[2] - q0[2]) / 2) < 1e-12


def test_body_velocity_is_the_log_of_the_matrix_product_3_8():
    """The written-out body_velocity is log(g(q0)^-1 g(q1)) / dt (3.8), also for turns near pi and
    angles given beyond [-pi, pi)."""
    for _ in range(300):
        q0 = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-10, 10)])
        q1 = q0 + rng.normal(size=3) * rng.choice([0.0, 0.01, 1.0, 3.0], 3)
        dt = rng.uniform(0.2, 3.0)
        expected = se2.log(se2.inverse(se2.pose_to_matrix(q0)) @ se2.pose_to_matrix(q1)) / dt
        assert np.allclose(se2.body_velocity(q0, q1, dt), expected, atol=1e-9)


@pytest.mark.parametrize("xi", TWISTS)
def test_integrate_is_the_matrix_product_3_7(xi):
    for _ in range(3):
        q = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi)])
        dt = rng.uniform(0.1, 2.0)
        expected = se2.matrix_to_pose(se2.pose_to_matrix(q) @ expm_series(se2.wedge(xi * dt)))
        got = se2.integrate(q, xi, dt)
        assert np.allclose(got[:2], expected[:2], atol=1e-9) and abs(se2.wrap(got[2] - expected[2])) < 1e-12
        assert -math.pi <= got[2] < math.pi


def test_adjoint_conjugates_twists():
    for _ in range(10):
        g = se2.pose_to_matrix(rng.normal(size=3))
        xi = rng.normal(size=3)
        assert np.allclose(g @ se2.exp(xi) @ se2.inverse(g), se2.exp(se2.adjoint(g) @ xi), atol=1e-10)


def test_distance_3_9():
    assert se2.distance([0, 0, 0], [3, 4, 0]) == pytest.approx(5.0)
    # the angular term takes the short way round
    assert se2.distance([0, 0, 3.0], [0, 0, -3.0], w_r=2.0) == pytest.approx(2 * (2 * math.pi - 6.0))
    nodes = rng.normal(size=(30, 3))
    q = np.array([0.2, -0.1, 2.9])
    assert np.allclose(se2.distances(nodes, q, 0.7), [se2.distance(n, q, 0.7) for n in nodes])


def test_rotation_is_the_pose_matrix_block_and_composes():
    for a, b in [(0.3, -1.2), (3.0, 2.5), (-0.7, 0.0)]:
        assert np.allclose(se2.rotation(a), se2.pose_to_matrix([1.0, 2.0, a])[:2, :2])
        assert np.allclose(se2.rotation(a) @ se2.rotation(b), se2.rotation(a + b))
        assert np.allclose(se2.rotation(a).T @ se2.rotation(a), np.eye(2))
