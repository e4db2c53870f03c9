"""
Acceleration limits and odometry noise in the plant, against closed forms and statistics.

Statistical bounds are computed, not guessed: Z = 3.29 is the two-sided 99.9 % normal quantile.
A sample mean of n draws of N(0, s^2) lies within Z s / sqrt(n) of 0; a sample standard
deviation within Z s / sqrt(2 n) of s; a sample variance within Z sqrt(2 / (n - 1)) of its
value (relative). For that last to be 10 % takes n >= 2 (Z / 0.1)^2 + 1 = 2166 runs, so the
variance tests use 2200 independent runs (robots of one plant, each drawing its own noise);
100 runs would put 10 % at 0.7 standard deviations of the estimate, a coin toss.
"""

import math

from mobile_robot_kinematics.core.events import PlantEvent
from mobile_robot_kinematics.core.integrators import increments, METHODS, ramp_increments
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.wheels import differential
from mobile_robot_kinematics.tools.drift_demo import drift_figure, drift_run
import numpy as np
import pytest


S = 1_000_000_000
TICK = S // 10
Z = 3.29
RUNS = 2200


def make(n=1, **config):
    """Return a plant of n robots at the origin, the clock started at 0."""
    p = Plant(PlantConfig(**{'cmd_timeout': 0.0, **config}), np.zeros((n, 3)))
    p.advance(0)
    return p


def run(p, seconds, period=TICK, start=0):
    """Advance p in ticks of ``period`` ns for ``seconds``; return the applied twists per tick."""
    twists = []
    for k in range(1, int(round(seconds * S / period)) + 1):
        p.advance(start + k * period)
        twists.append(p.zeta.copy())
    return np.array(twists)


# Ramps ---------------------------------------------------------------------------------------

@pytest.mark.parametrize('method', METHODS)
def test_ramp_reduces_to_the_held_step(method):
    """A ramp from zeta to itself is the held-twist step of the same method."""
    rng = np.random.default_rng(1)
    psi, zeta, h = rng.normal(size=50), rng.normal(size=(50, 3)), rng.uniform(0.01, 0.5, 50)
    assert np.allclose(ramp_increments(method, psi, zeta, zeta, h),
                       increments(method, psi, zeta, h), atol=1e-15, rtol=0)


def test_ramp_integrators_converge_to_the_exact_ramp():
    """A turning, accelerating step: exact matches fine quadrature, rk4 is 4th, euler 1st order."""
    z0, z1, h, psi0 = np.array([0.2, 0.1, 0.3]), np.array([1.0, -0.3, 1.5]), 0.5, 0.4
    n = 400_000
    s = (np.arange(n) + 0.5) / n
    zeta = z0 + s[:, None] * (z1 - z0)
    psi = psi0 + h * (z0[2] * s + 0.5 * (z1[2] - z0[2]) * s * s)
    reference = h * np.array([np.mean(zeta[:, 0] * np.cos(psi) - zeta[:, 1] * np.sin(psi)),
                              np.mean(zeta[:, 0] * np.sin(psi) + zeta[:, 1] * np.cos(psi))])

    def error(method, pieces):
        eta = np.array([0.0, 0.0, psi0])
        for j in range(pieces):
            a, b = z0 + (z1 - z0) * j / pieces, z0 + (z1 - z0) * (j + 1) / pieces
            eta = eta + ramp_increments(method, eta[None, 2], a[None], b[None],
                                        np.array([h / pieces]))[0]
        assert eta[2] == pytest.approx(psi0 + 0.5 * h * (z0[2] + z1[2]), abs=1e-15)
        return np.abs(eta[:2] - reference).max()

    assert error('exact', 1) < 1e-11  # the midpoint reference's own error is ~1e-12
    rk4 = [error('rk4', k) for k in (2, 4, 8)]
    euler = [error('euler', k) for k in (8, 16, 32)]
    assert all(13 < a / b < 19 for a, b in zip(rk4, rk4[1:])), rk4
    assert all(1.8 < a / b < 2.2 for a, b in zip(euler, euler[1:])), euler


@pytest.mark.parametrize('method', METHODS)
def test_step_command_ramps_at_the_limit_direction_kept(method):
    """u, v ramp at exactly 0.5 m/s^2 along (0.6, 0.8); the pose is a t^2 / 2 to 1e-9 m."""
    p = make(max_linear_accel=0.5, integration_method=method)
    p.command(0, (0.6, 0.8, 0.0), 0)
    twists = run(p, 3.0)[:, 0]
    speed = np.hypot(twists[:, 0], twists[:, 1])
    slope = np.diff(np.concatenate(([0.0], speed[:20]))) / 0.1
    assert np.abs(slope - 0.5).max() < 1e-9
    assert np.abs(twists[:, 0] * 0.8 - twists[:, 1] * 0.6).max() < 1e-15
    assert speed[-1] == 1.0
    t = 3.0
    distance = 0.25 * 2.0 ** 2 + (t - 2.0)  # the ramp to 1 m/s in 2 s, then 1 s at 1 m/s
    assert np.hypot(*p.eta[0, :2]) == pytest.approx(distance, abs=1e-9)
    assert p.eta[0, 0] * 0.8 == pytest.approx(p.eta[0, 1] * 0.6, abs=1e-12)


@pytest.mark.parametrize('method', METHODS)
def test_ramp_bends_within_a_step(method):
    """The ramp reaches its target mid-step (0.25 s into a 0.5 s step): integrated piecewise."""
    p = make(max_linear_accel=0.4, integration_method=method, dt=0.5)
    p.command(0, (0.1, 0.0, 0.0), 0)
    p.advance(S // 2)
    assert p.twist() == (0.1, 0.0, 0.0)
    assert p.pose()[0] == pytest.approx(0.5 * 0.4 * 0.25 ** 2 + 0.1 * 0.25, abs=1e-12)


def test_angular_ramp_and_a_stop_decelerate_at_the_limits():
    """The yaw rate ramps at 2 rad/s^2 (psi = t^2); a zero command decelerates at the limits."""
    p = make(max_angular_accel=2.0, max_linear_accel=1.0)
    p.command(0, (1.0, 0.0, 1.0), 0)
    run(p, 0.5)
    assert p.twist() == pytest.approx((0.5, 0.0, 1.0), abs=1e-12)
    assert p.pose()[2] == pytest.approx(0.25 + 0.0, abs=1e-12)  # r: t^2 over 0.5 s
    p.command(0, (0.0, 0.0, 0.0), S // 2)
    twists = run(p, 1.0, start=S // 2)[:, 0]
    assert twists[:5, 0] == pytest.approx([0.4, 0.3, 0.2, 0.1, 0.0], abs=1e-12)
    assert twists[:5, 2] == pytest.approx([0.8, 0.6, 0.4, 0.2, 0.0], abs=1e-12)
    assert p.twist() == (0.0, 0.0, 0.0)


def test_timeout_decelerates_at_the_limit():
    """cmd_timeout ends the command at its deadline; the robot then slows at the limit."""
    p = Plant(PlantConfig(cmd_timeout=0.5, max_linear_accel=1.0), (0.0, 0.0, 0.0))
    p.advance(0)
    p.command(0, (1.0, 0.0, 0.0), 0)
    events = [e.kind for k in range(1, 31) for e in p.advance(k * TICK)]
    assert events.count(PlantEvent.TIMEOUT) == 1
    # Up to 0.5 m/s at 0.5 s, then down at 1 m/s^2: still at 0.5 s, x = 0.125 + 0.125.
    assert p.twist() == (0.0, 0.0, 0.0)
    assert p.pose()[0] == pytest.approx(0.25, abs=1e-12)


def test_wheels_ramp_together():
    """max_wheel_accel: every wheel reaches its target at once, so the motion keeps its shape."""
    drive = differential(0.05, 0.3)
    p = make(drive=drive, max_wheel_accel=10.0)
    p.command_wheels(0, (4.0, 8.0), 0)
    omegas = []
    for k in range(1, 11):
        p.advance(k * TICK)
        omegas.append(p.omega[0].copy())
    omegas = np.array(omegas)
    assert omegas[:8, 1] == pytest.approx(np.arange(1, 9), abs=1e-12)  # the faster at 10
    assert np.allclose(omegas[:, 1], 2.0 * omegas[:, 0], atol=1e-12)
    assert omegas[-1].tolist() == [4.0, 8.0]
    assert p.twist() == pytest.approx(tuple(drive.to_body((4.0, 8.0))), abs=1e-15)


# Noise ---------------------------------------------------------------------------------------

NOISE = (0.02, 0.01, 0.05)


def test_velocity_error_has_the_parameters_mean_and_deviation():
    """10^5 samples (1000 robots x 100 steps): mean and sd within their 99.9 % bounds."""
    p = make(1000, odom_noise=NOISE, noise_seed=7)
    for i in range(1000):
        p.command(i, (0.5, 0.0, 0.2), 0)
    errors = []
    for k in range(1, 101):
        p.advance(k * TICK)
        errors.append(p.odom_zeta - p.zeta)
    errors = np.concatenate(errors)
    n = errors.shape[0]
    assert n == 100_000
    sigma = np.array(NOISE)
    assert np.all(np.abs(errors.mean(axis=0)) < Z * sigma / math.sqrt(n))
    assert np.all(np.abs(errors.std(axis=0) / sigma - 1.0) < Z / math.sqrt(2 * n))


def test_drift_variance_grows_linearly_in_time():
    """Straight runs with noise on u and v: var(x), var(y) = t dt s^2, within 10 % each second."""
    p = make(RUNS, odom_noise=(0.02, 0.01, 0.0), noise_seed=11)
    for i in range(RUNS):
        p.command(i, (0.5, 0.0, 0.0), 0)
    for second in range(1, 11):
        run(p, 1.0, start=(second - 1) * S)
        drift = p.odom_eta - p.eta
        expected = second * 0.1 * np.array([0.02, 0.01]) ** 2
        assert np.all(np.abs(drift[:, :2].var(axis=0, ddof=1) / expected - 1.0) < 0.10), second


def test_same_seed_same_run_other_seed_other_run():
    """Bit-identical odometry for the same seed; another seed differs."""
    def odometry(seed):
        p = make(3, odom_noise=NOISE, noise_seed=seed, max_linear_accel=0.5)
        for i in range(3):
            p.command(i, (0.5, 0.1, 0.3), 0)
        run(p, 2.0)
        return p.odom_eta.copy(), p.odom_zeta.copy()

    a, b, c = odometry(5), odometry(5), odometry(6)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_truth_is_the_noise_free_run():
    """With noise on, the true pose is exactly the run without noise."""
    noisy, clean = make(odom_noise=NOISE), make()
    for p in (noisy, clean):
        p.command(0, (0.5, 0.1, 0.3), 0)
        run(p, 2.0)
    assert np.allclose(noisy.eta, clean.eta, atol=1e-15)
    assert not np.allclose(noisy.odom_eta, noisy.eta, atol=1e-6)


def test_published_covariance_matches_the_empirical_one():
    """A circle with noise on u, v and r: the propagated P matches the spread of 2200 runs."""
    p = make(RUNS, odom_noise=NOISE, noise_seed=3)
    for i in range(RUNS):
        p.command(i, (0.5, 0.0, 0.5), 0)
    run(p, 5.0)
    drift = p.odom_eta - p.eta
    drift[:, 2] = np.angle(np.exp(1j * drift[:, 2]))
    empirical = np.cov(drift.T)
    published = np.mean([p.odom_covariance(i)[0] for i in range(RUNS)], axis=0)
    diagonal = np.diag(published)
    assert np.all(np.abs(np.diag(empirical) / diagonal - 1.0) < 0.10), (empirical, published)
    # The x-y correlation a turning robot builds up, within the same relative bound.
    scale = math.sqrt(diagonal[0] * diagonal[1])
    assert abs(empirical[0, 1] - published[0, 1]) < 0.10 * scale
    _, twist = p.odom_covariance(0)
    assert np.allclose(twist, np.diag(np.square(NOISE)))


def test_wheel_noise_is_seen_through_w():
    """wheel_noise: measured wheel speeds scatter by it; the twist covariance is s^2 W W^T."""
    drive = differential(0.05, 0.3)
    p = make(2000, drive=drive, wheel_noise=0.5, noise_seed=2)
    for i in range(2000):
        p.command_wheels(i, (6.0, 8.0), 0)
    run(p, 0.1)
    measured = p.odom_omega - p.omega
    n = measured.size
    assert abs(measured.std() / 0.5 - 1.0) < Z / math.sqrt(2 * n)
    assert np.allclose(p.odom_zeta, (p.odom_omega @ drive.W.T), atol=1e-12)
    _, twist = p.odom_covariance(0)
    assert np.allclose(twist, 0.25 * drive.W @ drive.W.T)


def test_a_still_robot_does_not_drift():
    """Noise is a velocity error of a moving robot: standing still, odometry stays put."""
    p = make(odom_noise=NOISE)
    run(p, 1.0)
    assert p.odom_eta.tolist() == p.eta.tolist() == [[0.0, 0.0, 0.0]]
    assert p.odom_zeta.tolist() == [[0.0, 0.0, 0.0]]


def test_reset_and_set_pose_put_odometry_on_the_truth():
    """~/reset and initialpose clear the drift and the covariance."""
    p = make(2, odom_noise=NOISE)
    for i in range(2):
        p.command(i, (0.5, 0.0, 0.3), 0)
    run(p, 1.0)
    p.set_pose(0, (1.0, 2.0, 0.5), S)
    assert p.odom_eta[0].tolist() == p.eta[0].tolist() == [1.0, 2.0, 0.5]
    assert not p.odom_covariance(0)[0].any() and p.odom_covariance(1)[0].any()
    p.reset(S)
    assert not (p.odom_eta - p.eta).any() and not p.odom_covariance(1)[0].any()


# Noise is a property of time, not of how time is cut ----------------------------------------

CUT_DT = 20_000_000  # ns: the noise cells are 0.02 s long
CUT_NOISE = (0.05, 0.05, 0.02)
CUT_ZETA = (0.4, 0.1, 0.3)


def _cut_run(pattern, seconds=5, n=1, noise=CUT_NOISE, zeta=CUT_ZETA, eta0=(0.0, 0.0, 0.0)):
    """
    Drive n robots by one constant command, time cut as ``pattern`` says; return each second.

    Each second: (odometry poses (n, 3), pose covariances (n, 3, 3)).

    Patterns: 'once' (one command, ticks of dt), 'hz10' / 'hz25' / 'hz50' (the command again
    at that rate, arriving between ticks), 'stamped' (50 Hz, each applying from a stamp 5 ms
    before it arrives) and 'catchup' (ticks a nanosecond late, 2.5 dt late, or early).
    """
    p = Plant(PlantConfig(dt=CUT_DT * 1e-9, cmd_timeout=0.0, integration_method='exact',
                          odom_noise=noise, noise_seed=7), np.tile(eta0, (n, 1)))
    p.advance(0)
    for i in range(n):
        p.command(i, zeta, 0)
    period = {'hz10': 100_000_000, 'hz25': 40_000_000, 'hz50': CUT_DT, 'stamped': CUT_DT}
    times = []
    if pattern in period:
        arrivals = range(3_700_000, seconds * S, period[pattern])
        times = [(t, 'command') for t in arrivals]
    ticks = range(CUT_DT, seconds * S + 1, CUT_DT)
    if pattern == 'catchup':  # late by 1 ns, by 2.5 dt (a missed tick), or early: never on grid
        ticks = [t + (1, 2 * CUT_DT + CUT_DT // 2, -CUT_DT // 3)[k % 3] if t % S else t
                 for k, t in enumerate(ticks)]
    times = sorted(times + [(t, 'tick') for t in ticks])
    out = []
    for t, what in times:
        if what == 'tick':
            p.advance(t)
            if t % S == 0:
                out.append((p.odom_eta.copy(), np.array([p.odom_covariance(i)[0]
                                                         for i in range(n)])))
        else:
            for i in range(n):
                p.command(i, zeta, t, t - 5_000_000 if pattern == 'stamped' else None)
    return out


CUT_PATTERNS = ('once', 'hz10', 'hz25', 'hz50', 'stamped', 'catchup')


def test_covariance_growth_does_not_depend_on_how_time_is_cut():
    """Yaw variance grows by s_r^2 dt a second (to 1e-9) for every command rate and catch-up."""
    expected = CUT_NOISE[2] ** 2 * CUT_DT * 1e-9
    first = None
    for pattern in CUT_PATTERNS:
        seconds = _cut_run(pattern, seconds=3)
        yaw = np.array([cov[0, 2, 2] for _, cov in seconds])
        growth = np.diff(yaw)
        assert np.allclose(growth, expected, rtol=1e-9, atol=0.0), (pattern, growth / expected)
        assert abs(yaw[0] / expected - 1.0) < 1e-9, pattern
        if first is None:
            first = seconds
        for (eta, cov), (eta0, cov0) in zip(seconds, first):  # the same drift and P each second
            assert np.allclose(eta, eta0, rtol=0.0, atol=1e-9), pattern
            assert np.allclose(cov, cov0, rtol=1e-9, atol=1e-18), pattern


def test_position_covariance_growth_of_a_straight_run_is_exact():
    """No heading noise, heading held: var(x) grows by (c^2 s_u^2 + s^2 s_v^2) dt a second."""
    psi, noise = 0.3, (0.05, 0.03, 0.0)
    c, s = math.cos(psi), math.sin(psi)
    rate = np.array([c * c * noise[0] ** 2 + s * s * noise[1] ** 2,
                     s * s * noise[0] ** 2 + c * c * noise[1] ** 2]) * CUT_DT * 1e-9
    for pattern in ('once', 'hz25', 'catchup'):
        seconds = _cut_run(pattern, noise=noise, zeta=(0.4, 0.0, 0.0), eta0=(0.0, 0.0, psi))
        for k, (_, cov) in enumerate(seconds, start=1):
            assert np.allclose([cov[0, 0, 0], cov[0, 1, 1]], k * rate, rtol=1e-9, atol=0.0)


def test_wheel_noise_growth_does_not_depend_on_how_time_is_cut():
    """wheel_noise is held per cell too: yaw variance grows by s_w^2 (W W^T)_rr dt a second."""
    drive = differential(0.05, 0.3)
    rate = 0.5 ** 2 * (drive.W @ drive.W.T)[2, 2] * CUT_DT * 1e-9
    for pattern in ('once', 'hz25', 'catchup'):
        p = Plant(PlantConfig(dt=CUT_DT * 1e-9, cmd_timeout=0.0, integration_method='exact',
                              drive=drive, wheel_noise=0.5), np.zeros((1, 3)))
        p.advance(0)
        p.command_wheels(0, (6.0, 8.0), 0)
        ticks = [k * CUT_DT + (7 if pattern == 'catchup' and k % 50 else 0)
                 for k in range(1, 101)]
        arrivals = range(1_100_000, 2 * S, 40_000_000) if pattern == 'hz25' else ()
        for t, what in sorted([(t, 'tick') for t in ticks] + [(t, 'cmd') for t in arrivals]):
            if what == 'tick':
                p.advance(t)
            else:
                p.command_wheels(0, (6.0, 8.0), t)
        assert p.odom_covariance(0)[0][2, 2] == pytest.approx(2.0 * rate, rel=1e-9), pattern


def test_drift_of_a_cut_run_is_within_its_computed_bound():
    """2200 robots under catch-up ticks: var(yaw drift) = s_r^2 dt t within 10 % (99.9 %)."""
    seconds = _cut_run('catchup', seconds=3, n=RUNS)
    for k, (eta, cov) in enumerate(seconds, start=1):
        drift = np.angle(np.exp(1j * eta[:, 2] - 1j * (CUT_ZETA[2] * k)))
        expected = CUT_NOISE[2] ** 2 * CUT_DT * 1e-9 * k
        assert abs(drift.var(ddof=1) / expected - 1.0) < Z * math.sqrt(2 / (RUNS - 1)), k
        assert np.allclose(cov[:, 2, 2], expected, rtol=1e-9, atol=0.0)


# The closed loop -----------------------------------------------------------------------------

def test_figure8_with_limits_and_noise_still_tracks(tmp_path):
    """0.5 m/s^2 and noise: the odometry tracks to under 5 cm; the truth drifts, a lap ends."""
    run_, tracker = drift_run()
    steady = run_.t - run_.t[0] > 2.0  # after the start from rest to the reference's speed
    odom_error = np.hypot(*(run_.odom[steady, :2] - run_.reference[steady, :2]).T)
    assert np.sqrt(np.mean(odom_error ** 2)) < 0.015
    assert run_.rms('odom') < 0.05
    assert run_.rms('truth') > run_.rms('odom')  # the drift the controller cannot see
    assert tracker.summaries[-1]['goal'] == 'reached'
    assert drift_figure(str(tmp_path)) == (run_.rms('odom'), run_.rms('truth'))
    assert (tmp_path / 'drift.png').stat().st_size > 10_000
