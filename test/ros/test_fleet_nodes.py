"""A fleet in one simulator node and one controller node, spun in the test kit's world."""

import math

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist, Vector3
from helpers import spin_until
from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger


GRID = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]  # 3 robots: 2 per row


def forward(u):
    """Return a Twist of forward speed u."""
    return Twist(linear=Vector3(x=u))


def test_topics_and_frames_per_robot(sim):
    """robot_i/cmd_vel, robot_i/odom, robot_i/initialpose; frames robot_i/odom -> base_link."""
    fleet = sim.add_robot(robot_count=3, cmd_timeout=0.0)[0].node
    odom = sim.record('robot_2/odom', Odometry)
    sim.advance(0.1)
    topics = {name for name, _ in fleet.get_topic_names_and_types()}
    for i in range(3):
        assert {f'/robot_{i}/cmd_vel', f'/robot_{i}/odom', f'/robot_{i}/initialpose'} <= topics
    assert '/cmd_vel' not in topics and '/odom' not in topics
    assert (odom[-1].header.frame_id, odom[-1].child_frame_id) == ('robot_2/odom',
                                                                   'robot_2/base_link')
    assert fleet.plant.eta.tolist() == GRID
    assert (odom[-1].pose.pose.position.x, odom[-1].pose.pose.position.y) == (0.0, 1.0)


def test_each_robot_moves_only_by_its_own_commands(sim):
    """A command to robot_1 moves robot_1 alone, from its own arrival time."""
    fleet = sim.add_robot(robot_count=3, cmd_timeout=0.0)[0].node
    sim.advance(0.0)
    sim.publish('robot_1/cmd_vel', forward(0.5))
    sim.advance(1.0)
    eta = fleet.plant.eta
    assert eta[1].tolist() == pytest.approx([1.5, 0.0, 0.0], abs=1e-12)
    assert eta[[0, 2]].tolist() == [GRID[0], GRID[2]]


def test_a_bad_command_stops_that_robot_only(sim):
    """A NaN to robot_2 is refused and robot_2 stops; robot_0 drives on."""
    fleet = sim.add_robot(robot_count=3, cmd_timeout=0.0)[0].node
    sim.advance(0.0)
    sim.publish('robot_0/cmd_vel', forward(0.5))
    sim.publish('robot_2/cmd_vel', forward(0.5))
    sim.advance(0.5)
    sim.publish('robot_2/cmd_vel', forward(math.nan))
    sim.advance(0.5)
    assert fleet.refused_commands == 1
    assert fleet.plant.twist(2) == (0.0, 0.0, 0.0) and fleet.plant.twist(0) == (0.5, 0.0, 0.0)
    assert fleet.plant.pose(0)[0] == pytest.approx(0.5, abs=1e-12)
    assert fleet.plant.pose(2)[0] == pytest.approx(0.25, abs=1e-12)
    assert np.all(np.isfinite(fleet.plant.eta))


def test_initialpose_moves_one_robot_in_its_own_frame(sim):
    """robot_1/initialpose in robot_1/odom moves robot_1; in plain odom it is refused."""
    fleet = sim.add_robot(robot_count=3, cmd_timeout=0.0)[0].node
    sim.advance(0.0)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'odom'
    msg.pose.pose.position.x = 5.0
    sim.publish('robot_1/initialpose', msg)
    assert fleet.refused_poses == 1 and fleet.plant.eta.tolist() == GRID
    msg.header.frame_id = 'robot_1/odom'
    sim.publish('robot_1/initialpose', msg)
    assert fleet.plant.pose(1) == (5.0, 0.0, 0.0)
    assert fleet.plant.eta[[0, 2]].tolist() == [GRID[0], GRID[2]]


def test_initial_poses_and_reset(make_node, probe, executor):
    """initial_poses places every robot; ~/reset brings all of them back."""
    poses = [1.0, 2.0, 0.5, -1.0, 0.0, math.pi / 2]
    fleet = make_node(SimulatorNode, robot_count=2, initial_poses=poses, robot_prefix='bot',
                      robot_offset=10)
    assert fleet.names == ['bot10', 'bot11']
    assert fleet.plant.eta.ravel().tolist() == poses
    fleet.plant.set_pose(1, (9.0, 9.0, 0.0))
    client = probe.create_client(Trigger, '/simulator/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert spin_until(executor, future.done)
    assert future.result().success and '2 robots reset' in future.result().message
    assert fleet.plant.eta.ravel().tolist() == poses


@pytest.mark.parametrize('values, reason', [
    ({'robot_count': 2, 'initial_poses': [0.0] * 5},
     "parameter 'initial_poses': must have 3 x robot_count = 6 values (got 5)"),
    ({'robot_count': 2, 'initial_poses': [0.0, 0.0, math.nan] * 2},
     "parameter 'initial_poses': must be finite numbers"),
    ({'robot_count': 2, 'initial_poses': 'grid'},
     "parameter 'initial_poses': must be a list of numbers (got 'grid')"),
    ({'robot_count': 0}, "parameter 'robot_count': must be in 1 .. 100000 (got 0)"),
    ({'robot_prefix': '1robot'}, "parameter 'robot_prefix': must start with a letter"),
    ({'robot_prefix': 'robot/'}, "parameter 'robot_prefix': must start with a letter"),
    ({'formation_spacing': -1.0}, "parameter 'formation_spacing': must be in"),
])
def test_bad_fleet_parameters_refused_at_start(context, values, reason):
    """One line naming the parameter and why, for the simulator and the controller."""
    for node_class in (SimulatorNode, ControllerNode):
        with pytest.raises(ParameterError) as error:
            node_class(context=context, parameter_overrides=[
                Parameter(name, value=value) for name, value in values.items()])
        assert reason in str(error.value) and '\n' not in str(error.value)


def test_one_controller_tracks_the_fleet(sim):
    """Nine robots on the grid, each tracking its shifted figure-eight: RMS < 1 mm each."""
    robots = sim.add_robot(robot_count=9, dt=0.02, integration_method='exact',
                           formation_spacing=2.0)
    fleet = robots[0].node
    controller = sim.add_node(ControllerNode, robot_count=9, dt=0.02, period=4.0, size=0.5,
                              formation_spacing=2.0, fleet_feedback=True)
    reference = sim.record('/controller/robot_8/reference', Odometry)
    sim.run_until(lambda: controller.tracker.state is State.FINISHED, timeout=10.0)
    summary = controller.tracker.summaries[-1]
    assert summary['robots'] == 9 and summary['reached'] == 9
    assert max(r['rms'] for r in summary['per_robot']) < 1e-3
    grid = np.array([[2.0 * (k % 3), 2.0 * (k // 3)] for k in range(9)])
    assert np.abs(fleet.plant.eta[:, :2] - grid).max() < 2e-3  # a lap ends where it began
    assert [r.name for r in robots] == [f'robot_{k}' for k in range(9)]
    assert all(abs(r.pose[0] - x) < 2e-3 and abs(r.pose[1] - y) < 2e-3
               for r, (x, y) in zip(robots, grid))
    assert robots[8].history.eta.shape[1] == 3 and len(robots[8].history.t) > 200
    assert reference and reference[0].header.frame_id == 'robot_8/odom'
    assert reference[0].pose.pose.position.x == pytest.approx(4.0, abs=1e-9)


def test_a_thousand_robots_in_one_node(sim):
    """robot_count 1000: every robot's endpoints exist and robot_999 publishes its grid pose."""
    robots = sim.add_robot(robot_count=1000, publish_tf=False)
    assert len(robots) == 1000 and sim.robots == robots
    fleet = robots[0].node
    odom = sim.record('robot_999/odom', Odometry)
    sim.advance(0.1)
    assert len(fleet.names) == 1000 and fleet.names[-1] == 'robot_999'
    # 32 per row (ceil(sqrt(1000))): 999 = 31 x 32 + 7.
    assert (odom[-1].pose.pose.position.x, odom[-1].pose.pose.position.y) == (7.0, 31.0)
    assert len(list(fleet.publishers)) >= 1000 and len(list(fleet.subscriptions)) >= 2000


def test_a_deleted_robot_is_lost_to_its_controller(sim):
    """Deleting robot_1 (simulation services): an odometry outage to its controller, alone."""
    robots = sim.add_robot(robot_count=3, dt=0.02)
    fleet = robots[0].node
    controller = sim.add_node(ControllerNode, robot_count=3, dt=0.02, period=4.0, size=0.5,
                              odom_timeout=0.2)
    sim.run_until(lambda: controller.tracker.state is State.TRACKING, timeout=2.0)
    sim.advance(0.5)
    deleted = fleet.delete_entity('robot_1')
    assert (deleted.code.value, deleted.message) == ('OK', '')
    assert robots[1].deleted and not robots[2].deleted
    deleted_at, rows = sim.time, len(robots[1].history.t)
    sim.run_until(lambda: controller.tracker.outage[1], timeout=1.0)
    assert 0.2 < sim.time - deleted_at <= 0.2 + 2 * 0.02 + 1e-9
    assert not controller.tracker.outage[0] and not controller.tracker.outage[2]
    assert controller.tracker.state is State.TRACKING
    sim.advance(0.2)
    assert len(robots[1].history.t) == rows  # its history ended
    assert robots[2].pose == fleet.entities['robot_2'].group.plant.pose(1)  # row moved up
    assert robots[2].twist != (0.0, 0.0, 0.0)  # robot_2 still tracks
