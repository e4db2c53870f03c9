"""The tracking law: closed-form error decay, pure feedforward, saturation, the unicycle law."""

import math

from mobile_robot_kinematics.core.control import (
    body_error, lookahead_command, pose_error, saturate, tracking_command)
from mobile_robot_kinematics.core.simulation import simulate
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
import numpy as np
import pytest


FIG8 = AnalyticTrajectory('figure8', size=1.0, period=20.0)


def run(traj, eta0, gains=(1.0, 1.0, 1.0), holonomic=True, dt=0.01, t_final=20.0):
    """Close the loop offline with simulate(callable) and return (t, position error)."""
    def policy(t, eta):
        eta_d, eta_dot_d = traj.sample(t)
        if holonomic:
            return tracking_command(eta, eta_d, eta_dot_d, gains)
        return lookahead_command(eta, eta_d, eta_d, eta_dot_d, gains, 0.1)
    result = simulate(policy, eta0, dt, t_final, 'exact')
    eta_d, _ = traj.sample(result.t)
    return result.t, np.hypot(*(result.eta[:, :2] - eta_d[:, :2]).T), result


def test_feedforward_alone_is_the_lectures_inverse_kinematics():
    """On the reference the command is zeta = J^-1(psi) eta_dot_d."""
    eta = (0.3, 0.2, 1.0)
    zeta = tracking_command(eta, eta, (0.5, -0.2, 0.1), (1.0, 1.0, 1.0))
    c, s = math.cos(1.0), math.sin(1.0)
    np.testing.assert_allclose(zeta, (c * 0.5 - s * 0.2, -s * 0.5 - c * 0.2, 0.1), atol=1e-15)


def test_error_decays_as_exp_minus_k_t():
    """A still reference: each world-frame error component decays as exp(-k t), its own k."""
    gains = (0.5, 1.0, 2.0)
    result = simulate(lambda t, eta: tracking_command(eta, (0, 0, 0), (0, 0, 0), gains),
                      (1.0, -1.0, 0.5), 0.001, 4.0, 'exact')
    n = np.arange(result.t.size)
    # Held over each 1 ms step, the law gives e[n] = e0 (1 - k dt)^n -> e0 exp(-k t).
    np.testing.assert_allclose(result.eta[:, 2], 0.5 * (1 - 2.0 * 0.001) ** n, rtol=1e-9)
    np.testing.assert_allclose(result.eta[:, 0], (1 - 0.5 * 0.001) ** n, rtol=2e-3)
    np.testing.assert_allclose(result.eta[:, 1], -(1 - 0.001) ** n, rtol=2e-3)
    np.testing.assert_allclose(result.eta[-1], (math.exp(-2.0), -math.exp(-4.0),
                                                0.5 * math.exp(-8.0)), rtol=1e-2)


def test_on_trajectory_tracking_is_tight():
    """Starting on the figure8, the RMS error over a lap is well under 1 cm."""
    eta0, _ = FIG8.sample(0.0)
    _, error, _ = run(FIG8, eta0)
    assert math.sqrt(np.mean(error ** 2)) < 1e-3


def test_offset_start_decays_with_gain():
    """0.5 m and 90 degrees off: the error follows exp(-k t), under 1 cm after 5 / k s."""
    eta0, _ = FIG8.sample(0.0)
    start = (eta0[0], eta0[1] - 0.5, eta0[2] + math.pi / 2)
    for k in (1.0, 2.0):
        t, error, _ = run(FIG8, start, gains=(k, k, k), t_final=6.0)
        assert error[0] == pytest.approx(0.5)
        i = np.searchsorted(t, 5.0 / k)
        assert error[i] < 0.01
        np.testing.assert_allclose(error[i], 0.5 * math.exp(-5.0), rtol=0.3, atol=5e-4)


def test_zero_gains_keep_the_start_error():
    """With gains 0 the lecture's open loop keeps a start offset for ever (here: translated)."""
    eta0, _ = FIG8.sample(0.0)
    t, error, _ = run(FIG8, (eta0[0] + 0.2, eta0[1], eta0[2]), gains=(0, 0, 0))
    np.testing.assert_allclose(error, 0.2, atol=2e-3)


def test_unicycle_lookahead_law_tracks_and_never_slides():
    """The lookahead law tracks the figure8 with v = 0 at every step."""
    eta0, _ = FIG8.sample(0.0)
    _, error, result = run(FIG8, eta0, holonomic=False)
    assert np.all(result.zeta[:, 1] == 0.0)
    assert math.sqrt(np.mean(error ** 2)) < 2e-3


def test_saturate_keeps_direction():
    """|(u, v)| is limited as a vector; |r| clipped; 0 disables."""
    u, v, r = saturate((3.0, 4.0, -2.0), 1.0, 0.5)
    assert math.hypot(u, v) == pytest.approx(1.0)
    assert v / u == pytest.approx(4.0 / 3.0)
    assert r == -0.5
    assert saturate((3.0, 4.0, -2.0), 0.0, 0.0) == (3.0, 4.0, -2.0)


def test_errors_wrap_and_rotate():
    """The yaw error is wrapped; the body error is the world error seen from the robot."""
    assert pose_error((0, 0, math.pi - 0.1), (0, 0, -math.pi + 0.1))[2] == pytest.approx(-0.2)
    np.testing.assert_allclose(body_error((0.0, 1.0, 0.0), (0.0, 0.0, math.pi / 2)),
                               (1.0, 0.0, -math.pi / 2), atol=1e-15)
