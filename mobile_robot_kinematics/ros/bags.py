"""
rosbag2 bags written with the ``rosbags`` library: MCAP storage, metadata version 9.

MCAP because it is Jazzy's default storage (``ros2 bag record`` writes it, Foxglove opens it
directly, one file); version 9 is the metadata Jazzy writes, with each topic's RIHS01 type
hash. rosbags carries the Jazzy message definitions itself, so a bag of /tf is written and read
without tf2_msgs (not on PyPI). Messages are CDR bytes; ``canonical`` writes them as rosbags
serializes them (padding zero), so the same messages give the same bag byte for byte (rclpy's
serializer leaves padding bytes uninitialised).
"""

import os

QOS_DEFAULT = 'reliable'


class BagError(ValueError):
    """A bag that cannot be written: the message says which and why."""


def _typestore():
    from rosbags.typesys import get_typestore, Stores
    return get_typestore(Stores.ROS2_JAZZY)


_STORE = []


def typestore():
    """Return the rosbags type store of ROS 2 Jazzy (made once)."""
    if not _STORE:
        _STORE.append(_typestore())
    return _STORE[0]


def type_name(msg_type):
    """Return 'pkg/msg/Name' of an rclpy message class."""
    package = msg_type.__module__.split('.')[0]
    return f'{package}/msg/{msg_type.__name__}'


def check_output(path):
    """Return why a bag cannot be written at ``path`` (it exists, or cannot be made), or None."""
    path = os.path.abspath(path)
    if os.path.exists(path):
        return f'{path} exists already: a bag is written to a new directory'
    try:  # the one test that holds for root too: make it (and take it away again)
        os.mkdir(path)
        os.rmdir(path)
    except OSError as error:
        return f'cannot create {path}: {error.strerror}'
    return None


class Bag:
    """A rosbag2 bag being written; ``close`` writes metadata.yaml (also on ``with`` exit)."""

    def __init__(self, path, canonical=False):
        """Create the bag directory ``path`` (which must not exist); BagError if it cannot."""
        from rosbags.rosbag2 import StoragePlugin, Writer
        why = check_output(path)
        if why:
            raise BagError(why)
        self.path, self._canonical = os.path.abspath(path), canonical
        self._store = typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {}
        self.counts = {}

    def add_topic(self, topic, msgtype):
        """Declare a topic of type 'pkg/msg/Name'; BagError for a type rosbags does not know."""
        if topic in self._connections:
            return self._connections[topic]
        if msgtype not in self._store.types:
            raise BagError(f'{topic}: unknown message type {msgtype!r} (not a ROS 2 Jazzy '
                           'type rosbags knows)')
        connection = self._writer.add_connection(topic, msgtype, typestore=self._store,
                                                 serialization_format='cdr')
        self._connections[topic] = connection
        self.counts[topic] = 0
        return connection

    def write(self, topic, msgtype, stamp_ns, data):
        """Write one message's CDR bytes on topic at stamp_ns (its receive or simulated time)."""
        connection = self._connections.get(topic) or self.add_topic(topic, msgtype)
        if self._canonical:
            data = self._store.serialize_cdr(self._store.deserialize_cdr(data, msgtype), msgtype)
        self._writer.write(connection, int(stamp_ns), bytes(data))
        self.counts[topic] += 1

    def write_message(self, topic, message, stamp_ns):
        """Write a rosbags message object (see ``typestore``) on topic at stamp_ns."""
        msgtype = message.__msgtype__
        self.write(topic, msgtype, stamp_ns, self._store.serialize_cdr(message, msgtype))

    def close(self):
        """Finish the bag: the storage closed, metadata.yaml written."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self):
        """Return the bag."""
        return self

    def __exit__(self, *exc):
        """Close the bag."""
        self.close()


def read(path):
    """Return [(topic, msgtype, stamp ns, CDR bytes)] of a bag, in the order written."""
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        return [(c.topic, c.msgtype, stamp, bytes(data))
                for c, stamp, data in reader.messages()]


def write_run(path, t, eta, zeta, odom_frame_id='odom', base_frame_id='base_link'):
    """
    Write an offline run as a bag: /odom, /tf, /cmd_vel and /clock at each time of t (s).

    Odometry and Twist are the bytes the simulator publishes (``conversions.CdrWriter``).
    """
    from mobile_robot_kinematics.ros.conversions import CdrWriter
    store = typestore()
    types = store.types
    Time = types['builtin_interfaces/msg/Time']
    odometry = CdrWriter('odometry', odom_frame_id, base_frame_id)
    twist = CdrWriter('twist')
    with Bag(path) as bag:
        for k, time_s in enumerate(t.tolist()):
            stamp_ns = int(round(time_s * 1e9))
            stamp = Time(sec=stamp_ns // 10 ** 9, nanosec=stamp_ns % 10 ** 9)
            x, y, psi = eta[k].tolist()
            z = zeta[min(k, len(zeta) - 1)].tolist()
            bag.write('/odom', 'nav_msgs/msg/Odometry', stamp_ns,
                      odometry.message(z, (x, y, psi), stamp_ns))
            bag.write_message('/tf', tf_message(stamp, (x, y, psi), odom_frame_id,
                                                base_frame_id), stamp_ns)
            bag.write('/cmd_vel', 'geometry_msgs/msg/Twist', stamp_ns, twist.message(z))
            bag.write_message('/clock', types['rosgraph_msgs/msg/Clock'](clock=stamp), stamp_ns)
        return dict(bag.counts)


def tf_message(stamp, eta, parent, child):
    """Return a rosbags tf2_msgs/TFMessage of one transform parent -> child at pose eta."""
    from mobile_robot_kinematics.ros.conversions import yaw_xyzw
    types = typestore().types
    x, y, psi = eta
    header = types['std_msgs/msg/Header'](stamp=stamp, frame_id=parent)
    qx, qy, qz, qw = yaw_xyzw(psi)
    rotation = types['geometry_msgs/msg/Quaternion'](x=qx, y=qy, z=qz, w=qw)
    transform = types['geometry_msgs/msg/Transform'](
        translation=types['geometry_msgs/msg/Vector3'](x=x, y=y, z=0.0), rotation=rotation)
    stamped = types['geometry_msgs/msg/TransformStamped'](header=header, child_frame_id=child,
                                                          transform=transform)
    return types['tf2_msgs/msg/TFMessage'](transforms=[stamped])
