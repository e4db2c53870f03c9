"""Hostile requests and messages to a running simulator: refused, the node ticking, unchanged."""

from array import array
import os
import time

from geometry_msgs.msg import Twist
from helpers import occupancy_grid, spin_until
import hostile
from mobile_robot_kinematics.core import maps
from mobile_robot_kinematics.resources import write_map
from mobile_robot_kinematics.ros.callbacks import guarded_service
from mobile_robot_kinematics.ros.map_io import grid_from_message
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import OccupancyGrid, Odometry
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sim_client import Client
from simulation_interfaces import msg as sim_msg, srv as sim_srv
from std_srvs.srv import Trigger


R = sim_msg.Result
LOAD = sim_srv.LoadWorld.Response
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture(scope='module')
def cases(tmp_path_factory):
    """Write the hostile files once for the module."""
    return hostile.files(str(tmp_path_factory.mktemp('hostile')))


class Alive:
    """A simulator ticking on its own (wall time, 20 Hz) and the odometry a probe hears of it."""

    def __init__(self, make_node, probe, executor, **params):
        """Start the node and wait for its first odometry."""
        self.node = make_node(SimulatorNode, dt=0.05, robot_count=2, **params)
        self.executor, self.heard = executor, []
        self.client = Client(probe, executor)
        probe.create_subscription(Odometry, '/robot_1/odom', self.heard.append, 100)
        assert spin_until(executor, lambda: self.heard, timeout=20.0), 'no odometry'

    def snapshot(self):
        """Return what a refused request must leave as it was."""
        node = self.node
        return (sorted(node.entities), node.sim_state, node.world.grid,
                [e.start for e in node.entities.values()], node.config)

    def check(self, before, what):
        """Odometry goes on, a service answers, and nothing changed."""
        count = len(self.heard)
        assert spin_until(self.executor, lambda: len(self.heard) >= count + 2, timeout=10.0), \
            f'{what}: odometry stopped'
        state = self.client('get_simulation_state', sim_srv.GetSimulationState)
        assert state.result.result == R.RESULT_OK, what
        assert self.snapshot() == before, f'{what}: the simulation changed'


def test_every_hostile_world_is_refused_and_the_node_goes_on(make_node, probe, executor, cases):
    alive = Alive(make_node, probe, executor)
    before = alive.snapshot()
    for case in cases:
        response = alive.client('load_world', sim_srv.LoadWorld, uri=case.uri)
        result = response.result
        assert result.result == getattr(LOAD, case.code), (case.name, result.error_message)
        assert case.words in result.error_message and '\n' not in result.error_message
        assert len(result.error_message) < 600, case.name
        alive.check(before, case.name)
    for case in hostile.texts():
        response = alive.client('load_world', sim_srv.LoadWorld, resource_string=case.text)
        assert response.result.result == getattr(LOAD, case.code), case.name
        alive.check(before, case.name)
    too_long = 'image: m.png\n' + '#' * (2 << 20)
    response = alive.client('load_world', sim_srv.LoadWorld, resource_string=too_long)
    assert 'over the limit' in response.result.error_message
    alive.check(before, 'a 2 MiB resource_string')


def test_the_world_list_reads_a_hostile_folder_within_bounds(make_node, probe, executor,
                                                             cases, tmp_path):
    alive = Alive(make_node, probe, executor)
    folder = os.path.dirname(cases[0].uri)
    response = alive.client('get_available_worlds', sim_srv.GetAvailableWorlds,
                            additional_sources=[folder, '/dev'])
    assert response.result.result == R.RESULT_OK, response.result.error_message
    listed = {w.name for w in response.worlds}
    assert {'room', 'warehouse'} <= listed  # hostile ones that look like maps are only listed
    assert not listed & {'fifo', 'folder', 'socket', 'huge', 'aliases', 'wide'}
    for k in range(70):
        (tmp_path / f'listed{k:02d}.yaml').write_text(hostile.map_yaml('m.png'))
    response = alive.client('get_available_worlds', sim_srv.GetAvailableWorlds,
                            additional_sources=[str(tmp_path)])
    assert sum(w.name.startswith('listed') for w in response.worlds) == 64
    assert '70 YAML files, the first 64 read' in response.result.error_message
    response = alive.client('get_available_worlds', sim_srv.GetAvailableWorlds,
                            additional_sources=[str(tmp_path)] * 17)
    assert response.result.result == R.RESULT_OPERATION_FAILED
    assert 'at most 16' in response.result.error_message
    alive.check(alive.snapshot(), 'world lists')


def test_a_large_map_loads_while_the_node_ticks_and_answers(make_node, probe, executor,
                                                            tmp_path):
    cells = np.zeros((4000, 4000), np.int8)  # a 4000 x 4000 SLAM map: seconds to prepare
    cells[0, :] = cells[-1, :] = 100
    path = str(tmp_path / 'large.yaml')
    write_map(path, cells, 0.05, (-100.0, -100.0, 0.0))
    del cells
    alive = Alive(make_node, probe, executor)
    client = alive.client
    asked = time.monotonic()
    loading = client.future('load_world', sim_srv.LoadWorld, uri=path)
    count = len(alive.heard)
    second = client('load_world', sim_srv.LoadWorld, uri=path)
    assert not loading.done(), 'the large map loaded before a second request came'
    assert second.result.result == R.RESULT_OPERATION_FAILED
    assert 'is loading' in second.result.error_message
    state = client('get_simulation_state', sim_srv.GetSimulationState)
    assert state.result.result == R.RESULT_OK and not loading.done()
    response = client.wait(loading, timeout=60.0)
    took = time.monotonic() - asked
    assert response.result.result == R.RESULT_OK, response.result.error_message
    assert alive.node.world.grid.width == 4000
    heard = len(alive.heard) - count
    # the 20 Hz ticks went on meanwhile (every other one at least: the test shares the GIL)
    assert heard >= 0.5 * took / 0.05 - 2, (heard, took)


def test_a_hostile_world_parameter_is_one_line_at_start_up(context, cases):
    from helpers import overrides
    for case in cases:
        with pytest.raises(ParameterError) as refused:
            SimulatorNode(context=context, parameter_overrides=overrides(world=case.uri))
        message = str(refused.value)
        assert "parameter 'world'" in message and case.words in message, (case.name, message)
        assert '\n' not in message and len(message) < 600


def test_map_topic_grids_that_do_not_add_up_are_refused(make_node, probe, executor):
    publisher = probe.create_publisher(OccupancyGrid, '/hostile_map', LATCHED)
    alive = Alive(make_node, probe, executor, map_topic='/hostile_map')
    before = alive.snapshot()
    cells = np.zeros((10, 20), np.int8)
    short = occupancy_grid(cells, 0.1, (0.0, 0.0))
    short.info.width = 1 << 20  # claims 10 x 1048576 cells, sends 200
    bad = [short]
    for resolution in (float('nan'), -0.1, 0.0, float('inf')):
        bad.append(occupancy_grid(cells, resolution, (0.0, 0.0)))
    bad.append(occupancy_grid(cells, 0.1, (float('nan'), 0.0)))
    bad.append(occupancy_grid(np.full((10, 20), 100, np.int8), 0.1, (-1.0, -0.5)))  # walls under
    # the robots: refused as every route to a map refuses it (World.load_world)
    for msg in bad:
        publisher.publish(msg)
        alive.check(before, f'a grid {msg.info.width} x {msg.info.height} of '
                    f'{msg.info.resolution}')
    publisher.publish(occupancy_grid(cells, 0.1, (-1.0, -0.5)))
    assert spin_until(executor, lambda: alive.node.world.grid is not None, timeout=10.0)


def test_a_topic_grid_over_the_cell_limit_is_refused_before_it_is_copied():
    msg = OccupancyGrid()
    msg.info.resolution = 0.05
    msg.info.width, msg.info.height = maps.MAX_CELLS // 1000 + 1, 1000
    msg.data = array('b', bytes(msg.info.width * msg.info.height))
    with pytest.raises(maps.MapError, match='over the limit'):
        grid_from_message(msg)


def test_garbage_commands_and_filters_are_refused_and_counted(make_node, probe, executor):
    alive = Alive(make_node, probe, executor)
    before = alive.snapshot()
    raw = probe.create_publisher(Twist, '/robot_1/cmd_vel', 10)
    assert spin_until(executor, lambda: raw.get_subscription_count() > 0, timeout=10.0)
    for data in (b'', b'\x00\x01', b'\x00\x01\x00\x00' + bytes(5), b'\x01\x00' + bytes(10)):
        refused = alive.node.refused_commands
        raw.publish(data)
        assert spin_until(executor, lambda: alive.node.refused_commands > refused, timeout=5.0
                          ) or data == b'', data
        alive.check(before, f'cmd_vel of {len(data)} bytes')
    response = alive.client('get_entities', sim_srv.GetEntities,
                            filters=sim_msg.EntityFilters(filter='(' * 10000 + ')' * 10000))
    assert response.result.result == R.RESULT_OPERATION_FAILED
    assert 'filter' in response.result.error_message
    alive.check(before, 'a filter nested 10000 deep')


def test_no_exception_escapes_a_guarded_service(probe, executor, context):
    import rclpy
    node = rclpy.create_node('guarded', context=context)
    executor.add_node(node)
    calls = []

    def fails(request, response):
        calls.append(request)
        return 1 / 0
    guarded_service(node, Trigger, '~/fails', fails)
    guarded_service(node, sim_srv.GetSimulationState, '~/fails_too', fails)
    client = Client(probe, executor, prefix='/guarded/')
    for _ in range(2):  # the node answers again: the first one did not take it down
        response = client('fails', Trigger)
        assert not response.success and 'ZeroDivisionError' in response.message
        response = client('fails_too', sim_srv.GetSimulationState)
        assert response.result.result == R.RESULT_OPERATION_FAILED
        assert 'unexpected ZeroDivisionError: division by zero' in response.result.error_message
    assert len(calls) == 4


def test_the_kits_load_world_refuses_every_hostile_world(ros_context, cases):
    from mobile_robot_kinematics.testing import SimWorld
    world = SimWorld(ros_context)
    try:
        for case in cases:
            with pytest.raises(ValueError) as refused:
                world.load_world(case.uri)
            message = str(refused.value)
            assert message.startswith('load_world: ') and case.words in message, case.name
            assert '\n' not in message
        world.load_world('package://mobile_robot_kinematics/worlds/room.yaml')
    finally:
        world.close()


def test_hostile_spawn_resources_are_refused_in_a_short_line(make_node, probe, executor):
    alive = Alive(make_node, probe, executor)
    before = alive.snapshot()
    spawn = sim_srv.SpawnEntity.Response
    for resource, code, words in (
            (hostile.laughs(), spawn.RESOURCE_PARSE_ERROR, 'aliases'),
            ('name: [' + '1, ' * 200 + '1]\n', spawn.RESOURCE_PARSE_ERROR, 'a list of 201'),
            ('drive: ' + 'x' * 100000 + '\n', spawn.RESOURCE_PARSE_ERROR, 'must be one of'),
            ('omni_angles: [' + '.nan, ' * 100 + '1]\n', spawn.RESOURCE_PARSE_ERROR,
             'a list of 101')):
        response = alive.client.spawn('hostile', uri='', resource=resource)
        message = response.result.error_message
        assert response.result.result == code and words in message, message[:300]
        assert len(message) < 600 and '\n' not in message
        alive.check(before, words)
