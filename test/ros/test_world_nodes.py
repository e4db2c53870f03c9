"""Worlds on the simulator node: the world services, /map, every robot's scan and contacts."""

import math
import os

from helpers import occupancy_grid, spin_until
from mobile_robot_kinematics.core.resources import URI_PREFIX
from mobile_robot_kinematics.resources import write_map
from mobile_robot_kinematics.ros.map_io import grid_from_message
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import LaserScan
from sim_client import Client
from simulation_interfaces import msg as sim_msg, srv as sim_srv
from std_msgs.msg import String


R = sim_msg.Result
LOAD = sim_srv.LoadWorld.Response
ROOM = 'package://mobile_robot_kinematics/worlds/room.yaml'
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
T0, DT = 10 ** 9, 10 ** 8


@pytest.fixture
def client(probe, executor):
    """Return a Client of /simulator/ services."""
    return Client(probe, executor)


def box_map(folder, name='box', size=(60, 40), resolution=0.05, origin=(-1.0, -1.0, 0.0)):
    """Write a walled box (map_saver's format); return its YAML path."""
    cells = np.zeros((size[1], size[0]), np.int8)
    cells[0, :] = cells[-1, :] = cells[:, 0] = cells[:, -1] = 100
    path = os.path.join(folder, name + '.yaml')
    write_map(path, cells, resolution, origin)
    return path


def ticks(node, count, t=T0):
    """Give the node ``count`` ticks of its external time from t; return the last time."""
    node.set_clock(t)
    for _ in range(count):
        t += DT
        node.tick(t)
    return t


def test_the_world_parameter_loads_a_map_and_publishes_it(make_node, probe, executor, tmp_path):
    path = box_map(str(tmp_path))
    node = make_node(SimulatorNode, world=path, use_sim_time=True)
    maps = []
    probe.create_subscription(OccupancyGrid, '/map', maps.append, LATCHED)
    assert spin_until(executor, lambda: maps, timeout=10.0)
    msg = maps[0]
    assert msg.header.frame_id == 'map' and msg.info.width == 60 and msg.info.height == 40
    assert msg.info.resolution == pytest.approx(0.05)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-1.0, -1.0)
    data = np.array(msg.data, np.int8).reshape(40, 60)
    assert (data[0] == 100).all() and data[1:-1, 1:-1].max() == 0
    assert grid_from_message(msg).occupied.sum() == node.world.grid.occupied.sum()


def test_scans_are_exact_and_stamped_with_their_tick(make_node, probe, executor, tmp_path):
    path = box_map(str(tmp_path))
    node = make_node(SimulatorNode, world=path, use_sim_time=True, scan_angle_increment=0.5,
                     scan_publish_dur=0.2)
    scans = []
    probe.create_subscription(LaserScan, 'scan', scans.append, qos_profile_sensor_data)
    assert spin_until(executor, lambda: probe.count_publishers('scan') and
                      node.count_subscribers('scan'), timeout=10.0)
    t = ticks(node, 4)  # ticks at 1.1 .. 1.4 s: scans at 1.1 and 1.3 s (every 0.2 s)
    assert spin_until(executor, lambda: len(scans) >= 2, timeout=10.0)
    assert [s.header.stamp.sec * 10 ** 9 + s.header.stamp.nanosec for s in scans] == \
        [T0 + DT, T0 + 3 * DT]
    scan = scans[-1]
    assert scan.header.frame_id == 'base_scan' and scan.range_max == pytest.approx(30.0)
    angles = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
    assert len(scan.ranges) == 13 and angles[-1] <= math.pi
    # the robot at (0, 0) heading 0 in the box whose inner faces are x -0.95 / 1.95, y -0.95 / 0.95
    for a, r in zip(angles, scan.ranges):
        c, s = math.cos(a), math.sin(a)
        tx = (1.95 / c) if c > 0 else (-0.95 / c) if c < 0 else math.inf
        ty = (0.95 / s) if s > 0 else (-0.95 / s) if s < 0 else math.inf
        assert r == pytest.approx(min(tx, ty), abs=1e-5)  # float32 in the message
    assert node.map_io.last_scans['robot'][0] == t - DT


def test_robots_see_each_other_and_scans_repeat_bit_for_bit(make_node, tmp_path):
    path = box_map(str(tmp_path), size=(100, 60))
    runs = []
    for run in range(2):
        node = make_node(SimulatorNode, namespace=f'run{run}', world=path, use_sim_time=True,
                         robot_count=3, formation_spacing=1.0, formation_columns=3,
                         robot_radius=0.2, scan_noise_std=0.01, cmd_timeout=0.0)
        for row in range(3):
            node.plant.command(row, (0.3, 0.0, 0.4 * row), None)
        ticks(node, 25)
        runs.append({name: ranges.tobytes() for name, (_, ranges) in
                     node.map_io.last_scans.items()})
        ranges = node.map_io.last_scans['robot_0'][1]
        node.destroy_node()
    assert runs[0] == runs[1] and len(runs[0]) == 3
    assert runs[0]['robot_0'] != runs[0]['robot_1']  # each robot its own noise and view
    assert np.isfinite(ranges).all() and ranges.min() > 0.05


def test_contacts_stop_a_robot_and_are_published_once(make_node, probe, executor, tmp_path):
    path = box_map(str(tmp_path))
    node = make_node(SimulatorNode, world=path, use_sim_time=True, robot_radius=0.2,
                     cmd_timeout=0.0)
    said = []
    probe.create_subscription(String, 'contact', said.append, LATCHED)
    node.plant.command(0, (2.0, 0.0, 0.0), None)
    ticks(node, 20)
    x = node.eta[0]
    assert 1.95 - 0.2 - 1e-3 <= x <= 1.95 - 0.2 + 1e-9 and node.zeta == (0.0, 0.0, 0.0)
    assert spin_until(executor, lambda: said, timeout=10.0)
    assert [m.data for m in said] == ['map']


def test_world_services_and_their_codes(make_node, client, tmp_path):
    node = make_node(SimulatorNode, use_sim_time=True, robot_count=2)
    response = client('get_current_world', sim_srv.GetCurrentWorld)
    assert response.result.result == sim_srv.GetCurrentWorld.Response.NO_WORLD_LOADED
    assert client('unload_world', sim_srv.UnloadWorld).result.result == \
        sim_srv.UnloadWorld.Response.NO_WORLD_LOADED
    worlds = client('get_available_worlds', sim_srv.GetAvailableWorlds,
                    additional_sources=[str(tmp_path)])
    assert worlds.result.result == R.RESULT_OK
    assert {w.name for w in worlds.worlds} >= {'room', 'warehouse'}
    box_map(str(tmp_path), name='mine')
    worlds = client('get_available_worlds', sim_srv.GetAvailableWorlds,
                    additional_sources=[str(tmp_path)])
    assert 'mine' in {w.name for w in worlds.worlds}
    missing = client('get_available_worlds', sim_srv.GetAvailableWorlds,
                     additional_sources=[str(tmp_path / 'nowhere')])
    assert missing.result.result == R.RESULT_NOT_FOUND and 'nowhere' in \
        missing.result.error_message
    (tmp_path / 'robot.yaml').write_text('drive: omni\n')
    (tmp_path / 'broken.yaml').write_text('image: [\n')
    (tmp_path / 'noimage.yaml').write_text('image: gone.png\nresolution: 0.1\norigin: [0, 0, 0]'
                                           '\nnegate: 0\noccupied_thresh: 0.65\n'
                                           'free_thresh: 0.2\n')
    (tmp_path / 'mode.yaml').write_text((tmp_path / 'mine.yaml').read_text().replace(
        'mode: trinary', 'mode: fuzzy'))
    (tmp_path / 'res.yaml').write_text((tmp_path / 'mine.yaml').read_text().replace(
        'resolution: 0.05', 'resolution: -1'))
    (tmp_path / 'bad.pgm').write_bytes(b'P5 garbage')
    (tmp_path / 'pixels.yaml').write_text((tmp_path / 'mine.yaml').read_text().replace(
        'mine.pgm', 'bad.pgm'))
    for uri, code in (('', LOAD.NO_RESOURCE), ('robot.yaml', LOAD.UNSUPPORTED_FORMAT),
                      ('broken.yaml', LOAD.RESOURCE_PARSE_ERROR),
                      ('res.yaml', LOAD.RESOURCE_PARSE_ERROR),
                      ('noimage.yaml', LOAD.MISSING_ASSETS),
                      ('pixels.yaml', LOAD.UNSUPPORTED_ASSETS),
                      ('mode.yaml', LOAD.UNSUPPORTED_ELEMENTS)):
        response = client('load_world', sim_srv.LoadWorld,
                          uri=str(tmp_path / uri) if uri else '')
        assert response.result.result == code, (uri, response.result.error_message)
        assert len(node.entities) == 2 and node.world.grid is None  # nothing changed
    response = client('load_world', sim_srv.LoadWorld, uri=ROOM)
    assert response.result.result == R.RESULT_OK and response.world.name == 'room'
    assert not node.entities and node.sim_state == sim_msg.SimulationState.STATE_STOPPED
    current = client('get_current_world', sim_srv.GetCurrentWorld)
    assert current.result.result == R.RESULT_OK and current.world.name == 'room'
    assert current.world.world_resource.uri.endswith('worlds/room.yaml')
    spawned = client.spawn('inside', uri=URI_PREFIX + 'differential', pose=(0.0, 0.0, 0.0))
    assert spawned.result.result == R.RESULT_OK
    in_wall = client.spawn('walled', pose=(4.95, 0.0, 0.0))
    assert in_wall.result.result == sim_srv.SpawnEntity.Response.INVALID_POSE
    assert 'wall' in in_wall.result.error_message
    text = (tmp_path / 'mine.yaml').read_text().replace('mine.pgm', str(tmp_path / 'mine.pgm'))
    response = client('load_world', sim_srv.LoadWorld, resource_string=text)
    assert response.result.result == R.RESULT_OK and not node.entities
    assert client('unload_world', sim_srv.UnloadWorld).result.result == R.RESULT_OK
    assert node.world.grid is None and not node.entities


@pytest.mark.parametrize('value,words', [
    ('/nowhere/map.yaml', 'cannot be read'),
    ('package://no_such_package/map.yaml', 'no_such_package'),
])
def test_a_bad_world_parameter_is_one_line(context, value, words):
    from helpers import overrides
    with pytest.raises(ParameterError) as refused:
        SimulatorNode(context=context, parameter_overrides=overrides(world=value))
    assert "parameter 'world'" in str(refused.value) and words in str(refused.value)
    assert '\n' not in str(refused.value)


def test_a_launched_robot_in_a_wall_is_refused_by_name(context):
    from helpers import overrides
    with pytest.raises(ParameterError) as refused:
        SimulatorNode(context=context, parameter_overrides=overrides(
            world=ROOM, robot_count=4, formation_spacing=2.5, formation_columns=4))
    assert "robot 'robot_2'" in str(refused.value) and 'wall' in str(refused.value)


def test_map_topic_takes_a_served_map(make_node, probe, executor, tmp_path):
    publisher = probe.create_publisher(OccupancyGrid, '/served_map', LATCHED)
    node = make_node(SimulatorNode, map_topic='/served_map', use_sim_time=True,
                     scan_angle_increment=math.pi / 2)
    cells = np.zeros((10, 20), np.int8)
    cells[:, 15] = 100
    publisher.publish(occupancy_grid(cells, 0.1, (-1.0, -0.5)))
    assert spin_until(executor, lambda: node.world.grid is not None, timeout=10.0)
    ticks(node, 1)
    ranges = node.map_io.last_scans['robot'][1]
    assert ranges[2] == pytest.approx(0.5, abs=1e-6)  # beam 0 rad: the wall at x = 0.5


def test_scan_use_inf_false_reads_above_range_max(make_node, tmp_path):
    path = box_map(str(tmp_path), size=(400, 40))  # 20 m long: the far wall beyond 5 m
    node = make_node(SimulatorNode, world=path, use_sim_time=True, scan_range_max=5.0,
                     scan_use_inf=False, scan_angle_increment=math.pi / 2)
    ticks(node, 1)
    ranges = node.map_io.last_scans['robot'][1]  # beams -pi, -pi/2, 0, pi/2, pi
    assert ranges[2] == pytest.approx(6.0) and ranges[1] == pytest.approx(0.95)
    assert np.isfinite(ranges).all()


def test_a_spawned_robot_carries_its_own_scan(make_node, client, tmp_path):
    node = make_node(SimulatorNode, world=box_map(str(tmp_path)), use_sim_time=True)
    response = client.spawn('fine', uri='', resource='drive: omni\nscan_angle_increment: 0.5\n'
                            'scan_range_max: 1.5\n', pose=(0.5, 0.0, 0.0))
    assert response.result.result == R.RESULT_OK, response.result.error_message
    ticks(node, 1)
    mine, theirs = node.map_io.last_scans['fine'][1], node.map_io.last_scans['robot'][1]
    assert mine.size == 13 and theirs.size == 241
    assert np.isinf(mine).sum() > 0 and np.isfinite(theirs).all()  # 1.5 m does not reach


def test_initialpose_in_the_map_frame_places_the_robot(make_node, probe, executor, tmp_path):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    node = make_node(SimulatorNode, world=box_map(str(tmp_path)), use_sim_time=True)
    pub = probe.create_publisher(PoseWithCovarianceStamped, 'initialpose', 10)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x, msg.pose.pose.orientation.w = 1.2, 1.0
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    pub.publish(msg)
    assert spin_until(executor, lambda: node.eta[0] == pytest.approx(1.2), timeout=10.0)
    msg.header.frame_id = 'elsewhere'
    msg.pose.pose.position.x = 0.3
    pub.publish(msg)
    assert spin_until(executor, lambda: node.refused_poses == 1, timeout=10.0)
    assert node.eta[0] == pytest.approx(1.2)
