"""The serialized odom and cmd_vel messages: what rclpy's serializer writes, field for field."""

import math
import struct

from geometry_msgs.msg import Twist, TwistStamped
from mobile_robot_kinematics.ros import cdr, conversions
from mobile_robot_kinematics.ros.cdr import CdrWriter
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message


FRAMES = [('', ''), ('odom', 'base_link'), ('robot_7/odom', 'robot_7/base_link'),
          ('a', 'bc'), ('abc', 'abcdefg'), ('abcdefgh', 'x')]  # every alignment of the strings


def same(data, msg):
    """Return True when data is msg serialized: same length, same fields, padding zero."""
    reference = serialize_message(msg)  # its padding bytes are whatever was in memory
    return len(data) == len(reference) and deserialize_message(data, type(msg)) == msg and \
        deserialize_message(reference, type(msg)) == msg and data == bytes(
            a if a == b else 0 for a, b in zip(reference, data))


@pytest.mark.parametrize('frame_id, child_frame_id', FRAMES)
def test_odometry_written_as_rclpy_serializes_it(frame_id, child_frame_id):
    """Pose, twist, stamp and covariances: what serialize_message writes, and read back."""
    rng = np.random.default_rng(len(frame_id + child_frame_id))
    writer = CdrWriter('odometry', frame_id, child_frame_id)
    for k in range(20):
        eta, zeta = rng.normal(size=3) * 10, rng.normal(size=3)
        pose_cov, twist_cov = rng.normal(size=36), rng.normal(size=36)
        stamp_ns = int(rng.integers(0, 2**31 * 10**9))
        msg = conversions.make_odometry(eta, zeta, conversions.ns_to_stamp(stamp_ns), frame_id,
                                        child_frame_id, pose_cov, twist_cov)
        writer.covariances(pose_cov, twist_cov)
        data = writer.message(zeta, eta, stamp_ns)
        assert same(data, msg), k
        eta_back, zeta_back, stamp_back = cdr.odometry_from_cdr(data)
        assert stamp_back == stamp_ns and zeta_back == tuple(zeta)
        assert eta_back[:2] == tuple(eta[:2])
        assert eta_back[2] == pytest.approx(math.remainder(eta[2], 2 * math.pi), abs=1e-12)
        assert cdr.odometry_from_cdr(serialize_message(msg)) == (
            (*conversions.odometry_to_state(msg)[0],), conversions.odometry_to_state(msg)[1],
            stamp_ns)


def test_a_negative_stamp_reads_as_none():
    """A stamp before 0 (as stamp_to_ns) is None, whatever the frames."""
    msg = conversions.make_odometry((1.0, 2.0, 0.5), (0.1, 0.0, 0.2), None, 'odom', 'base')
    msg.header.stamp.sec = -3
    assert cdr.odometry_from_cdr(serialize_message(msg))[2] is None


@pytest.mark.parametrize('frame_id', ['', 'base_link', 'robot_12/base_link'])
def test_twist_and_twist_stamped(frame_id):
    """cmd_vel both ways: written as rclpy writes it, read back as twist_to_zeta reads it."""
    zeta = (0.5, -0.25, 1e308)
    assert same(CdrWriter('twist').message(zeta, stamp_ns=5), conversions.zeta_to_twist(zeta))
    stamped = conversions.make_command(zeta, True, conversions.ns_to_stamp(12 * 10**9 + 5),
                                       frame_id)
    data = CdrWriter('twist_stamped', frame_id).message(zeta, stamp_ns=12 * 10**9 + 5)
    assert same(data, stamped)
    assert cdr.twist_from_cdr(data, stamped=True) == (zeta, 12 * 10**9 + 5)
    twist = Twist()
    twist.linear.x, twist.angular.z, twist.linear.z = math.nan, -math.inf, 7.0
    u, v, r = cdr.twist_from_cdr(serialize_message(twist))[0]
    assert math.isnan(u) and v == 0.0 and r == -math.inf
    assert cdr.twist_from_cdr(serialize_message(TwistStamped()), True) == (
        (0.0, 0.0, 0.0), 0)


def test_big_endian_is_read_too():
    """The encapsulation header says the byte order; a big-endian Twist reads the same."""
    data = b'\x00\x00\x00\x00' + struct.pack('>6d', 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert cdr.twist_from_cdr(data) == ((1.0, 2.0, 6.0), None)


def test_xcdr2_is_read_through_rclpy():
    """Another encapsulation (XCDR2: 8-byte values aligned to 4) is not misread as CDR."""
    msg = conversions.make_odometry((1.0, -2.0, 0.5), (0.25, 0.0, -0.5),
                                    conversions.ns_to_stamp(7 * 10**9 + 3), 'odom', 'base_link')
    plain = serialize_message(msg)
    # 'base_link' ends at payload byte 34: CDR pads the pose to 40, XCDR2 to 36.
    xcdr2 = b'\x00\x07\x00\x00' + plain[4:40] + plain[44:]
    assert deserialize_message(xcdr2, type(msg)) == msg
    eta, zeta, stamp = cdr.odometry_from_cdr(xcdr2)
    assert eta == pytest.approx((1.0, -2.0, 0.5), abs=1e-12) and zeta == (0.25, 0.0, -0.5)
    assert stamp == 7 * 10**9 + 3
    twist = b'\x00\x07\x00\x00' + serialize_message(conversions.zeta_to_twist(zeta))[4:]
    assert cdr.twist_from_cdr(twist) == (zeta, None)


def test_a_batch_writes_the_bytes_of_each_robots_writer():
    """OdometryBatch: every row's message is the single writer's, frames of any length."""
    names = ['robot_0', 'robot_10', 'r', 'robot_100', 'robot_1']
    writers = [CdrWriter('odometry', f'{n}/odom', f'{n}/base_link') for n in names]
    writers[2].covariances([float(k) for k in range(36)], [0.5] * 36)
    batch = cdr.OdometryBatch(writers)
    rng = np.random.default_rng(5)
    for stamp in (0, 123_456_789_012, 10 ** 9):
        eta, zeta = rng.normal(size=(5, 3)) * 10, rng.normal(size=(5, 3))
        got = dict(batch.messages(eta, zeta, stamp))
        assert sorted(got) == list(range(5))
        for row, writer in enumerate(writers):
            assert got[row] == writer.message(zeta[row].tolist(), eta[row].tolist(), stamp)


@pytest.mark.parametrize('parent, child', FRAMES)
def test_a_transform_batch_writes_what_rclpy_serializes(parent, child):
    """Each robot's TransformStamped as serialize_message writes it (padding zero), one fill."""
    eta = np.array([[1.5, -2.25, 0.3], [0.0, 0.0, -math.pi], [1e3, 7.0, 3.1]])
    stamp_ns = 123_456_789_012
    batch = cdr.TransformBatch([(parent, child)], len(eta), sequence=False)
    for round_ in range(2):  # the array is filled again each tick
        got = batch.messages([eta + round_], stamp_ns + round_)
        assert len(got) == len(eta)
        for row, data in enumerate(got):
            assert same(data, conversions.make_transform(
                (eta + round_)[row].tolist(), conversions.ns_to_stamp(stamp_ns + round_),
                parent, child)), (row, round_)


@pytest.mark.parametrize('parent, child', FRAMES)
def test_a_transform_batch_lays_out_a_sequence(parent, child):
    """With the count: a TFMessage's bytes, each transform aligned from the count on."""
    frames = [(parent, child), ('map', parent)]
    poses = ([1.0, 2.0, 0.5], [-3.0, 4.0, -0.25])
    (data,) = cdr.TransformBatch(frames, 1).messages([np.array([p]) for p in poses],
                                                     7_000_000_001)
    assert data[:4] == cdr.CDR_LE and struct.unpack_from('<I', data, 4) == (2,)
    at = 8
    for (frame, child_frame), eta in zip(frames, poses):
        alone = conversions.make_transform(eta, conversions.ns_to_stamp(7_000_000_001), frame,
                                           child_frame)
        assert struct.unpack_from('<iI', data, at) == (7, 1)
        at += 8
        for name in (frame, child_frame):
            at += -(at - 4) % 4
            size, = struct.unpack_from('<I', data, at)
            assert data[at + 4:at + 4 + size] == name.encode() + b'\0'
            at += 4 + size
        at += -(at - 4) % 8
        t, q = alone.transform.translation, alone.transform.rotation
        assert struct.unpack_from('<7d', data, at) == (t.x, t.y, t.z, q.x, q.y, q.z, q.w)
        at += 56
    assert at == len(data)
