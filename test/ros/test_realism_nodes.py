"""The simulator node with realism on: ground_truth, honest covariance, refusals by name."""

from geometry_msgs.msg import Twist, Vector3
from helpers import spin_until
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


NOISE = [0.02, 0.01, 0.05]


def pose_of(msg):
    """Return (x, y) of an Odometry."""
    return msg.pose.pose.position.x, msg.pose.pose.position.y


def test_noise_publishes_ground_truth_beside_drifting_odom(sim):
    """The odometry drifts from ground_truth; both and the covariance are the plant's."""
    robot = sim.add_robot(odom_noise=NOISE, noise_seed=4, cmd_timeout=0.0)
    odom, truth = sim.record('odom', Odometry), sim.record('ground_truth', Odometry)
    sim.advance(0.0)
    sim.publish('cmd_vel', Twist(linear=Vector3(x=0.5)))
    sim.advance(2.0)
    assert len(odom) == len(truth) == 21
    assert pose_of(truth[-1]) == tuple(robot.node.plant.eta[0, :2].tolist())
    assert pose_of(odom[-1]) == tuple(robot.node.plant.odom_eta[0, :2].tolist())
    assert pose_of(odom[-1]) != pose_of(truth[-1])
    assert truth[-1].twist.twist.linear.x == 0.5 != odom[-1].twist.twist.linear.x
    twist_cov = np.reshape(odom[-1].twist.covariance, (6, 6))
    assert (twist_cov[0, 0], twist_cov[1, 1], twist_cov[5, 5]) == pytest.approx(
        np.square(NOISE))
    assert twist_cov[2, 2] == 1e12  # the unused rows keep the parameter's value
    pose_cov = np.reshape(odom[-1].pose.covariance, (6, 6))
    block, _ = robot.node.plant.odom_covariance(0)
    assert pose_cov[0, 0] == pytest.approx(1e-6 + block[0, 0], rel=1e-12)
    assert pose_cov[5, 5] == pytest.approx(1e-6 + 20 * 0.01 * NOISE[2] ** 2, rel=1e-9)
    first = np.reshape(odom[1].pose.covariance, (6, 6))
    assert first[0, 0] < pose_cov[0, 0]  # it grows with the integrated variance


def test_without_noise_odometry_is_unchanged_and_ground_truth_on_request(sim):
    """publish_ground_truth alone: ground_truth equals odom; the covariance is the parameters'."""
    sim.add_robot(publish_ground_truth=True, cmd_timeout=0.0)
    odom, truth = sim.record('odom', Odometry), sim.record('ground_truth', Odometry)
    sim.advance(0.0)
    sim.publish('cmd_vel', Twist(angular=Vector3(z=0.5)))
    sim.advance(1.0)
    assert [m.pose.pose for m in odom] == [m.pose.pose for m in truth]
    assert odom[-1].pose.covariance[0] == 1e-6 and odom[-1].twist.covariance[35] == 1e-6


def test_accel_limit_on_the_node(sim):
    """max_linear_accel 0.5: the odometry's u ramps 0.05 per 0.1 s tick."""
    sim.add_robot(max_linear_accel=0.5, cmd_timeout=0.0)
    odom = sim.record('odom', Odometry)
    sim.advance(0.0)
    sim.publish('cmd_vel', Twist(linear=Vector3(x=1.0)))
    sim.advance(1.0)
    speeds = [m.twist.twist.linear.x for m in odom[1:]]
    assert speeds == pytest.approx([0.05 * k for k in range(1, 11)], abs=1e-12)
    assert odom[-1].pose.pose.position.x == pytest.approx(0.25 * 1.0 ** 2, abs=1e-12)


def test_wheel_noise_in_joint_states(sim):
    """joint_states report the measured (noisy) wheel speeds; ground_truth the true twist."""
    robot = sim.add_robot(drive='differential', wheel_noise=0.2, cmd_timeout=0.0)
    joints, truth = sim.record('joint_states', JointState), sim.record('ground_truth', Odometry)
    sim.advance(0.0)
    sim.publish('wheel_cmd', Float64MultiArray(data=[5.0, 5.0]))
    sim.advance(0.5)
    velocity = list(joints[-1].velocity)
    assert velocity == robot.node.plant.odom_omega[0].tolist() and velocity != [5.0, 5.0]
    assert truth[-1].twist.twist.linear.x == pytest.approx(0.25)


@pytest.mark.parametrize('name, value, reason', [
    ('odom_noise', [0.1, float('nan'), 0.0], 'must be finite numbers'),
    ('odom_noise', [0.1, -0.1, 0.0], 'must be >= 0'),
    ('odom_noise', [0.1, 0.1], 'must have 3 values (got 2)'),
    ('odom_noise', [float('inf'), 0.0, 0.0], 'must be finite numbers'),
    ('max_linear_accel', -1.0, 'must be in 0 .. 1e+06 (got -1)'),
    ('max_angular_accel', float('nan'), 'must be a finite number (got nan)'),
    ('max_wheel_accel', float('inf'), 'must be a finite number (got inf)'),
    ('wheel_noise', -0.5, 'must be in 0 .. 1000 (got -0.5)'),
])
def test_bad_realism_values_refused(make_node, context, name, value, reason):
    """Start-up: one line naming the parameter; run time: refused, the old value kept."""
    with pytest.raises(ParameterError, match=f"parameter '{name}'") as error:
        SimulatorNode(context=context, parameter_overrides=[Parameter(name, value=value)])
    assert reason in str(error.value) and '\n' not in str(error.value)
    node = make_node(SimulatorNode)
    old = node.get_parameter(name).value
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    ranged = node.describe_parameter(name).floating_point_range
    assert ('out of range' if ranged else reason) in result.reason
    assert node.get_parameter(name).value == old
    assert not node.plant.config.realistic


def test_noise_switched_on_at_run_time(make_node, probe, executor):
    """odom_noise set on a running simulator: ground_truth appears, odometry starts drifting."""
    node = make_node(SimulatorNode, cmd_timeout=0.0)
    assert node.set_parameters([Parameter('odom_noise', value=NOISE)])[0].successful
    assert node.plant.noisy
    truth = []
    probe.create_subscription(Odometry, 'ground_truth', truth.append, 10)
    assert spin_until(executor, lambda: truth)
