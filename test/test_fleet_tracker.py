"""The fleet tracker against N single-robot trackers, and its states, with integer times."""

import math

from mobile_robot_kinematics.core import tracker
from mobile_robot_kinematics.core.fleet_tracker import FleetTracker
from mobile_robot_kinematics.core.offline import closed_loop
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.node_parameters import SIMULATOR_SPECS, SimulatorConfig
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


def kinds(events):
    """Return the kinds of a list of events."""
    return [event.kind for event in events]


@pytest.mark.parametrize('lookahead_law', [False, True])
def test_fleet_law_equals_one_tracker_per_robot(lookahead_law):
    """Same odometry, same times: every robot's command is its own Tracker's, to 1e-12."""
    n = 7
    config = TrackerConfig(dt=0.05, start_delay=0.0, lookahead_law=lookahead_law,
                           max_linear_speed=0.8, max_linear_accel=2.0, max_angular_accel=3.0)
    poses = grid(n, 2.0)
    fleet = FleetTracker(config, FIGURE8, poses)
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
            fleet.odometry(i, tuple(etas[i]), tuple(zetas[i]), t - 5 * MS, t)
            singles[i].odometry(tuple(etas[i]), tuple(zetas[i]), t - 5 * MS, t)
        out = fleet.tick(t, lambda: True)
        expected = [single.tick(t, 1).command for single in singles]
        assert fleet.state is singles[0].state
        if out.command is not None:
            assert np.allclose(out.command, expected, atol=1e-12, rtol=0), k
    assert fleet.state is State.TRACKING


def test_waits_for_every_robot_and_every_listener():
    """Odometry from all robots, then a subscriber on every command topic, then settling."""
    fleet = FleetTracker(TrackerConfig(start_delay=0.2), FIGURE8, grid(3))
    fleet.odometry(0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), S, S)
    assert fleet.tick(S, lambda: True).command is None
    assert fleet.state is State.WAITING_FOR_ODOMETRY
    for i in (1, 2):
        fleet.odometry(i, tuple(grid(3)[i]), (0.0, 0.0, 0.0), S, S)
    out = fleet.tick(S, lambda: False)
    assert fleet.state is State.WAITING_FOR_LISTENER and kinds(out.events) == [tracker.WAITING]
    out = fleet.tick(S, lambda: True)
    assert fleet.state is State.SETTLING and not out.command.any()
    out = fleet.tick(S + 200 * MS, lambda: True)
    assert fleet.state is State.TRACKING and kinds(out.events) == [tracker.STARTED]


def test_one_robot_in_outage_gets_zeros_the_others_go_on():
    """Robot 1's odometry stops: zero for it (one warning event), commands for the rest."""
    fleet = FleetTracker(TrackerConfig(dt=0.1, start_delay=0.0, odom_timeout=0.5), FIGURE8,
                         grid(3))
    for k in range(20):
        t = S + k * 100 * MS
        for i in range(3):
            if i != 1 or k < 5:
                fleet.odometry(i, tuple(grid(3)[i]), (0.0, 0.0, 0.0), t, t)
        out = fleet.tick(t, lambda: True)
        if k == 10:  # 0.6 s after its last sample at k = 4
            assert kinds(out.events) == [tracker.OUTAGE]
            assert out.events[0].value.tolist() == [1]
    assert not out.command[1].any() and out.command[0].any() and out.command[2].any()
    fleet.odometry(1, tuple(grid(3)[1]), (0.0, 0.0, 0.0), t + 100 * MS, t + 100 * MS)
    out = fleet.tick(t + 100 * MS, lambda: True)
    assert kinds(out.events) == [tracker.RESUMED] and out.command[1].any()


def test_a_restarted_simulator_restarts_the_run():
    """Odometry far older than the last (a new time base): the run waits for every robot."""
    config = TrackerConfig(dt=0.1, start_delay=0.0, odom_timeout=0.5)
    fleet = FleetTracker(config, FIGURE8, grid(2))
    for i in range(2):
        fleet.odometry(i, tuple(grid(2)[i]), (0.0, 0.0, 0.0), 100 * S, 100 * S)
    fleet.tick(100 * S, lambda: True)
    assert fleet.state is State.TRACKING
    assert fleet.odometry(0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 100 * S - 400 * MS, 0) == []
    events = fleet.odometry(0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1 * S, 1 * S)
    assert kinds(events) == [tracker.CLOCK_BACK] and events[0].robot == 0
    assert fleet.state is State.WAITING_FOR_ODOMETRY and fleet.start_time is None
    fleet.odometry(1, tuple(grid(2)[1]), (0.0, 0.0, 0.0), 1 * S, 1 * S)
    fleet.tick(1 * S, lambda: True)
    assert fleet.state is State.TRACKING and fleet.start_time == 1 * S


def test_refused_odometry_names_its_robot():
    """A NaN pose from robot 2 is refused and counted against robot 2 only."""
    fleet = FleetTracker(TrackerConfig(), FIGURE8, grid(3))
    events = fleet.odometry(2, (math.nan, 0.0, 0.0), (0.0, 0.0, 0.0), S, S)
    assert kinds(events) == [tracker.REFUSED_ODOMETRY] and events[0].robot == 2
    assert fleet.stamp[2] == -1


def test_a_fleet_tracks_its_figure8s_offline():
    """100 robots on a grid, the plant and the fleet tracker: every robot RMS < 1 cm."""
    n, dt = 100, 0.05
    poses = grid(n, 3.0)
    plant = Plant(PlantConfig(dt=dt, cmd_timeout=0.0, integration_method='exact'), poses)
    fleet = FleetTracker(TrackerConfig(dt=dt, start_delay=0.0), FIGURE8, poses)
    t = 100 * S
    while fleet.state is not State.FINISHED:
        plant.advance(t)
        for i in range(n):
            fleet.odometry(i, tuple(plant.eta[i]), tuple(plant.zeta[i]), t, t)
        out = fleet.tick(t, lambda: True)
        if out.command is not None:
            for i in range(n):
                plant.command(i, out.command[i], t)
        t += int(dt * S)
    summary = fleet.summaries[-1]
    assert summary['robots'] == n and summary['reached'] == n
    assert summary['rms_per_robot'].max() < 0.01 and summary['rms'] < 0.01
    assert summary['samples'] == n * 400


def test_the_fleet_loop_equals_the_single_loop():
    """A fleet of one, shifted by nothing, is the single tracker's run (same plant)."""
    eta0, _ = FIGURE8.sample(0.0)
    single_plant = Plant(PlantConfig(dt=0.05, cmd_timeout=0.0), tuple(eta0))
    run = closed_loop(single_plant, Tracker(TrackerConfig(dt=0.05, start_delay=0.0), FIGURE8),
                      50 * MS, 100 * S, 5.0)
    plant = Plant(PlantConfig(dt=0.05, cmd_timeout=0.0), tuple(eta0))
    fleet = FleetTracker(TrackerConfig(dt=0.05, start_delay=0.0), FIGURE8, [eta0])
    for t in range(100 * S, 105 * S + 1, 50 * MS):
        plant.advance(t)
        fleet.odometry(0, tuple(plant.eta[0]), tuple(plant.zeta[0]), t, t)
        out = fleet.tick(t, lambda: True)
        plant.command(0, out.command[0], t)
    assert np.allclose(plant.eta[0], run.truth[-1], atol=1e-12)


def fleet_config(**values):
    """Return the simulator's config with the defaults but for ``values``."""
    defaults = {spec.name: tuple(spec.default) if isinstance(spec.default, list) else
                spec.default for spec in SIMULATOR_SPECS}
    return SimulatorConfig(**{**defaults, **values})


def test_grid_and_names_of_the_fleet_config():
    """ceil(sqrt(N)) per row by global index; names from prefix and offset."""
    five = fleet_config(robot_count=5, robot_prefix='r', formation_spacing=2.0)
    assert five.robot_names() == ['r0', 'r1', 'r2', 'r3', 'r4']
    assert five.start_poses().tolist() == [[0, 0, 0], [2, 0, 0], [4, 0, 0], [0, 2, 0],
                                           [2, 2, 0]]
    second_half = fleet_config(robot_count=3, robot_offset=3, formation_columns=3)
    assert second_half.robot_names() == ['robot_3', 'robot_4', 'robot_5']
    assert second_half.start_poses()[:, :2].tolist() == [[0, 1], [1, 1], [2, 1]]
    single = fleet_config()
    assert single.robot_names() == [''] and not single.fleet
    assert single.start_poses((1.0, 2.0, 3.0)).tolist() == [[1.0, 2.0, 3.0]]
    assert fleet_config(robot_offset=7).robot_names() == ['robot_7']
    given = fleet_config(robot_count=2, initial_poses=(1.0, 2.0, 0.5, 3.0, 4.0, -0.5))
    assert given.start_poses().tolist() == [[1.0, 2.0, 0.5], [3.0, 4.0, -0.5]]
    assert fleet_config(robot_count=2, initial_poses=(1.0,) * 5).check().startswith(
        "parameter 'initial_poses': must have 3 x robot_count = 6 values (got 5)")
