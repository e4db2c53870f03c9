"""simulate() reproduces the lecture's script; inverse_kinematics recovers the inputs."""

import math

from closed_form import constant_twist_pose
from mobile_robot_kinematics.core.kinematics import jacobian
from mobile_robot_kinematics.core.simulation import (
    inverse_kinematics, simulate, simulate_loop, time_grid)
import numpy as np
import pytest


LECTURE_ZETA = (0.1, 0.05, 0.0)
LECTURE_ETA0 = (0.0, 0.0, math.pi / 4)


def lecture_script(zeta, eta0, dt, ts):
    """Return the MATLAB script line by line: eta(:, i+1) = eta(:, i) + dt * J(psi) * zeta."""
    t = np.arange(0.0, ts + dt / 2, dt)
    eta = np.zeros((3, t.size + 1))
    eta[:, 0] = eta0
    for i in range(t.size):
        eta[:, i + 1] = eta[:, i] + dt * (jacobian(eta[2, i]) @ np.asarray(zeta))
    return t, eta[:, :t.size].T


def test_lecture_final_pose():
    """psi0 = pi/4, u = 0.1, v = 0.05, r = 0, dt = 0.1, 10 s ends at (0.35355339, 1.06066017)."""
    result = simulate(LECTURE_ZETA, LECTURE_ETA0, 0.1, 10.0)
    assert result.t.shape == (101,)
    assert result.t[0] == 0.0 and result.t[-1] == pytest.approx(10.0)
    assert result.eta[-1, 0] == pytest.approx(0.35355339, abs=1e-8)
    assert result.eta[-1, 1] == pytest.approx(1.06066017, abs=1e-8)
    assert result.eta[-1, 2] == pytest.approx(math.pi / 4, abs=1e-15)
    # The straight line's closed form: 10 s of (u, v) rotated by pi/4.
    exact = constant_twist_pose(LECTURE_ETA0, LECTURE_ZETA, [10.0])[0]
    np.testing.assert_allclose(result.eta[-1], exact, atol=1e-12)


def test_matches_the_lecture_script_to_rounding():
    """The vectorized run equals the script's recursion sample by sample, also with r != 0."""
    for zeta in (LECTURE_ZETA, (0.2, -0.1, 0.4)):
        t, eta = lecture_script(zeta, LECTURE_ETA0, 0.1, 10.0)
        result = simulate(zeta, LECTURE_ETA0, 0.1, 10.0)
        np.testing.assert_allclose(result.t, t, atol=1e-12)
        np.testing.assert_allclose(result.eta, eta, atol=1e-12)


def test_result_arrays():
    """t, eta, zeta and eta_dot all have N rows; eta_dot = J(psi) zeta row by row."""
    result = simulate((0.2, 0.1, 0.3), (1.0, 2.0, 0.0), 0.05, 2.0)
    n = round(2.0 / 0.05) + 1
    assert result.t.shape == (n,) and result.eta.shape == result.zeta.shape == (n, 3)
    expected = np.einsum('nij,nj->ni', jacobian(result.eta[:, 2]), result.zeta)
    np.testing.assert_allclose(result.eta_dot, expected, atol=1e-15)


@pytest.mark.parametrize('method, tolerance', [('euler', 0.0), ('exact', 0.0), ('rk4', 1e-14)])
@pytest.mark.parametrize('sampled', [False, True])
def test_vectorized_run_is_the_scalar_loop(method, tolerance, sampled):
    """20,000 steps without a Python loop equal the per-step loop: bit for bit (euler, exact)."""
    t = time_grid(0.01, 200.0)
    zeta = (0.1, 0.05, 0.2)
    if sampled:
        zeta = np.column_stack([0.1 + 0.05 * np.sin(t), 0.05 * np.cos(t), 0.2 * np.sin(0.3 * t)])
    result = simulate(zeta, (0.3, -0.2, math.pi / 4), 0.01, 200.0, method)
    loop = simulate_loop(zeta, (0.3, -0.2, math.pi / 4), 0.01, 200.0, method)
    assert np.abs(result.eta - loop).max() <= tolerance
    np.testing.assert_array_equal(result.zeta, np.broadcast_to(zeta, (t.size, 3)))
    np.testing.assert_allclose(result.eta_dot, [
        (math.cos(p) * u - math.sin(p) * v, math.sin(p) * u + math.cos(p) * v, r)
        for p, (u, v, r) in zip(result.eta[:, 2], result.zeta)], rtol=0, atol=1e-15)


def test_time_grid_is_matlab_colon():
    """0:dt:ts gives round(ts / dt) + 1 samples, even where ts / dt is not exact in binary."""
    assert time_grid(0.1, 10.0).size == 101
    assert time_grid(0.01, 1.0).size == 101
    assert time_grid(0.3, 0.9).size == 4
    with pytest.raises(ValueError, match='dt must be'):
        time_grid(0.0, 1.0)
    with pytest.raises(ValueError, match='t_final must be'):
        time_grid(0.1, 0.01)


def test_array_zeta_row_per_sample():
    """Row i of an (N, 3) zeta is held over [t_i, t_i+1): a turn then a straight."""
    t = time_grid(0.1, 2.0)
    zeta = np.zeros((t.size, 3))
    zeta[:10] = (0.0, 0.0, math.pi / 2)   # turn 90 degrees in one second
    zeta[10:] = (1.0, 0.0, 0.0)           # then drive 1 m
    result = simulate(zeta, (0.0, 0.0, 0.0), 0.1, 2.0, method='exact')
    np.testing.assert_allclose(result.eta[-1], (0.0, 1.0, math.pi / 2), atol=1e-12)


def test_callable_zeta_feedback():
    """A feedback zeta(t, eta) = -eta drives x to x0 (1 - dt)^N under Euler."""
    result = simulate(lambda t, eta: (-eta[0], 0.0, 0.0), (1.0, 0.0, 0.0), 0.1, 1.0)
    np.testing.assert_allclose(result.eta[:, 0], 0.9 ** np.arange(11), rtol=1e-12)
    np.testing.assert_allclose(result.zeta[:, 0], -result.eta[:, 0])


def test_callable_zeta_equals_constant_zeta():
    """The loop path and the vectorized path agree for the same constant command."""
    for method in ('euler', 'rk4', 'exact'):
        looped = simulate(lambda t, eta: (0.3, 0.1, 0.7), (0, 0, 1), 0.1, 10.0, method)
        vector = simulate((0.3, 0.1, 0.7), (0, 0, 1), 0.1, 10.0, method)
        np.testing.assert_allclose(looped.eta, vector.eta, atol=1e-12)


@pytest.mark.parametrize('bad, message', [
    ((0.1, 0.2), r'zeta must be \(u, v, r\)'),
    ((0.1, float('nan'), 0.0), 'zeta must be finite'),
])
def test_bad_zeta_refused(bad, message):
    """A wrong shape or a NaN is refused with a message, not propagated."""
    with pytest.raises(ValueError, match=message):
        simulate(bad)


def test_bad_eta0_and_bad_feedback_refused():
    """A non-finite eta0 or a feedback returning NaN is refused by name."""
    with pytest.raises(ValueError, match='eta0 must be 3 finite numbers'):
        simulate((0.1, 0, 0), eta0=(0, float('inf'), 0))
    with pytest.raises(ValueError, match='must return 3 finite numbers'):
        simulate(lambda t, eta: (float('nan'), 0, 0))


@pytest.mark.parametrize('method', ['euler', 'exact'])
def test_inverse_kinematics_recovers_zeta(method):
    """simulate, then inverse_kinematics on the samples, gives back the time-varying zeta."""
    t = time_grid(0.05, 5.0)
    zeta = np.column_stack([0.3 + 0.1 * np.sin(t), 0.2 * np.cos(2 * t), 0.8 * np.sin(0.5 * t)])
    result = simulate(zeta, (0.5, -0.5, 3.0), 0.05, 5.0, method)
    recovered = inverse_kinematics(result.t, result.eta, method)
    np.testing.assert_allclose(recovered[:-1], zeta[:-1], atol=1e-10)


def test_inverse_kinematics_unwraps_heading():
    """A heading sampled wrapped across +-pi still gives the small true yaw rate."""
    t = np.array([0.0, 0.1, 0.2])
    eta = np.array([[0.0, 0.0, math.pi - 0.01], [0.0, 0.0, -math.pi + 0.01],
                    [0.0, 0.0, -math.pi + 0.03]])
    zeta = inverse_kinematics(t, eta)
    np.testing.assert_allclose(zeta[:, 2], [0.2, 0.2, 0.2], atol=1e-9)


def test_inverse_kinematics_of_a_circle_closed_form():
    """A circle of radius R at speed V: u = V, v = 0, r = V / R (exact inversion)."""
    t = time_grid(0.1, 10.0)
    radius, speed = 2.0, 0.5
    eta = constant_twist_pose((0.0, 0.0, 0.0), (speed, 0.0, speed / radius), t)
    zeta = inverse_kinematics(t, eta, method='exact')
    np.testing.assert_allclose(zeta, np.broadcast_to((speed, 0.0, speed / radius), zeta.shape),
                               atol=1e-12)


def test_inverse_kinematics_bad_input():
    """Too few samples or non-increasing t are refused."""
    with pytest.raises(ValueError, match='N >= 2'):
        inverse_kinematics([0.0], [[0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match='strictly increasing'):
        inverse_kinematics([0.0, 0.0], np.zeros((2, 3)))
