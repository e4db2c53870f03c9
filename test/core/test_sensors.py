"""The scan model without ROS: its schedule, noise streams, inf, and which body is its own."""

import math

from mobile_robot_kinematics.core.maps import grid_from_cells
from mobile_robot_kinematics.core.parameters import simulator_defaults
from mobile_robot_kinematics.core.sensors import ScanModel, Scanner
from mobile_robot_kinematics.core.world import World
import numpy as np
import pytest
import yaml

T0 = 100 * 10 ** 9
Q0 = (0.0, 0.0, 0.0, 1.0)
QUARTER = math.pi / 2  # beams at -pi, -pi/2, 0, pi/2, pi


def open_floor(size=200, resolution=0.05):
    """Return a free square floor of size x size cells centred on the origin, walled."""
    cells = np.zeros((size, size), np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    half = size * resolution / 2
    return grid_from_cells(cells, resolution, (-half, -half, 0.0), name='floor')


def test_the_model_is_the_parameter_rows():
    model = ScanModel.from_config(simulator_defaults())
    assert model.period_ns == 100_000_000 and model.range_max == 30.0 and model.use_inf
    assert len(model.beams) == 241 and model.beams[0] == -math.pi
    assert model.beams[-1] == pytest.approx(-math.pi + 240 * model.angle_increment)


def test_a_group_scans_every_period_from_its_first_tick():
    scanner = Scanner(simulator_defaults(scan_publish_dur=0.25))
    due = [t for t in range(0, 10 ** 9 + 1, 50_000_000) if scanner.due(T0 + t)]
    assert due == [0, 250_000_000, 500_000_000, 750_000_000, 1_000_000_000]


def test_beyond_range_reads_inf_or_range_max_plus_one():
    ranges = np.array([[1.0, 31.0, np.inf]])
    model = ScanModel.from_config(simulator_defaults())
    assert model.finish(ranges.copy()).tolist() == [[1.0, np.inf, np.inf]]
    model = ScanModel.from_config(simulator_defaults(scan_use_inf=False))
    assert model.finish(ranges.copy()).tolist() == [[1.0, 31.0, 31.0]]
    assert model.finish(ranges.copy()).dtype == np.float32


def test_each_robot_has_its_own_seeded_noise_stream():
    config = simulator_defaults(scan_noise_std=0.01, noise_seed=7)
    ranges = np.full((2, 5), 2.0)
    first = Scanner(config)
    a = first.model.finish(ranges.copy(), [first.noise('a'), first.noise('b')])
    second = Scanner(config)  # another simulator, the robots in the other order
    b = second.model.finish(ranges[::-1].copy(), [second.noise('b'), second.noise('a')])
    assert np.array_equal(a[0], b[1]) and np.array_equal(a[1], b[0])  # bit for bit, by name
    assert not np.array_equal(a[0], a[1]) and np.all(np.abs(a - 2.0) < 0.1)
    other = Scanner(simulator_defaults(scan_noise_std=0.01, noise_seed=8))
    c = other.model.finish(ranges.copy(), [other.noise('a'), other.noise('b')])
    assert not np.array_equal(a, c)


def test_robots_see_each_other_but_not_themselves():
    config = simulator_defaults(robot_count=2, initial_poses=(0.0, 0.0, 0.0, 2.0, 0.0, math.pi),
                                robot_radius=0.25, scan_angle_increment=QUARTER)
    world = World(config, None, T0)
    assert not world.scans(T0)  # no map: no scans
    assert world.load_world(open_floor(), clear=False).ok
    (group, ranges), = world.scans(T0)
    # beam 2 (0 rad) of each looks at the other: 2 m between centres, less the other's radius
    assert ranges.shape == (2, 5) and ranges[:, 2] == pytest.approx([1.75, 1.75], abs=1e-6)
    # beam 0 (-pi) looks away, to the wall 5 m from the middle (less its 5 cm cell)
    assert ranges[0, 0] == pytest.approx(4.95, abs=1e-6)
    assert ranges[1, 0] == pytest.approx(2.95, abs=1e-6)
    assert not world.scans(T0 + 50_000_000)  # the next is due a period later
    assert len(world.scans(T0 + 100_000_000)) == 1


def test_a_spawned_group_sees_the_launched_robots_and_is_not_its_own_body():
    config = simulator_defaults(initial_pose=(0.0, 0.0, 0.0), robot_radius=0.25,
                                scan_angle_increment=QUARTER)
    world = World(config, yaml.safe_load, T0)
    assert world.load_world(open_floor(), clear=False).ok
    spawned = world.spawn('other', (1.0, 0.0, 0.0), Q0, t_ns=T0,
                          resource_string=f'robot_radius: 0.1\nscan_angle_increment: {QUARTER}')
    assert spawned.ok and len(world.groups) == 2
    (_, launched), (_, other) = world.scans(T0)
    assert launched[0, 2] == pytest.approx(0.9, abs=1e-6)  # sees the spawned one, radius 0.1
    assert other[0, 0] == pytest.approx(0.75, abs=1e-6)  # beam -pi of the spawned: the first


def test_a_tick_returns_what_to_publish():
    config = simulator_defaults(robot_count=2, initial_poses=(0.0, 0.0, 0.0, 2.0, 0.0, math.pi),
                                robot_radius=0.25, scan_angle_increment=QUARTER, cmd_timeout=0.0)
    world = World(config, None, T0)
    assert world.load_world(open_floor(), clear=False).ok
    plant = world.base.plant
    first = world.tick(T0)
    assert first.t_ns == T0 and not first.contacts_began and not first.contacts_ended
    (group, eta, zeta), = first.odometry
    assert group is world.base and eta.tolist() == [[0.0, 0.0, 0.0], [2.0, 0.0, math.pi]]
    assert zeta.tolist() == [[0.0] * 3] * 2
    (scanned, ranges), = first.scans
    assert scanned is world.base and ranges[:, 2] == pytest.approx([1.75, 1.75], abs=1e-6)
    plant.command(0, (1.0, 0.0, 0.0), T0)
    second = world.tick(T0 + 50_000_000)  # half a scan period: odometry, no scan
    assert second.scans == [] and second.odometry[0][1][0, 0] == pytest.approx(0.05)
    assert second.odometry[0][2][0].tolist() == [1.0, 0.0, 0.0]
    t = second.t_ns
    while not world.base.entities[0].touching:  # drive into the other robot: one contact
        t += 50_000_000
        tick = world.tick(t)
        assert t < T0 + 3 * 10 ** 9
    assert [(e.name, what) for e, what in tick.contacts_began] == [('robot_0', 'robot_1')]
    assert tick.events and not tick.contacts_ended
