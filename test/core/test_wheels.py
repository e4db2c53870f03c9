"""Wheel configurations: zeta = W omega, W^+ in closed form, conventions checkable by hand."""

import math

from mobile_robot_kinematics.core.wheels import (
    differential, make_drive, mecanum, omni, saturate_wheels, skid_steer)
import numpy as np
import pytest


R = 0.05
HOLONOMIC = [mecanum(R, 0.2, 0.15), omni(R, 0.2), omni(R, 0.2, (0.0, 90.0, 180.0, 270.0))]
ALL = HOLONOMIC + [differential(R, 0.3), skid_steer(R, 0.3, 0.2)]


@pytest.mark.parametrize('drive', HOLONOMIC, ids=lambda d: f'{d.name}{d.wheel_count}')
def test_holonomic_w_times_w_pinv_is_identity(drive):
    """W W^+ = I: every body twist can be made; degree of mobility 3."""
    np.testing.assert_allclose(drive.W @ drive.W_pinv, np.eye(3), atol=1e-12)
    assert drive.mobility == 3 and drive.holonomic


@pytest.mark.parametrize('drive', ALL, ids=lambda d: f'{d.name}{d.wheel_count}')
def test_round_trips(drive):
    """Feasible twists survive zeta -> omega -> zeta; W^+ W is a projection on wheel space."""
    rng = np.random.default_rng(2)
    zeta = rng.normal(size=(50, 3))
    if not drive.holonomic:
        zeta[:, 1] = 0.0
    np.testing.assert_allclose(drive.to_body(drive.to_wheels(zeta)), zeta, atol=1e-12)
    P = drive.W_pinv @ drive.W
    np.testing.assert_allclose(P @ P, P, atol=1e-12)


@pytest.mark.parametrize('drive', ALL, ids=lambda d: f'{d.name}{d.wheel_count}')
def test_straight_ahead_turns_every_wheel_at_u_over_r(drive):
    """Straight ahead at u: every wheel at u / R (omni: by its rolling direction)."""
    omega = drive.to_wheels((0.5, 0.0, 0.0))
    if drive.name == 'omni':
        angles = np.arctan2(drive.positions[:, 1], drive.positions[:, 0])
        np.testing.assert_allclose(omega, -np.sin(angles) * 0.5 / R, atol=1e-12)
    else:
        np.testing.assert_allclose(omega, 0.5 / R, atol=1e-12)


def test_differential_spin_and_no_sideways():
    """A pure spin r turns left/right at -/+ r (track / 2) / R; v is infeasible, projected."""
    drive = differential(R, 0.3)
    np.testing.assert_allclose(drive.to_wheels((0.0, 0.0, 2.0)), [-2.0 * 0.15 / R,
                                                                  2.0 * 0.15 / R])
    assert drive.mobility == 2 and not drive.holonomic
    assert not drive.is_feasible((0.2, 0.1, 0.0))
    assert drive.residual((0.2, 0.1, 0.0)) == pytest.approx(0.1)
    np.testing.assert_allclose(drive.nearest_feasible((0.2, 0.1, 0.3)), (0.2, 0.0, 0.3))
    np.testing.assert_allclose(drive.to_body([10.0, 10.0]), (0.5, 0.0, 0.0), atol=1e-15)


def test_mecanum_sideways_pattern():
    """Sideways v > 0 (left) turns FL, RR backwards and FR, RL forwards, each at v / R."""
    drive = mecanum(R, 0.2, 0.15)
    np.testing.assert_allclose(drive.to_wheels((0.0, 0.3, 0.0)), np.array([-1, 1, 1, -1]) * 6.0)
    k = 0.35
    np.testing.assert_allclose(drive.to_wheels((0.0, 0.0, 1.0)), np.array([-1, 1, -1, 1]) * k / R)
    assert drive.wheel_names[0] == 'front_left_wheel_joint'


def test_omni_three_wheels_closed_form():
    """Wheel i rolls at (-sin a_i u + cos a_i v + L r) / R."""
    drive = omni(R, 0.2)
    a = np.radians([0.0, 120.0, 240.0])
    zeta = np.array([0.3, -0.2, 0.7])
    expected = (-np.sin(a) * zeta[0] + np.cos(a) * zeta[1] + 0.2 * zeta[2]) / R
    np.testing.assert_allclose(drive.to_wheels(zeta), expected, atol=1e-12)


def test_skid_steer_is_differential_with_two_wheels_a_side():
    """Each side's wheels turn together, as the two-wheel drive's."""
    two, four = differential(R, 0.3), skid_steer(R, 0.3, 0.2)
    zeta = (0.4, 0.0, -0.8)
    left, right = two.to_wheels(zeta)
    np.testing.assert_allclose(four.to_wheels(zeta), [left, right, left, right])
    np.testing.assert_allclose(four.to_body(four.to_wheels(zeta)), zeta, atol=1e-12)


def test_wheel_limit_keeps_direction():
    """Scaling the whole omega keeps the motion's direction; 0 is no limit."""
    drive = mecanum(R, 0.2, 0.15)
    zeta = np.array([1.0, 0.5, 0.5])
    omega = saturate_wheels(drive.to_wheels(zeta), 10.0)
    assert np.max(np.abs(omega)) == pytest.approx(10.0)
    limited = drive.to_body(omega)
    np.testing.assert_allclose(limited / np.linalg.norm(limited), zeta / np.linalg.norm(zeta))
    np.testing.assert_allclose(saturate_wheels([1.0, -50.0], 0.0), [1.0, -50.0])


@pytest.mark.parametrize('kwargs, message', [
    ({'name': 'tracks'}, 'unknown drive'), ({'wheel_radius': 0.0}, 'wheel_radius must be'),
    ({'track_width': math.nan}, 'track_width must be')])
def test_bad_geometry(kwargs, message):
    """Bad geometry is named."""
    args = {'name': 'differential', 'wheel_radius': R, 'track_width': 0.3, 'half_length': 0.2,
            'half_width': 0.15, 'base_radius': 0.2}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        make_drive(**args)


def test_degenerate_omni_refused():
    """Omni wheels that cannot make every twist (all parallel) are refused."""
    with pytest.raises(ValueError, match='rank < 3'):
        omni(R, 0.2, (0.0, 180.0, 0.0))
