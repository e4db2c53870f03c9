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
        self._writer.storage.bio.flush()  # the MCAP header on disk before the first message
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

    def flush(self):
        """
        Write the messages written since the last flush as one MCAP chunk, onto the file now.

        A recorder that is killed then loses only what came after: the file reads as records
        up to there (mcap's StreamReader, ``mcap recover``), as rosbag2's unchunked MCAP does.
        Returns whether there was anything to write.
        """
        storage = self._writer.storage if self._writer is not None else None
        if storage is None or not storage.chunk.msgs:
            return False
        storage.close_chunk()
        storage.bio.flush()
        return True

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


def write_run(path, t, eta, zeta, odom_frame_id='odom', base_frame_id='base_link', grid=None):
    """
    Write an offline run as a bag: /odom, /tf, /cmd_vel and /clock at each time of t (s).

    Odometry and Twist are the bytes the simulator publishes (``cdr.CdrWriter``). With
    ``grid`` (a core.maps.GridMap) also /map once and /scan every scan_publish_dur, cast at
    once for every scan of the run by the simulator's own model (``core.sensors``, the
    parameter rows' defaults).
    """
    from mobile_robot_kinematics.ros.cdr import CdrWriter
    store = typestore()
    types = store.types
    Time = types['builtin_interfaces/msg/Time']
    odometry = CdrWriter('odometry', odom_frame_id, base_frame_id)
    twist = CdrWriter('twist')
    from mobile_robot_kinematics.core.parameters import simulator_defaults
    from mobile_robot_kinematics.core.sensors import ScanModel
    defaults = simulator_defaults()  # the simulator's own scan, from the parameter rows
    model = ScanModel.from_config(defaults)
    scans = _scans(grid, t, eta, model) if grid is not None else {}
    with Bag(path) as bag:
        if grid is not None:
            bag.write_message('/map', _grid_message(grid, odom_frame_id), 0)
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
            if k in scans:
                bag.write_message('/scan', _scan_message(stamp, scans[k], model, defaults),
                                  stamp_ns)
        return dict(bag.counts)


def _scans(grid, t, eta, model):
    """Return {sample index: float32 ranges} of a scan of ``model`` every period along a run."""
    import numpy as np
    from mobile_robot_kinematics.core.scan import cast_grid
    stamps = np.round(np.asarray(t) * 1e9).astype(np.int64)
    due = np.nonzero(stamps % model.period_ns == 0)[0]
    poses = np.asarray(eta)[due]
    ranges = cast_grid(grid, poses[:, 0], poses[:, 1], (poses[:, 2], model.beams),
                       model.range_max)
    return dict(zip(due.tolist(), model.finish(ranges)))


def _scan_message(stamp, ranges, model, config):
    """Return a rosbags sensor_msgs/LaserScan of one scan (the simulator's fields)."""
    import numpy as np
    types = typestore().types
    header = types['std_msgs/msg/Header'](stamp=stamp, frame_id=config.scan_frame_id)
    beams = model.beams
    return types['sensor_msgs/msg/LaserScan'](
        header=header, angle_min=float(beams[0]), angle_max=float(beams[-1]),
        angle_increment=model.angle_increment, time_increment=0.0,
        scan_time=config.scan_publish_dur, range_min=model.range_min,
        range_max=model.range_max, ranges=np.asarray(ranges, np.float32),
        intensities=np.zeros(0, np.float32))


def _grid_message(grid, frame_id):
    """Return a rosbags nav_msgs/OccupancyGrid of a map (in the frame the run is in)."""
    from mobile_robot_kinematics.ros.conversions import yaw_xyzw
    types = typestore().types
    time = types['builtin_interfaces/msg/Time'](sec=0, nanosec=0)
    qx, qy, qz, qw = yaw_xyzw(grid.origin[2])
    origin = types['geometry_msgs/msg/Pose'](
        position=types['geometry_msgs/msg/Point'](x=grid.origin[0], y=grid.origin[1], z=0.0),
        orientation=types['geometry_msgs/msg/Quaternion'](x=qx, y=qy, z=qz, w=qw))
    info = types['nav_msgs/msg/MapMetaData'](map_load_time=time, resolution=grid.resolution,
                                             width=grid.width, height=grid.height,
                                             origin=origin)
    return types['nav_msgs/msg/OccupancyGrid'](
        header=types['std_msgs/msg/Header'](stamp=time, frame_id=frame_id), info=info,
        data=grid.data.ravel().copy())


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
