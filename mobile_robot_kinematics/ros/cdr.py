"""
The serialized odom and cmd_vel messages, read and written as bytes (a hand-written CDR codec).

rclpy builds a tree of some twenty Python objects for each Odometry it takes or sends; these
are bytes (rclpy publishes bytes as they are; a raw subscription hands them over). CDR as the
rmw sends it: a 4-byte encapsulation header (byte 1: 1 little-endian, 0 big-endian), then every
field aligned to its own size counted from the end of that header. Any other encapsulation
(XCDR2, which another DDS may send) is read by rclpy's deserializer instead.
"""

import math
import struct

from geometry_msgs.msg import Twist, TwistStamped
from mobile_robot_kinematics.ros.conversions import odometry_to_state, stamp_to_ns, twist_to_zeta
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.serialization import deserialize_message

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


class TransformBatch:
    """
    Many robots' serialized TFMessages of one layout, in one numpy fill a tick.

    Each message holds one TransformStamped per (parent, child) pair j of ``frames``; the bytes
    are laid out once by CDR's rules (padding zero, as ``CdrWriter``'s), and every robot's
    message is a row of one array whose stamps, x, y, qz and qw are written at once; the
    quaternion by ``math``, as the single path, so the bytes are those rclpy would write.
    ``sequence=False`` lays out one TransformStamped alone (its bytes without the count).
    """

    def __init__(self, frames, count, sequence=True):
        """Lay out ``count`` messages of the transforms ``frames`` [(parent, child)]."""
        body, fields = bytearray(), {}

        def align(size):
            body.extend(bytes(-len(body) % size))
        if sequence:
            body += struct.pack('<I', len(frames))
        for j, (parent, child) in enumerate(frames):
            align(4)
            fields[f'sec{j}'], fields[f'nanosec{j}'] = ('<i4', len(body)), ('<u4', len(body) + 4)
            body += bytes(8)
            for name in (parent, child):
                align(4)
                text = name.encode() + b'\0'
                body += struct.pack('<I', len(text)) + text
            align(8)
            at = len(body)
            for k, name in enumerate(('x', 'y', None, None, None, 'qz', 'qw')):
                if name:
                    fields[f'{name}{j}'] = ('<f8', at + 8 * k)
            body += bytes(56)
        data = CDR_LE + bytes(body)
        self.size = len(data)
        dtype = np.dtype({'names': list(fields), 'formats': [f for f, _ in fields.values()],
                          'offsets': [4 + o for _, o in fields.values()],
                          'itemsize': self.size})
        self._raw = np.tile(np.frombuffer(data, np.uint8), count)
        self._records = self._raw.view(dtype)

    def messages(self, poses, stamp_ns):
        """Return each robot's bytes; ``poses``: one (N, 3) array of (x, y, yaw) per pair."""
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        records = self._records
        for j, eta in enumerate(poses):
            records[f'sec{j}'], records[f'nanosec{j}'] = sec, nanosec
            records[f'x{j}'], records[f'y{j}'] = eta[:, 0], eta[:, 1]
            halves = (0.5 * np.asarray(eta)[:, 2]).tolist()
            records[f'qz{j}'] = [math.sin(h) for h in halves]
            records[f'qw{j}'] = [math.cos(h) for h in halves]
        data, size = self._raw.tobytes(), self.size
        return [data[k * size:(k + 1) * size] for k in range(len(records))]
