"""
Conversions between ROS 2 messages and the core's tuples and arrays.

This is the one module that knows both the message objects and the arrays; ``cdr`` knows the
serialized bytes of the per-tick topics (odom, cmd_vel) and the arrays.

Twist: linear.x = u, linear.y = v, angular.z = r. Odometry: pose = eta in the header frame,
twist = zeta in the child (base) frame, as nav_msgs/Odometry defines it. Headings are planar:
the quaternion (0, 0, sin(psi / 2), cos(psi / 2)).
"""

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import (
    PoseStamped, Quaternion, TransformStamped, Twist, TwistStamped, Vector3, Vector3Stamped)
from mobile_robot_kinematics.core.kinematics import xyzw_yaw, yaw_xyzw
from mobile_robot_kinematics.core.trajectories import SampledTrajectory, times_by_arc_length
from nav_msgs.msg import Odometry, Path
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


def yaw_to_quaternion(psi):
    """Return the geometry_msgs/Quaternion of a rotation psi about z."""
    x, y, z, w = yaw_xyzw(psi)
    return Quaternion(x=x, y=y, z=z, w=w)


def quaternion_to_yaw(q):
    """Return the yaw of a quaternion (any roll and pitch are ignored)."""
    return xyzw_yaw(q.x, q.y, q.z, q.w)


def pose_to_eta(pose):
    """Return eta = (x, y, psi) of a geometry_msgs/Pose."""
    return (pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation))


def twist_to_zeta(twist):
    """Return zeta = (u, v, r) of a geometry_msgs/Twist (body frame)."""
    return (twist.linear.x, twist.linear.y, twist.angular.z)


def zeta_to_twist(zeta, twist=None):
    """Fill (or make) a geometry_msgs/Twist from zeta = (u, v, r)."""
    twist = Twist() if twist is None else twist
    twist.linear.x, twist.linear.y, twist.angular.z = (float(c) for c in zeta)
    return twist


def make_command(zeta, stamped, stamp=None, frame_id=''):
    """Return a Twist, or a TwistStamped with the given stamp and frame, carrying zeta."""
    if not stamped:
        return zeta_to_twist(zeta)
    msg = TwistStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    zeta_to_twist(zeta, msg.twist)
    return msg


def is_finite(values):
    """Return True when every number is finite."""
    return all(math.isfinite(value) for value in values)


def make_odometry(eta, zeta, stamp, frame_id, child_frame_id,
                  pose_covariance=None, twist_covariance=None):
    """
    Return nav_msgs/Odometry: pose eta in frame_id, twist zeta in child_frame_id.

    The covariances are 36-element row-major arrays (see ``diagonal_covariance``).
    """
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    fill_odometry(msg, eta, zeta, stamp)
    if pose_covariance is not None:
        msg.pose.covariance = pose_covariance
    if twist_covariance is not None:
        msg.twist.covariance = twist_covariance
    return msg


def fill_odometry(msg, eta, zeta, stamp):
    """Write eta, zeta and the stamp (unless None) into an Odometry: the per-tick refill."""
    if stamp is not None:
        msg.header.stamp = stamp
    pose, twist = msg.pose.pose, msg.twist.twist
    pose.position.x, pose.position.y = float(eta[0]), float(eta[1])
    pose.orientation.z, pose.orientation.w = math.sin(0.5 * eta[2]), math.cos(0.5 * eta[2])
    twist.linear.x, twist.linear.y = float(zeta[0]), float(zeta[1])
    twist.angular.z = float(zeta[2])


PLANAR = (0, 1, 5)  # x, y, yaw (or u, v, r) among the 6 rows of a pose or twist covariance


def planar_covariance(covariance, block, add):
    """Return the 36-element covariance with the (x, y, yaw) 3 x 3 ``block`` added or put in."""
    full = np.array(covariance, dtype=float).reshape(6, 6)
    index = np.ix_(PLANAR, PLANAR)
    full[index] = full[index] + block if add else block
    return full.reshape(36)


def diagonal_covariance(diagonal):
    """Return the 36-element row-major covariance with the given 6 variances on its diagonal."""
    covariance = np.zeros(36)
    covariance[::7] = diagonal
    return covariance


def odometry_to_state(msg):
    """Return (eta, zeta) of a nav_msgs/Odometry."""
    return pose_to_eta(msg.pose.pose), twist_to_zeta(msg.twist.twist)


def make_transform(eta, stamp, frame_id, child_frame_id):
    """Return the TransformStamped frame_id -> child_frame_id of the pose eta."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.transform.translation.x = float(eta[0])
    msg.transform.translation.y = float(eta[1])
    msg.transform.rotation = yaw_to_quaternion(eta[2])
    return msg


def ns_to_stamp(ns, stamp=None):
    """Fill (or make) a builtin_interfaces/Time with ``ns`` nanoseconds (>= 0)."""
    stamp = Time() if stamp is None else stamp
    stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
    return stamp


def stamp_to_ns(stamp):
    """Return a builtin_interfaces/Time in nanoseconds, or None for a negative or bad one."""
    if stamp.sec < 0 or not 0 <= stamp.nanosec < 1_000_000_000:
        return None
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def path_to_arrays(msg):
    """Return (stamps in seconds (N,), eta (N, 3)) of a nav_msgs/Path; a bad stamp is NaN."""
    ns = [stamp_to_ns(p.header.stamp) for p in msg.poses]
    stamps = np.array([math.nan if n is None else 1e-9 * n for n in ns], dtype=float)
    eta = np.array([pose_to_eta(p.pose) for p in msg.poses], dtype=float).reshape(-1, 3)
    return stamps, eta


def path_to_trajectory(msg, frame_id, path_speed):
    """
    Return (trajectory, None) of a nav_msgs/Path in frame_id, or (None, why it is refused).

    Stamps all zero: the poses are timed by arc length at ``path_speed`` (m/s).
    """
    frames = {msg.header.frame_id} | {p.header.frame_id for p in msg.poses}
    frames.discard('')
    if len(msg.poses) < 2:
        return None, f'it has {len(msg.poses)} poses (need at least 2)'
    if frames != {frame_id}:
        return None, f"its poses are in frame '{', '.join(sorted(frames))}', not '{frame_id}'"
    stamps, eta = path_to_arrays(msg)
    try:
        if not is_finite(eta.ravel()):
            raise ValueError('a pose is not finite')
        if np.all(stamps == 0.0):
            stamps, eta = times_by_arc_length(eta, path_speed)
        return SampledTrajectory(stamps, eta), None
    except ValueError as error:
        return None, str(error)


def make_path(eta, stamp, frame_id):
    """Return a nav_msgs/Path through the poses eta (N, 3), all stamped ``stamp``."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    poses = []
    for x, y, psi in np.asarray(eta, dtype=float).reshape(-1, 3):
        pose = PoseStamped(header=msg.header)
        pose.pose.position.x = float(x)
        pose.pose.position.y = float(y)
        pose.pose.orientation = yaw_to_quaternion(psi)
        poses.append(pose)
    msg.poses = poses
    return msg


def make_vector3_stamped(values, stamp, frame_id):
    """Return a Vector3Stamped carrying three numbers, e.g. a body-frame (x, y, yaw) error."""
    msg = Vector3Stamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.vector = Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))
    return msg


def make_joint_state(names, positions, velocities, stamp):
    """Return a sensor_msgs/JointState of the wheel joints (angles in rad, speeds in rad/s)."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = [float(p) for p in positions]
    msg.velocity = [float(v) for v in velocities]
    return msg


def make_wheel_command(omega):
    """Return a std_msgs/Float64MultiArray of wheel speeds in rad/s."""
    return Float64MultiArray(data=[float(w) for w in omega])
