"""
Conversions between ROS 2 messages and the core's tuples and arrays.

This is the one module that knows both the messages and the arrays.

Twist: linear.x = u, linear.y = v, angular.z = r. Odometry: pose = eta in the header frame,
twist = zeta in the child (base) frame, as nav_msgs/Odometry defines it. Headings are planar:
the quaternion (0, 0, sin(psi / 2), cos(psi / 2)).
"""

import math
import struct

from builtin_interfaces.msg import Time
from geometry_msgs.msg import (
    PoseStamped, Quaternion, TransformStamped, Twist, TwistStamped, Vector3, Vector3Stamped)
from mobile_robot_kinematics.core.kinematics import xyzw_yaw, yaw_xyzw
from mobile_robot_kinematics.core.trajectories import SampledTrajectory, times_by_arc_length
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.serialization import deserialize_message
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


# Serialized messages of the per-tick topics (odom, cmd_vel), read and written with struct: rclpy
# builds a tree of some twenty Python objects for each Odometry it takes or sends, these are bytes
# (rclpy publishes bytes as they are; a raw subscription hands them over). CDR as the rmw sends
# it: a 4-byte encapsulation header (byte 1: 1 little-endian, 0 big-endian), then every field
# aligned to its own size counted from the end of that header. Any other encapsulation (XCDR2,
# which another DDS may send) is read by rclpy's deserializer instead.

CDR_LE = b'\x00\x01\x00\x00'
_POSE = struct.Struct('<7d')    # position x, y, z; orientation x, y, z, w
_TWIST = struct.Struct('<6d')   # linear x, y, z; angular x, y, z
_COVARIANCE = struct.Struct('<36d')


def _order(data):
    return '<' if data[1] & 1 else '>'


def _after_string(data, offset, order):
    """Return the payload offset after the CDR string whose length is at offset (aligned 4)."""
    offset += -offset % 4
    return offset + 4 + struct.unpack_from(order + 'I', data, 4 + offset)[0]


def _stamp(sec, nanosec):
    return sec * 1_000_000_000 + nanosec if sec >= 0 and nanosec < 1_000_000_000 else None


def odometry_from_cdr(data):
    """Return (eta, zeta, stamp ns or None) of a serialized nav_msgs/Odometry."""
    if data[0] or data[1] > 1:  # not plain CDR
        msg = deserialize_message(data, Odometry)
        return (*odometry_to_state(msg), stamp_to_ns(msg.header.stamp))
    order = _order(data)
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    offset = _after_string(data, _after_string(data, 8, order), order)  # the two frame ids
    offset += -offset % 8
    x, y, _, qx, qy, qz, qw = struct.unpack_from(order + '7d', data, 4 + offset)
    u, v, _, _, _, r = struct.unpack_from(order + '6d', data, 4 + offset + 344)
    psi = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return (x, y, psi), (u, v, r), _stamp(sec, nanosec)


def twist_from_cdr(data, stamped=False):
    """Return (zeta, stamp ns or None) of a serialized Twist, or TwistStamped when stamped."""
    if data[0] or data[1] > 1:  # not plain CDR
        msg = deserialize_message(data, TwistStamped if stamped else Twist)
        return twist_to_zeta(msg.twist if stamped else msg), (
            stamp_to_ns(msg.header.stamp) if stamped else None)
    order, offset, stamp = _order(data), 0, None
    if stamped:
        stamp = _stamp(*struct.unpack_from(order + 'iI', data, 4))
        offset = _after_string(data, 8, order)
        offset += -offset % 8
    u, v, _, _, _, r = struct.unpack_from(order + '6d', data, 4 + offset)
    return (u, v, r), stamp


def _header(frame_id):
    """Return the CDR payload of a std_msgs/Header with a zero stamp."""
    name = frame_id.encode() + b'\x00'
    return struct.pack('<iII', 0, 0, len(name)) + name


def _aligned(payload, size):
    return payload + bytes(-len(payload) % size)


class CdrWriter:
    """Serialized Odometry (frame pair) or Twist / TwistStamped (frame) messages from arrays."""

    def __init__(self, kind, frame_id='', child_frame_id=''):
        """Lay out the message once: kind 'odometry', 'twist' or 'twist_stamped'."""
        self.kind = kind
        payload = b''
        if kind != 'twist':
            payload = _header(frame_id)
        if kind == 'odometry':
            name = child_frame_id.encode() + b'\x00'
            payload = _aligned(payload, 4) + struct.pack('<I', len(name)) + name
        self._at = 4 + len(_aligned(payload, 8))
        size = _POSE.size + 2 * _COVARIANCE.size + _TWIST.size if kind == 'odometry' else \
            _TWIST.size
        self._buffer = bytearray(CDR_LE + _aligned(payload, 8) + bytes(size))

    def covariances(self, pose_covariance, twist_covariance):
        """Set the next messages' pose and twist covariances, 36 numbers each (odometry)."""
        at = self._at + _POSE.size
        _COVARIANCE.pack_into(self._buffer, at, *map(float, pose_covariance))
        _COVARIANCE.pack_into(self._buffer, at + _COVARIANCE.size + _TWIST.size,
                              *map(float, twist_covariance))

    @property
    def layout(self):
        """Return (the message's bytes as they stand, offset of its pose) for OdometryBatch."""
        return bytes(self._buffer), self._at

    def message(self, zeta, eta=None, stamp_ns=None):
        """Return the bytes of the message carrying zeta (and eta), stamped stamp_ns (>= 0)."""
        buffer, at = self._buffer, self._at
        if stamp_ns is not None and self.kind != 'twist':  # a Twist has no header
            struct.pack_into('<iI', buffer, 4, *divmod(stamp_ns, 1_000_000_000))
        if eta is not None:
            half = 0.5 * eta[2]
            _POSE.pack_into(buffer, at, float(eta[0]), float(eta[1]), 0.0, 0.0, 0.0,
                            math.sin(half), math.cos(half))
            at += _POSE.size + _COVARIANCE.size
        _TWIST.pack_into(buffer, at, float(zeta[0]), float(zeta[1]), 0.0, 0.0, 0.0,
                         float(zeta[2]))
        return bytes(buffer)


class OdometryBatch:
    """
    The serialized Odometry of many robots in one numpy fill a tick (``CdrWriter``'s bytes).

    Made from the robots' writers (their frames and covariances as they stand); the messages
    of one layout (frame names of one length) are the rows of one array whose stamp, pose and
    twist fields are written at once; each robot's message is then a slice of its bytes. The
    quaternion is computed by ``math`` as the single writer does, so the bytes are the same.
    """

    def __init__(self, writers):
        """Lay out the messages of ``writers`` (one per robot, in row order)."""
        by_layout = {}
        for row, writer in enumerate(writers):
            data, at = writer.layout
            by_layout.setdefault((len(data), at), []).append((row, data))
        self._classes = []
        for (size, at), members in by_layout.items():
            twist = at + _POSE.size + _COVARIANCE.size
            fields = {'sec': ('<i4', 4), 'nanosec': ('<u4', 8), 'x': ('<f8', at),
                      'y': ('<f8', at + 8), 'qz': ('<f8', at + 40), 'qw': ('<f8', at + 48),
                      'u': ('<f8', twist), 'v': ('<f8', twist + 8), 'r': ('<f8', twist + 40)}
            dtype = np.dtype({'names': list(fields), 'formats': [f for f, _ in fields.values()],
                              'offsets': [o for _, o in fields.values()], 'itemsize': size})
            raw = np.frombuffer(b''.join(data for _, data in members), np.uint8).copy()
            rows = np.array([row for row, _ in members])
            self._classes.append((rows, raw, raw.view(dtype), size))

    def messages(self, eta, zeta, stamp_ns):
        """Return [(row, bytes)] of every robot's Odometry: eta, zeta (N, 3), stamped stamp_ns."""
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        out = []
        for rows, raw, records, size in self._classes:
            pose, twist = eta[rows], zeta[rows]
            records['sec'], records['nanosec'] = sec, nanosec
            records['x'], records['y'] = pose[:, 0], pose[:, 1]
            halves = (0.5 * pose[:, 2]).tolist()
            records['qz'] = [math.sin(h) for h in halves]
            records['qw'] = [math.cos(h) for h in halves]
            records['u'], records['v'], records['r'] = twist[:, 0], twist[:, 1], twist[:, 2]
            data = raw.tobytes()
            out += [(row, data[k * size:(k + 1) * size]) for k, row in enumerate(rows.tolist())]
        return out
