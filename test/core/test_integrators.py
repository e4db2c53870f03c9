"""One integration step per method, against the closed form, and its order of accuracy."""

import math

from closed_form import constant_twist_pose
from mobile_robot_kinematics.core.integrators import (
    euler_step, exact_step, increments, METHODS, rk4_step, step_function, twist_jacobian)
from mobile_robot_kinematics.core.simulation import simulate, simulate_loop
import numpy as np
import pytest


CURVE = ((0.3, 0.1, 0.0), (0.5, -0.2, 0.8))  # eta0, a constant curved twist


def final_error(method, dt, t_final=10.0):
    """Return the final position error of a curved run against the closed form."""
    eta0, zeta = CURVE
    result = simulate(zeta, eta0, dt, t_final, method)
    exact = constant_twist_pose(eta0, zeta, result.t[-1:])[0]
    return float(np.hypot(*(result.eta[-1, :2] - exact[:2])))


def test_euler_step_is_the_lectures_formula():
    """The step is eta + dt J(psi) zeta, written out by hand."""
    x, y, psi = euler_step((1.0, 2.0, 0.5), (0.3, 0.1, 0.2), 0.1)
    assert x == pytest.approx(1.0 + 0.1 * (0.3 * math.cos(0.5) - 0.1 * math.sin(0.5)), abs=1e-15)
    assert y == pytest.approx(2.0 + 0.1 * (0.3 * math.sin(0.5) + 0.1 * math.cos(0.5)), abs=1e-15)
    assert psi == pytest.approx(0.52, abs=1e-15)


def test_euler_error_halves_when_dt_halves():
    """First order: the error ratio between dt and dt / 2 is close to 2."""
    errors = [final_error('euler', dt) for dt in (0.1, 0.05, 0.025)]
    assert errors[0] > 1e-3
    for coarse, fine in zip(errors, errors[1:]):
        assert 1.8 < coarse / fine < 2.2


def test_rk4_error_drops_sixteen_fold():
    """Fourth order: the error ratio between dt and dt / 2 is close to 16."""
    errors = [final_error('rk4', dt) for dt in (0.4, 0.2, 0.1)]
    for coarse, fine in zip(errors, errors[1:]):
        assert 13.0 < coarse / fine < 19.0


@pytest.mark.parametrize('dt', [0.01, 0.1, 1.0, 5.0])
def test_exact_is_exact_for_any_step(dt):
    """The SE(2) exponential reproduces the closed form to 1e-12, even for huge steps."""
    assert final_error('exact', dt, t_final=20.0) < 1e-12


def test_exact_straight_line_limit():
    """At r = 1e-12 the exact step agrees with the straight line, smoothly."""
    eta0, zeta = (0.0, 0.0, 0.7), (0.4, 0.3, 1e-12)
    straight = constant_twist_pose(eta0, (0.4, 0.3, 0.0), [2.0])[0]
    np.testing.assert_allclose(exact_step(eta0, zeta, 2.0)[:2], straight[:2], atol=1e-12)
    np.testing.assert_allclose(exact_step(eta0, (0.4, 0.3, 0.0), 2.0)[:2], straight[:2],
                               atol=1e-15)
    # Either side of the series switch the step is continuous.
    a = exact_step(eta0, (0.4, 0.3, 0.99999e-4), 1.0)
    b = exact_step(eta0, (0.4, 0.3, 1.00001e-4), 1.0)
    np.testing.assert_allclose(a, b, atol=1e-8)


def test_rk4_step_is_the_classical_scheme():
    """rk4_step equals four generic RK stages of f(eta) = J(psi) zeta."""
    eta, zeta, h = np.array([0.1, -0.2, 1.1]), np.array([0.7, 0.2, -1.3]), 0.3

    def f(state):
        c, s = math.cos(state[2]), math.sin(state[2])
        return np.array([c * zeta[0] - s * zeta[1], s * zeta[0] + c * zeta[1], zeta[2]])
    k1 = f(eta)
    k2 = f(eta + 0.5 * h * k1)
    k3 = f(eta + 0.5 * h * k2)
    k4 = f(eta + h * k3)
    expected = eta + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(rk4_step(tuple(eta), tuple(zeta), h), expected, atol=1e-15)


@pytest.mark.parametrize('method', METHODS)
def test_vectorized_increments_match_scalar_steps(method):
    """The array form used by simulate equals the scalar step the node uses."""
    rng = np.random.default_rng(7)
    psi = rng.uniform(-4, 4, 200)
    zeta = rng.normal(size=(200, 3))
    zeta[:10, 2] = 0.0
    zeta[10:20, 2] = 1e-9
    inc = increments(method, psi, zeta, 0.1)
    step = step_function(method)
    for i in range(200):
        expected = np.subtract(step((0.0, 0.0, psi[i]), tuple(zeta[i]), 0.1), (0.0, 0.0, psi[i]))
        np.testing.assert_allclose(inc[i], expected, atol=1e-14)


@pytest.mark.parametrize('method', METHODS)
def test_vectorized_simulation_equals_step_loop(method):
    """Vectorized and per-step loop runs agree to 1e-12 over 1000 steps."""
    eta0, zeta = CURVE
    looped = simulate_loop(zeta, eta0, 0.01, 10.0, method)
    np.testing.assert_allclose(simulate(zeta, eta0, 0.01, 10.0, method).eta, looped, atol=1e-12)


def test_unknown_method_named():
    """An unknown method is refused with its name and the choices."""
    with pytest.raises(ValueError, match=r"unknown integration method 'heun'.*euler, rk4, exact"):
        step_function('heun')


@pytest.mark.parametrize('method', ('euler', 'exact'))
@pytest.mark.parametrize('r', (0.8, 1e-6, 0.0))
def test_twist_jacobian_is_the_derivative_of_the_step(method, r):
    """G = d increment / d zeta equals central differences of the step (series near r = 0)."""
    psi, zeta, dt, h = np.array([0.7]), np.array([[0.5, -0.2, r]]), np.array([0.3]), 1e-6
    g = twist_jacobian(method, psi, zeta, dt)[0]
    for k in range(3):
        plus, minus = zeta.copy(), zeta.copy()
        plus[0, k] += h
        minus[0, k] -= h
        column = (increments(method, psi, plus, dt) - increments(method, psi, minus, dt)) / (2 * h)
        assert np.allclose(g[:, k], column[0], rtol=0.0, atol=1e-8), (k, g[:, k], column[0])
