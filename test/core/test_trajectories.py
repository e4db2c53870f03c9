"""Built-in trajectories: positions, analytic rates against finite differences, headings."""

import math

from mobile_robot_kinematics.core.trajectories import (
    AnalyticTrajectory, HEADINGS, SampledTrajectory, SHAPES,
    times_by_arc_length)
from mobile_robot_kinematics.resources import load_trajectory_csv
import numpy as np
import pytest


@pytest.mark.parametrize('shape', SHAPES)
@pytest.mark.parametrize('heading', HEADINGS)
def test_rates_are_derivatives(shape, heading):
    """eta_dot_d equals the central difference of eta_d (heading unwrapped)."""
    traj = AnalyticTrajectory(shape, size=1.5, period=12.0, center=(0.5, -1.0),
                              heading=heading, heading_angle=0.3, spin_rate=0.4)
    t = np.linspace(0.01, 11.99, 2000)
    h = 1e-5
    eta_p, _ = traj.sample(t + h)
    eta_m, _ = traj.sample(t - h)
    diff = (eta_p - eta_m) / (2 * h)
    unwrapped = np.unwrap(np.stack([eta_m[:, 2], eta_p[:, 2]]), axis=0)[1]
    diff[:, 2] = (unwrapped - eta_m[:, 2]) / (2 * h)
    _, eta_dot = traj.sample(t)
    np.testing.assert_allclose(eta_dot, diff, atol=2e-4)


def test_figure8_closed_form():
    """Lemniscate of Gerono: x = a sin(w t), y = a/2 sin(2 w t), heading 45 degrees at t = 0."""
    traj = AnalyticTrajectory('figure8', size=1.0, period=20.0)
    eta, eta_dot = traj.sample(0.0)
    np.testing.assert_allclose(eta, (0.0, 0.0, math.pi / 4), atol=1e-15)
    w = 2 * math.pi / 20.0
    np.testing.assert_allclose(eta_dot[:2], (w, w), atol=1e-15)
    eta, _ = traj.sample(5.0)
    np.testing.assert_allclose(eta[:2], (1.0, 0.0), atol=1e-12)


def test_circle_curvature():
    """On a circle of radius R the tangent heading turns at speed / R."""
    traj = AnalyticTrajectory('circle', size=2.0, period=10.0, center=(1.0, 1.0))
    eta, eta_dot = traj.sample(np.linspace(0, 10, 50))
    np.testing.assert_allclose(np.hypot(eta[:, 0] - 1.0, eta[:, 1] - 1.0), 2.0)
    np.testing.assert_allclose(eta_dot[:, 2], 2 * math.pi / 10.0)
    np.testing.assert_allclose(eta[0], (1.0, -1.0, 0.0), atol=1e-15)


def test_square_stops_and_turns_at_corners():
    """The square visits its four corners, still, turning 90 degrees in place between sides."""
    traj = AnalyticTrajectory('square', size=2.0, period=40.0)
    corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
    for k in range(4):
        eta, eta_dot = traj.sample(10.0 * k)
        np.testing.assert_allclose(eta[:2], corners[k], atol=1e-12)
        np.testing.assert_allclose(eta_dot[:2], 0.0, atol=1e-12)
        np.testing.assert_allclose(eta[2], k * math.pi / 2, atol=1e-12)
    eta, eta_dot = traj.sample(40.0)
    np.testing.assert_allclose(eta, (-1.0, -1.0, 2 * math.pi), atol=1e-12)


def test_heading_modes():
    """The fixed heading holds heading_angle; spin turns at spin_rate from it."""
    fixed = AnalyticTrajectory('circle', heading='fixed', heading_angle=0.7)
    spin = AnalyticTrajectory('circle', heading='spin', heading_angle=0.7, spin_rate=0.2)
    eta, eta_dot = fixed.sample(np.array([0.0, 3.0]))
    np.testing.assert_allclose(eta[:, 2], 0.7)
    np.testing.assert_allclose(eta_dot[:, 2], 0.0)
    eta, eta_dot = spin.sample(3.0)
    assert eta[2] == pytest.approx(0.7 + 0.6) and eta_dot[2] == pytest.approx(0.2)


def test_after_the_end_the_reference_holds():
    """Past the duration the pose is the final one and the rate is zero."""
    traj = AnalyticTrajectory('line', size=2.0, period=4.0)
    eta, eta_dot = traj.sample(10.0)
    np.testing.assert_allclose(eta, (2.0, 0.0, 0.0))
    np.testing.assert_allclose(eta_dot, 0.0)


@pytest.mark.parametrize('kwargs, message', [
    ({'shape': 'spiral'}, 'unknown trajectory'), ({'heading': 'up'}, 'unknown heading'),
    ({'size': 0.0}, 'size must be'), ({'period': float('nan')}, 'period must be'),
    ({'center': (0.0, float('inf'))}, 'center must be')])
def test_bad_shape_parameters(kwargs, message):
    """Each bad shape parameter is refused by name."""
    with pytest.raises(ValueError, match=message):
        AnalyticTrajectory(**kwargs)


def test_sampled_trajectory_interpolates():
    """Linear interpolation, psi unwrapped, segment slopes as rates, hold after the end."""
    traj = SampledTrajectory([1.0, 2.0, 4.0], [[0, 0, 3.0], [1, 0, -3.0], [1, 2, -3.0]])
    assert traj.duration == 3.0
    eta, eta_dot = traj.sample(0.5)
    np.testing.assert_allclose(eta[:2], (0.5, 0.0))
    np.testing.assert_allclose(eta_dot, (1.0, 0.0, 2 * math.pi - 6.0))
    eta, eta_dot = traj.sample(2.0)
    np.testing.assert_allclose(eta[:2], (1.0, 1.0))
    np.testing.assert_allclose(eta_dot, (0.0, 1.0, 0.0))
    eta, eta_dot = traj.sample(9.0)
    np.testing.assert_allclose(eta[:2], (1.0, 2.0))
    np.testing.assert_allclose(eta_dot, 0.0)


def test_times_by_arc_length():
    """Poses are timed by distance / speed; repeated points are dropped."""
    t, eta = times_by_arc_length(np.array([[0, 0, 0], [3, 4, 0], [3, 4, 0], [3, 5, 0]]), 0.5)
    np.testing.assert_allclose(t, [0.0, 10.0, 12.0])
    assert eta.shape == (3, 3)


def write(tmp_path, text):
    """Write a CSV file and return its path."""
    path = tmp_path / 'trajectory.csv'
    path.write_text(text)
    return str(path)


def test_load_trajectory_csv(tmp_path):
    """A t,x,y,psi file (columns in any order, blank lines skipped) loads."""
    path = write(tmp_path, 'x,t,y,psi\n0,0,0,0\n\n1,1,0,0.5\n')
    traj = load_trajectory_csv(path)
    np.testing.assert_allclose(traj.sample(0.5)[0], (0.5, 0.0, 0.25))


@pytest.mark.parametrize('text, message', [
    ('t,x,y\n0,0,0\n1,1,1\n', r':1: missing column psi'),
    ('t,x,y,psi\n0,0,0,0\n1,a,0,0\n', r':3: x is not a number'),
    ('t,x,y,psi\n0,0,0,0\n1,nan,0,0\n', r':3: x is not finite'),
    ('t,x,y,psi\n0,0,0,0\n0,1,0,0\n', r':3: t is not strictly increasing'),
    ('t,x,y,psi\n0,0,0,0\n', r'need at least 2 rows'),
    ('t,x,y,psi\n0,0,0,0\n1,1\n', r':3: expected 4 fields'),
    ('', r':1: empty file'),
])
def test_malformed_trajectory_csv(tmp_path, text, message):
    """Each malformed file is refused with its name, the line and the problem."""
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as error:
        load_trajectory_csv(path)
    assert str(error.value).startswith(path)


@pytest.mark.parametrize('shape', ['line', 'circle', 'figure8', 'square'])
@pytest.mark.parametrize('heading', ['tangent', 'fixed', 'spin'])
def test_one_time_path_equals_the_array_path(shape, heading):
    """sample(t) for one float (plain math, per tick) equals the array path to 1e-15."""
    trajectory = AnalyticTrajectory(shape, 1.3, 17.0, (0.2, -0.4), heading, 0.3, 0.7)
    times = np.linspace(-1.0, 19.0, 401)
    eta, eta_dot = trajectory.sample(times)
    for k, t in enumerate(times.tolist()):
        one, one_dot = trajectory.sample(t)
        assert np.allclose(one, eta[k], rtol=0.0, atol=1e-15)
        assert np.allclose(one_dot, eta_dot[k], rtol=0.0, atol=1e-15)


def test_one_time_path_of_samples_equals_the_array_path():
    """SampledTrajectory: the one-time path interpolates as the array path does."""
    trajectory = SampledTrajectory([0.0, 1.0, 2.5, 4.0], [[0, 0, 0], [1, 0, 0.5], [1, 1, 3.0],
                                                          [0, 1, -3.0]])
    times = np.linspace(-1.0, 5.0, 301)
    eta, eta_dot = trajectory.sample(times)
    for k, t in enumerate(times.tolist()):
        one, one_dot = trajectory.sample(t)
        assert np.array_equal(one, eta[k]) and np.array_equal(one_dot, eta_dot[k])
