"""J(psi), its closed-form inverse, and the body/world velocity maps."""

import math

from mobile_robot_kinematics.core.kinematics import (
    body_to_world, jacobian, jacobian_inv, world_to_body, wrap_angle, wrap_angle_scalar)
import numpy as np
import pytest


PSI = np.linspace(-4.0 * math.pi, 4.0 * math.pi, 1001)


def test_jacobian_is_the_lectures_matrix():
    """J(psi) = [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]] at a hand-checked angle."""
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(jacobian(0.3), [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_inverse_is_transpose_and_det_is_one_over_many_angles():
    """J J^-1 = I, J^-1 = J^T and det J = 1 for 1001 headings, as (N, 3, 3) arrays."""
    j, j_inv = jacobian(PSI), jacobian_inv(PSI)
    assert j.shape == (PSI.size, 3, 3)
    np.testing.assert_allclose(j @ j_inv, np.broadcast_to(np.eye(3), j.shape), atol=1e-15)
    np.testing.assert_allclose(j_inv, np.swapaxes(j, 1, 2))
    np.testing.assert_allclose(np.linalg.det(j), 1.0, atol=1e-14)
    np.testing.assert_allclose(j_inv, np.linalg.inv(j), atol=1e-14)


def test_body_to_world_matches_matrix_product_and_round_trips():
    """eta_dot = J zeta as a matrix product, and zeta = J^-1 eta_dot recovers zeta."""
    rng = np.random.default_rng(1)
    zeta = rng.normal(size=(PSI.size, 3))
    eta_dot = body_to_world(PSI, zeta)
    np.testing.assert_allclose(eta_dot, np.einsum('nij,nj->ni', jacobian(PSI), zeta), atol=1e-14)
    np.testing.assert_allclose(world_to_body(PSI, eta_dot), zeta, atol=1e-14)


def test_scalar_cases():
    """Forward at psi = pi/2 turns u into +y and v into -x (REP 103: x forward, y left)."""
    np.testing.assert_allclose(body_to_world(math.pi / 2, [1.0, 0.0, 0.5]), [0, 1, 0.5],
                               atol=1e-15)
    np.testing.assert_allclose(body_to_world(math.pi / 2, [0.0, 1.0, 0.0]), [-1, 0, 0],
                               atol=1e-15)
    np.testing.assert_allclose(world_to_body(math.pi / 2, [0.0, 1.0, 0.0]), [1, 0, 0],
                               atol=1e-15)


@pytest.mark.parametrize('angle, expected', [
    (0.0, 0.0), (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
    (2 * math.pi + 0.1, 0.1), (-2 * math.pi - 0.1, -0.1), (7.0, 7.0 - 2 * math.pi)])
def test_wrap_angle(angle, expected):
    """Wrapping lands in (-pi, pi], scalar and array alike."""
    assert wrap_angle(angle) == pytest.approx(expected, abs=1e-12)
    assert wrap_angle_scalar(angle) == pytest.approx(expected, abs=1e-12)
    assert wrap_angle(np.array([angle]))[0] == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_array_range():
    """Every wrapped angle is in (-pi, pi] and differs from the input by a multiple of 2 pi."""
    wrapped = wrap_angle(PSI)
    assert np.all(wrapped > -math.pi) and np.all(wrapped <= math.pi)
    turns = (PSI - wrapped) / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
