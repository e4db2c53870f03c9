"""The plant's time rules with plain integer nanoseconds: no DDS, no sleeps, no clock."""

import math

from closed_form import constant_twist_pose
from helpers import kinds
from mobile_robot_kinematics.core import plant
from mobile_robot_kinematics.core.events import PlantEvent
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.wheels import differential, mecanum
import numpy as np
import pytest


S = 1_000_000_000  # one second in ns
LECTURE_POSE = (0.0, 0.0, math.pi / 4)


def make(n=1, **config):
    """Return a plant of n robots at the origin with the given rules."""
    return Plant(PlantConfig(**config), np.zeros((n, 3)) if n > 1 else (0.0, 0.0, 0.0))


def test_lecture_run():
    """The lecture's run as 100 ticks of 0.1 s: x = 0.35355339, y = 1.06066017."""
    p = Plant(PlantConfig(dt=0.1, cmd_timeout=0.0), LECTURE_POSE)
    p.advance(5 * S)
    p.command(0, (0.1, 0.05, 0.0), 5 * S)
    for k in range(1, 101):
        assert p.advance(5 * S + k * S // 10) == []
    assert p.pose() == pytest.approx((0.35355339, 1.06066017, math.pi / 4), abs=1e-8)
    assert p.time_ns == 15 * S


def test_command_applies_from_its_arrival():
    """A command arriving between ticks splits the interval at its arrival time."""
    p = make(cmd_timeout=0.0, dt=0.1)
    p.advance(0)
    p.command(0, (1.0, 0.0, 0.0), 0)
    p.advance(S)
    p.command(0, (0.0, 2.0, 0.0), S + 3 * S // 10)
    p.advance(2 * S)
    assert p.pose() == pytest.approx((1.3, 1.4, 0.0), abs=1e-12)


@pytest.mark.parametrize('stamp, x', [
    (S + S // 2, 1.5 + 0.5 * 3.0),     # between the last update (1 s) and now (2 s): from 1.5 s
    (S // 2, 1.0 + 1.0 * 3.0),         # before the last update: from the last update
    (5 * S, 2.0),                      # in the future: from now
])
def test_stamped_command(stamp, x):
    """A stamped command applies from its stamp, clamped to [last update, now]."""
    p = make(cmd_timeout=0.0, dt=0.01)
    p.command(0, (1.0, 0.0, 0.0), 0)
    p.advance(S)
    p.command(0, (3.0, 0.0, 0.0), 2 * S, stamp_ns=stamp)
    p.advance(2 * S)
    assert p.pose()[0] == pytest.approx(x, abs=1e-12)


def test_late_tick_caught_up_in_equal_steps_of_at_most_dt():
    """A 0.35 s gap at dt 0.1 is 4 Euler steps of 0.0875 s."""
    p = make(cmd_timeout=0.0, dt=0.1)
    p.command(0, (1.0, 0.0, 1.0), 3 * S)
    p.advance(3 * S + 35 * S // 100)
    eta = (0.0, 0.0, 0.0)
    for _ in range(4):
        eta = (eta[0] + 0.0875 * math.cos(eta[2]), eta[1] + 0.0875 * math.sin(eta[2]),
               eta[2] + 0.0875)
    assert p.pose() == pytest.approx(eta, abs=1e-15)


def test_timeout_stops_exactly_at_the_deadline():
    """One command, then silence: it moves for exactly cmd_timeout, one timeout event."""
    p = make(cmd_timeout=0.3, dt=0.05)
    p.advance(50 * S)
    p.command(0, (1.0, 0.0, 0.0), 50 * S)
    events = []
    for k in range(1, 21):
        events += p.advance(50 * S + k * S // 20)
    assert kinds(events) == [PlantEvent.TIMEOUT]
    assert p.twist() == (0.0, 0.0, 0.0)
    assert p.pose()[0] == pytest.approx(0.3, abs=1e-12)
    p.command(0, (0.5, 0.0, 0.0), 51 * S)
    p.advance(51 * S + S // 10)
    assert p.pose()[0] == pytest.approx(0.35, abs=1e-12)


def test_command_before_the_clock_times_out_from_the_first_time():
    """A command with no clock yet applies at once and times out cmd_timeout after time starts."""
    p = make(cmd_timeout=0.5, dt=0.1)
    p.command(0, (1.0, 0.0, 0.0), None)
    p.advance(7 * S)
    events = []
    for k in range(1, 11):
        events += p.advance(7 * S + k * S // 10)
    assert kinds(events) == [PlantEvent.TIMEOUT]
    assert p.pose()[0] == pytest.approx(0.5, abs=1e-12)


def test_zero_timeout_holds_the_command():
    """cmd_timeout 0 disables the timeout."""
    p = make(cmd_timeout=0.0)
    p.command(0, (0.0, 0.0, 0.5), S)
    events = []
    for k in range(1, 11):
        events += p.advance(S + k * S // 2)
    assert events == [] and p.twist() == (0.0, 0.0, 0.5)
    assert p.pose()[2] == pytest.approx(2.5, abs=1e-12)


def test_clock_jump_back_resets_the_time_base_without_moving():
    """A backwards jump: one event, the pose kept, motion resumes from the new time."""
    p = make(cmd_timeout=0.0, max_catchup=1.0)
    p.command(0, (1.0, 0.0, 0.0), 20 * S)
    p.advance(20 * S + S // 2)
    events = p.advance(5 * S)
    assert kinds(events) == [PlantEvent.CLOCK_BACK]
    assert events[0].value == pytest.approx(15.5)
    assert p.pose()[0] == pytest.approx(0.5, abs=1e-12)
    p.advance(5 * S + S // 5)
    assert p.pose()[0] == pytest.approx(0.7, abs=1e-12)


def test_gap_beyond_max_catchup_is_skipped():
    """A 9.8 s leap with max_catchup 1 s: skipped; the next tick moves again."""
    p = make(cmd_timeout=0.0, max_catchup=1.0)
    p.command(0, (1.0, 0.0, 0.0), 5 * S)
    p.advance(5 * S + S // 5)
    events = p.advance(15 * S)
    assert kinds(events) == [PlantEvent.GAP_SKIPPED]
    assert p.pose()[0] == pytest.approx(0.2, abs=1e-12)
    p.advance(15 * S + S // 10)
    assert p.pose()[0] == pytest.approx(0.3, abs=1e-12)


def test_overflowing_step_refused_pose_kept():
    """A finite but huge command that would overflow the pose: refused, stopped, pose kept."""
    p = make(cmd_timeout=0.0, max_catchup=10.0)
    p.command(0, (1.7e308, 0.0, 0.0), 0)
    events = p.advance(2 * S)
    assert kinds(events) == [PlantEvent.REFUSED_OVERFLOW]
    assert p.pose() == (0.0, 0.0, 0.0) and p.twist() == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('bad', [(math.nan, 0.0, 0.0), (0.1, math.inf, 0.0),
                                 (0.0, 0.0, -math.inf)])
def test_non_finite_command_refused_as_a_stop(bad):
    """A NaN or inf command is refused and stops the robot; the pose never sees it."""
    p = make(cmd_timeout=0.0)
    p.command(0, (0.3, 0.0, 0.0), 0)
    p.advance(S)
    assert kinds(p.command(0, bad, S)) == [PlantEvent.REFUSED_COMMAND]
    p.advance(2 * S)
    assert p.pose() == pytest.approx((0.3, 0.0, 0.0), abs=1e-12)
    assert p.twist() == (0.0, 0.0, 0.0)


def test_limits_and_the_lateral_velocity():
    """A body with holonomic false drops v; speed limits scale (u, v) as a vector, clip r."""
    p = make(holonomic=False)
    assert kinds(p.command(0, (0.3, 0.2, 0.1), 0)) == [PlantEvent.LATERAL_DROPPED]
    assert p.twist() == (0.3, 0.0, 0.1)
    p.configure(PlantConfig(max_linear_speed=0.5, max_angular_speed=0.2))
    p.command(0, (0.6, 0.8, -1.0), 0)
    assert p.twist() == pytest.approx((0.3, 0.4, -0.2))


def test_wheeled_drive_projects_saturates_and_turns_the_wheels():
    """A differential drive: v projected away, wheel limit keeps the direction, angles grow."""
    drive = differential(0.05, 0.3)
    p = Plant(PlantConfig(cmd_timeout=0.0, drive=drive, max_wheel_speed=10.0, max_catchup=5.0))
    events = p.command(0, (0.8, 0.3, 0.0), 0)
    assert kinds(events) == [PlantEvent.PROJECTED]
    assert p.twist() == pytest.approx((0.8 * 10.0 / 16.0, 0.0, 0.0))
    assert p.omega.tolist() == [[10.0, 10.0]]
    p.advance(2 * S)
    assert p.wheel_angles[0].tolist() == pytest.approx([20.0, 20.0])
    assert p.pose()[0] == pytest.approx(1.0)
    assert kinds(p.command_wheels(0, (1.0,), 2 * S)) == [PlantEvent.REFUSED_WHEELS]
    assert p.twist() == (0.0, 0.0, 0.0)
    p.command_wheels(0, (-2.0, 2.0), 2 * S)
    assert p.twist() == pytest.approx((0.0, 0.0, 2 * 0.05 * 2.0 / 0.3))


def test_set_pose_and_reset():
    """set_pose integrates up to its time, then moves the robot; reset restores everything."""
    p = Plant(PlantConfig(cmd_timeout=0.0, drive=mecanum(0.05, 0.15, 0.15)), (1.0, 2.0, 0.5))
    p.command(0, (0.2, 0.0, 0.0), 0)
    p.advance(S)
    p.set_pose(0, (5.0, 5.0, 3 * math.pi), S)
    assert p.pose() == pytest.approx((5.0, 5.0, math.pi))
    assert kinds(p.set_pose(0, (math.nan, 0.0, 0.0), S)) == [PlantEvent.REFUSED_POSE]
    p.reset(2 * S)
    assert p.pose() == (1.0, 2.0, 0.5) and p.twist() == (0.0, 0.0, 0.0)
    assert not p.wheel_angles.any() and p.time_ns == 2 * S


@pytest.mark.parametrize('method, tolerance', [('euler', 0.05), ('rk4', 1e-6),
                                               ('exact', 1e-12)])
def test_methods_on_a_curve(method, tolerance):
    """Each integrator against the closed form of a constant curved twist over 10 s."""
    eta0, zeta = (0.5, -0.5, 0.3), (0.4, 0.1, 0.6)
    p = Plant(PlantConfig(cmd_timeout=0.0, integration_method=method), eta0)
    p.command(0, zeta, 0)
    for k in range(1, 101):
        p.advance(k * S // 10)
    exact = constant_twist_pose(eta0, zeta, [10.0])[0]
    error = math.hypot(p.pose()[0] - exact[0], p.pose()[1] - exact[1])
    assert error < tolerance
    assert p.pose()[2] == pytest.approx(math.remainder(exact[2], 2 * math.pi), abs=1e-12)


@pytest.mark.parametrize('count', [5, plant.VECTOR_MIN + 4])
@pytest.mark.parametrize('method', ['euler', 'rk4', 'exact'])
def test_many_robots_equal_one_robot_each(method, count):
    """
    N robots in one plant equal N one-robot plants to 1e-12 (plain math and numpy paths).

    Each has its own commands and arrival times; robot 4 is never commanded and never moves.
    """
    rng = np.random.default_rng(3)
    eta0 = rng.uniform(-1.0, 1.0, (count, 3))
    config = PlantConfig(dt=0.1, cmd_timeout=0.35, integration_method=method)
    fleet = Plant(config, eta0)
    singles = [Plant(config, row) for row in eta0]
    for tick in range(60):
        t = tick * S // 10
        arrivals = sorted((t + int(rng.integers(0, S // 10)), i) for i in range(count)
                          if i != 4 and rng.random() < 0.3)  # robot 4 is never commanded
        for arrival, i in arrivals:
            zeta = rng.uniform(-1.0, 1.0, 3)
            fleet.command(i, zeta, arrival)
            singles[i].command(0, zeta, arrival)
        t_next = (tick + 1) * S // 10
        fleet.advance(t_next)
        for single in singles:
            single.advance(t_next)
    for i, single in enumerate(singles):
        np.testing.assert_allclose(fleet.eta[i], single.eta[0], atol=1e-12)
    np.testing.assert_array_equal(fleet.eta[4], eta0[4])


def test_one_robot_bad_command_leaves_the_others_alone():
    """A NaN to robot 1 stops robot 1 only."""
    p = make(3, cmd_timeout=0.0)
    for i in range(3):
        p.command(i, (1.0, 0.0, 0.0), 0)
    assert kinds(p.command(1, (math.nan, 0.0, 0.0), 0)) == [PlantEvent.REFUSED_COMMAND]
    p.advance(S)
    assert p.eta[:, 0].tolist() == pytest.approx([1.0, 0.0, 1.0])


def test_bad_start_poses_refused():
    """eta0 must be finite rows of three."""
    with pytest.raises(ValueError, match='eta0'):
        Plant(PlantConfig(), (0.0, math.nan, 0.0))


def test_rows_added_and_removed():
    """add() starts a robot at its pose, stopped, at the plant's time; remove() closes the gap."""
    p = Plant(PlantConfig(dt=0.1, cmd_timeout=0.0), [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    p.advance(0)
    p.command(0, (1.0, 0.0, 0.0), 0)
    p.command(1, (0.0, 0.0, 1.0), 0)
    p.advance(10 ** 9)
    i = p.add((5.0, 5.0, 4.0))  # psi wrapped into (-pi, pi]
    assert i == 2 and p.count == 3
    assert p.pose(2) == (5.0, 5.0, 4.0 - 2 * math.pi) and p.twist(2) == (0.0, 0.0, 0.0)
    p.command(2, (0.0, 1.0, 0.0), 10 ** 9)
    p.advance(2 * 10 ** 9)
    assert p.pose(2) == pytest.approx((5.0 + math.sin(4.0 - 2 * math.pi) * -1.0,
                                       5.0 + math.cos(4.0 - 2 * math.pi), 4.0 - 2 * math.pi))
    assert p.pose(0) == pytest.approx((2.0, 0.0, 0.0))
    p.remove(0)
    psi = 4.0 - 2 * math.pi
    assert p.count == 2
    assert p.pose(1) == pytest.approx((5.0 - math.sin(psi), 5.0 + math.cos(psi), psi))
    p.advance(3 * 10 ** 9)
    assert p.pose(0)[2] == pytest.approx(math.remainder(3.0, 2 * math.pi))  # robot 1, now row 0
    p.reset(3 * 10 ** 9)
    assert p.pose(0) == (1.0, 0.0, 0.0) and p.pose(1) == (5.0, 5.0, 4.0 - 2 * math.pi)
    with pytest.raises(ValueError, match='finite'):
        p.add((math.nan, 0.0, 0.0))
    assert p.count == 2


def test_rows_added_and_removed_with_realism_and_wheels():
    """The realism's rows and the wheel arrays follow add() and remove()."""
    cfg = PlantConfig(dt=0.1, drive=differential(0.05, 0.3), odom_noise=(0.1, 0.0, 0.1),
                      max_linear_accel=1.0)
    p = Plant(cfg, [(0.0, 0.0, 0.0)] * 17)  # above VECTOR_MIN
    p.advance(0)
    for i in range(17):
        p.command(i, (0.5, 0.0, 0.0), 0)
    p.advance(10 ** 9)
    i = p.add((0.0, 3.0, 0.0))
    assert p.odom_eta[i].tolist() == [0.0, 3.0, 0.0] and not p.odom_covariance(i)[0].any()
    assert p.omega.shape == (18, 2) and p.wheel_angles.shape == (18, 2)
    p.remove(3)
    assert p.count == 17 and p.odom_eta.shape == (17, 3) and p.omega.shape == (17, 2)
    p.command(16, (0.5, 0.0, 0.0), 10 ** 9)
    p.advance(2 * 10 ** 9)
    assert p.pose(16)[0] > 0.0 and p.odom_covariance(16)[0].any()
    assert np.all(np.isfinite(p.odom_eta))
