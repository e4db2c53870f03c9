"""Messages <-> arrays: quaternions, Odometry, the odom -> base_link transform, paths, stamps."""

import math

from builtin_interfaces.msg import Time as TimeMsg
from mobile_robot_kinematics.ros.conversions import (
    diagonal_covariance, make_command, make_joint_state, make_odometry, make_path,
    make_transform, odometry_to_state, path_to_arrays, quaternion_to_yaw, stamp_to_ns,
    yaw_to_quaternion)
import numpy as np
import pytest


@pytest.mark.parametrize('psi', [0.0, 0.3, -2.0, math.pi, -math.pi + 1e-9, 3.0])
def test_yaw_quaternion_round_trip(psi):
    """A planar quaternion is (0, 0, sin(psi/2), cos(psi/2)) and gives psi back (wrapped)."""
    q = yaw_to_quaternion(psi)
    assert (q.x, q.y) == (0.0, 0.0)
    assert math.hypot(q.z, q.w) == pytest.approx(1.0)
    assert math.remainder(quaternion_to_yaw(q) - psi, 2 * math.pi) == pytest.approx(0, abs=1e-12)


def test_odometry_fields_and_round_trip():
    """Pose in the header frame, twist in the child frame, covariance on the diagonal."""
    stamp = TimeMsg(sec=12, nanosec=5)
    cov = diagonal_covariance([1, 2, 3, 4, 5, 6])
    msg = make_odometry((1.0, -2.0, 0.5), (0.3, 0.1, -0.2), stamp, 'odom', 'base_link', cov,
                        cov)
    assert msg.header.frame_id == 'odom' and msg.child_frame_id == 'base_link'
    assert msg.header.stamp == stamp
    eta, zeta = odometry_to_state(msg)
    np.testing.assert_allclose(eta, (1.0, -2.0, 0.5))
    np.testing.assert_allclose(zeta, (0.3, 0.1, -0.2))
    assert list(msg.pose.covariance[::7]) == [1, 2, 3, 4, 5, 6]
    assert sum(msg.twist.covariance) == 21


def test_transform_is_the_pose():
    """The odom -> base_link TransformStamped carries the pose: translation and yaw."""
    tf = make_transform((1.5, 2.5, -1.0), TimeMsg(sec=3), 'odom', 'base_link')
    assert tf.header.frame_id == 'odom' and tf.child_frame_id == 'base_link'
    assert (tf.transform.translation.x, tf.transform.translation.y,
            tf.transform.translation.z) == (1.5, 2.5, 0.0)
    assert quaternion_to_yaw(tf.transform.rotation) == pytest.approx(-1.0)


def test_path_round_trip_and_bad_stamps():
    """make_path and path_to_arrays invert each other; a negative stamp becomes NaN."""
    eta = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 1.0], [2.0, 0.0, -1.0]])
    msg = make_path(eta, TimeMsg(sec=7), 'odom')
    stamps, back = path_to_arrays(msg)
    np.testing.assert_allclose(back, eta, atol=1e-12)
    np.testing.assert_allclose(stamps, 7.0)
    msg.poses[1].header.stamp = TimeMsg(sec=-1)
    assert math.isnan(path_to_arrays(msg)[0][1])
    assert stamp_to_ns(TimeMsg(sec=2, nanosec=3)) == 2_000_000_003
    assert stamp_to_ns(TimeMsg(sec=-2)) is None


def test_commands_and_joint_states():
    """Twist or TwistStamped by flag; JointState carries names, angles, speeds."""
    twist = make_command((0.1, 0.2, 0.3), stamped=False)
    assert (twist.linear.x, twist.linear.y, twist.angular.z) == (0.1, 0.2, 0.3)
    stamped = make_command((0.1, 0.2, 0.3), stamped=True, stamp=TimeMsg(sec=1),
                           frame_id='base_link')
    assert stamped.header.frame_id == 'base_link' and stamped.twist.angular.z == 0.3
    joints = make_joint_state(['a', 'b'], [1.0, 2.0], [0.5, -0.5], TimeMsg(sec=4))
    assert joints.name == ['a', 'b'] and list(joints.velocity) == [0.5, -0.5]
