"""The tracker with N rows: against N one-robot trackers, per-robot states, integer times."""

import math

from helpers import kinds
from mobile_robot_kinematics.core import tracker
from mobile_robot_kinematics.core.events import TrackerEvent
from mobile_robot_kinematics.core.offline import closed_loop
from mobile_robot_kinematics.core.parameters import simulator_defaults as fleet_config
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
import numpy as np
import pytest


S = 1_000_000_000
MS = 1_000_000
FIGURE8 = AnalyticTrajectory('figure8', 1.0, 20.0)


def grid(n, spacing=1.0):
    """Return n start poses on the grid of FleetConfig.start_poses (robot_0 at the origin)."""
    columns = math.ceil(math.sqrt(n))
    return np.array([[(k % columns) * spacing, (k // columns) * spacing, 0.0]
                     for k in range(n)])


@pytest.mark.parametrize('n', [7, tracker.VECTOR_MIN + 4])
@pytest.mark.parametrize('lookahead_law', [False, True])
def test_rows_equal_one_tracker_per_robot(lookahead_law, n):
    """
    Same odometry, same times: each row's command is its own Tracker's, to 1e-12.

    Below VECTOR_MIN rows the law runs in plain math per robot, from it in numpy: both paths.
    """
    config = TrackerConfig(dt=0.05, start_delay=0.0, lookahead_law=lookahead_law,
                           max_linear_speed=0.8, max_linear_accel=2.0, max_angular_accel=3.0)
    poses = grid(n, 2.0)
    fleet = Tracker(config, FIGURE8, poses)
    singles = []
    for pose in poses:  # the single tracker tracks the trajectory shifted by hand
        shifted = AnalyticTrajectory('figure8', 1.0, 20.0, center=(pose[0], pose[1]))
        singles.append(Tracker(config, shifted))
    rng = np.random.default_rng(3)
    for k in range(60):
        t = S + k * 50 * MS
        etas = poses + rng.normal(scale=0.05, size=(n, 3))
        zetas = rng.normal(scale=0.2, size=(n, 3))
        for i in range(n):
            fleet.odometry(tuple(etas[i]), tuple(zetas[i]), t - 5 * MS, t, i)
            singles[i].odometry(tuple(etas[i]), tuple(zetas[i]), t - 5 * MS, t)
        out = fleet.tick(t, 1)
        expected = [single.tick(t, 1).command for single in singles]
        if out.command is not None:
            expected = np.concatenate(expected)
        assert fleet.state is singles[0].state
        if out.command is not None:
            assert np.allclose(out.command, expected, atol=1e-12, rtol=0), k
    assert fleet.state is State.TRACKING


def test_waits_for_every_robot_and_every_listener():
    """Odometry from all robots, then a subscriber on every command topic, then settling."""
    fleet = Tracker(TrackerConfig(start_delay=0.2), FIGURE8, grid(3))
    fleet.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), S, S, 0)
    assert fleet.tick(S, 1).command is None
    assert fleet.state is State.WAITING_FOR_ODOMETRY
    for i in (1, 2):
        fleet.odometry(tuple(grid(3)[i]), (0.0, 0.0, 0.0), S, S, i)
    out = fleet.tick(S, [1, 0, 1])  # the listener rule holds per robot
    assert fleet.state is State.WAITING_FOR_LISTENER
    assert kinds(out.events) == [TrackerEvent.WAITING]
    out = fleet.tick(S, 1)
    assert fleet.state is State.SETTLING and not out.command.any()
    out = fleet.tick(S + 200 * MS, 1)
    assert fleet.state is State.TRACKING and kinds(out.events) == [TrackerEvent.STARTED]


def test_one_robot_in_outage_gets_zeros_the_others_go_on():
    """Robot 1's odometry stops: zero for it (one warning event), commands for the rest."""
    fleet = Tracker(TrackerConfig(dt=0.1, start_delay=0.0, odom_timeout=0.5), FIGURE8, grid(3))
    for k in range(20):
        t = S + k * 100 * MS
        for i in range(3):
            if i != 1 or k < 5:
                fleet.odometry(tuple(grid(3)[i]), (0.0, 0.0, 0.0), t, t, i)
        out = fleet.tick(t, 1)
        if k == 10:  # 0.6 s after its last sample at k = 4: the same payload as for one robot
            assert kinds(out.events) == [TrackerEvent.OUTAGE]
            assert out.events[0].robot == 1 and out.events[0].value == 0.5
    assert not out.command[1].any() and out.command[0].any() and out.command[2].any()
    fleet.odometry(tuple(grid(3)[1]), (0.0, 0.0, 0.0), t + 100 * MS, t + 100 * MS, 1)
    out = fleet.tick(t + 100 * MS, 1)
    assert kinds(out.events) == [TrackerEvent.RESUMED] and out.events[0].robot == 1
    assert out.command[1].any()


def test_a_restarted_simulator_restarts_the_run():
    """Odometry far older than the last (a new time base): the run waits for every robot."""
    config = TrackerConfig(dt=0.1, start_delay=0.0, odom_timeout=0.5)
    fleet = Tracker(config, FIGURE8, grid(2))
    for i in range(2):
        fleet.odometry(tuple(grid(2)[i]), (0.0, 0.0, 0.0), 100 * S, 100 * S, i)
    fleet.tick(100 * S, 1)
    assert fleet.state is State.TRACKING
    assert fleet.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 100 * S - 400 * MS, 0) == ()
    events = fleet.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1 * S, 1 * S)
    assert kinds(events) == [TrackerEvent.CLOCK_BACK] and events[0].robot == 0
    assert fleet.state is State.WAITING_FOR_ODOMETRY and fleet.start_time is None
    fleet.odometry(tuple(grid(2)[1]), (0.0, 0.0, 0.0), 1 * S, 1 * S, 1)
    fleet.tick(1 * S, 1)
    assert fleet.state is State.TRACKING and fleet.start_time == 1 * S


def test_refused_odometry_names_its_robot():
    """A NaN pose from robot 2 is refused and counted against robot 2 only."""
    fleet = Tracker(TrackerConfig(), FIGURE8, grid(3))
    events = fleet.odometry((math.nan, 0.0, 0.0), (0.0, 0.0, 0.0), S, S, 2)
    assert kinds(events) == [TrackerEvent.REFUSED_ODOMETRY] and events[0].robot == 2
    assert fleet.stamp[2] == -1


def test_a_fleet_tracks_its_figure8s_offline():
    """100 robots on a grid, the plant and the fleet tracker: every robot RMS < 1 cm."""
    n, dt = 100, 0.05
    poses = grid(n, 3.0)
    plant = Plant(PlantConfig(dt=dt, cmd_timeout=0.0, integration_method='exact'), poses)
    fleet = Tracker(TrackerConfig(dt=dt, start_delay=0.0), FIGURE8, poses)
    t = 100 * S
    while fleet.state is not State.FINISHED:
        plant.advance(t)
        for i in range(n):
            fleet.odometry(tuple(plant.eta[i]), tuple(plant.zeta[i]), t, t, i)
        out = fleet.tick(t, 1)
        if out.command is not None:
            for i, zeta in enumerate(out.command.tolist()):
                plant.command(i, zeta, t)
        t += int(dt * S)
    summary = fleet.summaries[-1]
    assert summary['robots'] == n and summary['reached'] == n
    assert max(r['rms'] for r in summary['per_robot']) < 0.01 and summary['rms'] < 0.01
    assert summary['samples'] == n * 400


def test_one_row_at_its_start_pose_is_the_unshifted_run():
    """One robot given its start pose (the trajectory's own) runs as without start poses."""
    eta0, _ = FIGURE8.sample(0.0)
    single_plant = Plant(PlantConfig(dt=0.05, cmd_timeout=0.0), tuple(eta0))
    run = closed_loop(single_plant, Tracker(TrackerConfig(dt=0.05, start_delay=0.0), FIGURE8),
                      50 * MS, 100 * S, 25.0)
    plant = Plant(PlantConfig(dt=0.05, cmd_timeout=0.0), tuple(eta0))
    fleet = Tracker(TrackerConfig(dt=0.05, start_delay=0.0), FIGURE8, [eta0])
    for t in range(100 * S, int(run.t[-1] * S) + 1, 50 * MS):
        plant.advance(t)
        fleet.odometry(tuple(plant.eta[0]), tuple(plant.zeta[0]), t, t)
        out = fleet.tick(t, 1)
        plant.command(0, out.command[0].tolist(), t)
    assert np.allclose(plant.eta[0], run.truth[-1], atol=1e-12)


def test_grid_and_names_of_the_fleet_config():
    """ceil(sqrt(N)) per row by global index; names from prefix and offset."""
    five = fleet_config(robot_count=5, robot_prefix='r', formation_spacing=2.0)
    assert five.entity_names() == ['r0', 'r1', 'r2', 'r3', 'r4']
    assert five.start_poses().tolist() == [[0, 0, 0], [2, 0, 0], [4, 0, 0], [0, 2, 0],
                                           [2, 2, 0]]
    second_half = fleet_config(robot_count=3, robot_offset=3, formation_columns=3)
    assert second_half.entity_names() == ['robot_3', 'robot_4', 'robot_5']
    assert second_half.start_poses()[:, :2].tolist() == [[0, 1], [1, 1], [2, 1]]
    single = fleet_config()
    assert single.entity_names() == [''] and not single.fleet
    assert single.start_poses((1.0, 2.0, 3.0)).tolist() == [[1.0, 2.0, 3.0]]
    assert fleet_config(robot_offset=7).entity_names() == ['robot_7']
    given = fleet_config(robot_count=2, initial_poses=(1.0, 2.0, 0.5, 3.0, 4.0, -0.5))
    assert given.start_poses().tolist() == [[1.0, 2.0, 0.5], [3.0, 4.0, -0.5]]
    assert fleet_config(robot_count=2, initial_poses=(1.0,) * 5).check().startswith(
        "parameter 'initial_poses': must have 3 x robot_count = 6 values (got 5)")


def test_a_robot_without_odometry_holds_neither_the_start_nor_the_end():
    """Robot 2 never reports: after odom_timeout it is lost (one event), the others run."""
    config = TrackerConfig(dt=0.1, start_delay=0.0, odom_timeout=0.3)
    line = AnalyticTrajectory('line', 0.5, 1.0)
    fleet = Tracker(config, line, grid(3))
    t, events = S, []
    while fleet.state is not State.FINISHED and t < 5 * S:
        for i in (0, 1):
            eta, _ = fleet.reference_one(i, 0.0 if fleet.start_time is None else
                                         min((t - fleet.start_time) * 1e-9, 1.0))
            fleet.odometry(eta, (0.0, 0.0, 0.0), t, t, i)
        out = fleet.tick(t, 1)
        events += out.events
        t += 100 * MS
    lost = [e for e in events if e.kind is TrackerEvent.LOST]
    assert [(e.robot, e.value) for e in lost] == [(2, 0.3)]
    assert fleet.start_time == S + 300 * MS  # odom_timeout after the others were ready
    summary = fleet.summaries[-1]
    assert fleet.state is State.FINISHED and summary['lost'] == [2]
    assert summary['reached'] == 2 and summary['per_robot'][2]['samples'] == 0
    assert summary['per_robot'][0]['goal'] == summary['per_robot'][1]['goal'] == 'reached'


def test_goal_hold_is_per_robot():
    """Past the end each robot holds its final pose until within tolerance: done one by one."""
    config = TrackerConfig(dt=0.1, start_delay=0.0, goal_timeout=2.0)
    line = AnalyticTrajectory('line', 1.0, 1.0)
    fleet = Tracker(config, line, grid(2, 5.0))
    lag = {0: 0.0, 1: 0.3}  # robot 1 trails its reference by 0.3 m at the end
    t = S
    while fleet.state is not State.FINISHED and t < 10 * S:
        for i in (0, 1):
            tau = 0.0 if fleet.start_time is None else (t - fleet.start_time) * 1e-9
            eta, _ = fleet.reference_one(i, min(tau, 1.0))
            back = lag[i] if tau < 1.5 else 0.0  # robot 1 arrives half a second late
            fleet.odometry((eta[0] - back, eta[1], eta[2]), (0.0, 0.0, 0.0), t, t, i)
        out = fleet.tick(t, 1)
        if fleet.done[0] and not fleet.done[1]:
            assert not out.command[0].any() and out.command[1, 0] > 0.0  # 1 still driving
        t += 100 * MS
    summary = fleet.summaries[-1]
    assert [r['goal'] for r in summary['per_robot']] == ['reached', 'reached']
    assert summary['goal'] == 'reached' and summary['duration'] == pytest.approx(1.0)


@pytest.mark.parametrize('n', [3, tracker.VECTOR_MIN + 4])
def test_every_sample_is_measured_at_its_stamp(n):
    """Two samples a tick from each robot: both measured, at their stamps, for few or many rows."""
    fleet = Tracker(TrackerConfig(dt=0.1, start_delay=0.0, loop=True), FIGURE8, grid(n, 2.0))
    for i in range(n):
        fleet.odometry(tuple(grid(n, 2.0)[i]), (0.0, 0.0, 0.0), S, S, i)
    fleet.tick(S, 1)
    assert fleet.start_time == S
    for k in range(1, 6):
        t = S + k * 100 * MS
        for stamp in (t - 50 * MS, t):
            for i in range(n):
                eta_d, _ = fleet.reference_one(i, (stamp - S) * 1e-9)
                fleet.odometry((eta_d[0] + 0.01, eta_d[1], eta_d[2]), (0.0, 0.0, 0.0), stamp, t, i)
        robots, stamps, errors = fleet.tick(t, 1).errors
        assert sorted(zip(robots, stamps)) == [(i, s) for i in range(n) for s in (t - 50 * MS, t)]
        assert np.allclose(np.hypot(*np.array(errors)[:, :2].T), 0.01, rtol=0, atol=1e-12)
    summary = fleet.summary()
    assert summary['samples'] == 10 * n and summary['rms'] == pytest.approx(0.01, abs=1e-12)
    assert [robot['samples'] for robot in summary['per_robot']] == [10] * n
