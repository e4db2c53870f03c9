"""
The simulator's map I/O: the world loaded from a map, /map, every robot's scan and contacts.

``MapIO`` loads the ``world`` parameter (or follows ``map_topic``), publishes /map as
nav2_map_server does (reliable, transient local), and after each tick publishes the scans of
every robot due one (``scan_publish_dur`` of simulated time), cast in one pass per group by
``World.scans`` (the model: ``core.sensors``) and stamped with the tick's time. Contacts
(``core.contacts``, applied by the World) go out per robot on ``contact`` as std_msgs/String:
what the robot touched ('map' or a robot's name) when the contact starts, '' when a command
leads it away.
"""

from array import array
import math

from mobile_robot_kinematics.core import maps
from mobile_robot_kinematics.resources import load_prepared
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.callbacks import guarded
from mobile_robot_kinematics.ros.node_common import publisher, scoped
from mobile_robot_kinematics.ros.parameters import ParameterError
from nav_msgs.msg import OccupancyGrid
import numpy as np
from rclpy.qos import (DurabilityPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

MAP_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
CONTACT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def grid_message(grid, stamp, frame_id):
    """Return the OccupancyGrid of ``grid`` as map_server publishes it."""
    msg = OccupancyGrid()
    msg.header.stamp = msg.info.map_load_time = stamp
    msg.header.frame_id = frame_id
    msg.info.resolution = grid.resolution
    msg.info.width, msg.info.height = grid.width, grid.height
    x, y, yaw = grid.origin
    msg.info.origin.position.x, msg.info.origin.position.y = x, y
    msg.info.origin.orientation = conversions.yaw_to_quaternion(yaw)
    msg.data = array('b', grid.data.tobytes())
    return msg


def grid_from_message(msg):
    """
    Return the GridMap of an OccupancyGrid (cells of 65 or more stop beams and robots).

    MapError when width x height is not the number of cells sent, or is over the cell limit,
    or the resolution or origin is not a finite number (positive, for the resolution).
    """
    info, q = msg.info, msg.info.origin.orientation
    cells = info.width * info.height
    if cells != len(msg.data):
        raise maps.MapError('RESOURCE_PARSE_ERROR', f'width x height is {info.width} x '
                            f'{info.height} = {cells} cells, but {len(msg.data)} were sent')
    yaw = 2.0 * math.atan2(q.z, q.w)
    data = np.frombuffer(msg.data, dtype=np.int8)  # a view: the checks below come before a copy
    return maps.grid_from_cells(data.reshape(info.height, info.width), info.resolution,
                                (info.origin.position.x, info.origin.position.y, yaw),
                                name=msg.header.frame_id or 'map')


def scan_message(scanner, ranges, stamp, frame_id):
    """Return the LaserScan of one robot's ranges (a core.sensors.Scanner's model)."""
    model = scanner.model
    msg = LaserScan()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.angle_min = float(scanner.beams[0])
    msg.angle_max = float(scanner.beams[-1])
    msg.angle_increment = model.angle_increment
    msg.scan_time = scanner.config.scan_publish_dur
    msg.range_min, msg.range_max = model.range_min, model.range_max
    msg.ranges = array('f', ranges.tobytes())
    return msg


class MapIO:
    """The map, scans and contacts of a SimulatorNode (``node.map_io``)."""

    def __init__(self, node, world):
        """Load the ``world`` parameter (MapError: the node cannot start), or follow map_topic."""
        self._node, self._world, cfg = node, world, node.config
        self._map_pub = None
        self._scans, self._contacts = {}, {}  # entity: its scan, its contact publisher
        self.tap = None  # told of every message published (the kit's; SimulatorNode.set_tap)
        self.last_scans = {}  # entity name: (stamp ns, float32 ranges) of its latest scan
        if cfg.world:
            try:
                grid = load_prepared(cfg.world, '')
            except maps.MapError as error:
                raise ParameterError(f"parameter 'world': {error}") from None
            reply = world.load_world(grid, clear=False)  # the launched robots stay
            if not reply.ok:
                raise ParameterError(f"parameter 'world': {reply.message}")
            self.publish_map()
        elif cfg.map_topic:
            self._sub = node.create_subscription(OccupancyGrid, cfg.map_topic, guarded(
                node, self._on_map, cfg.map_topic), MAP_QOS)

    def _on_map(self, msg):
        try:
            reply = self._world.load_world(grid_from_message(msg), clear=False)
            why = None if reply.ok else reply.message
        except (maps.MapError, ValueError) as error:
            why = str(error)
        if why:
            self._node.get_logger().warning(f'refused the map on {self._node.config.map_topic}: '
                                            f'{why}', throttle_duration_sec=5.0)

    def publish_map(self):
        """Publish the world's map on /map (latched), stamped with the simulation's time."""
        grid = self._world.grid
        if grid is None:
            return
        if self._map_pub is None:
            self._map_pub = publisher(self._node, OccupancyGrid, '/map', MAP_QOS)
        now = self._node.get_clock().now().nanoseconds
        self._map_pub.publish(grid_message(grid, conversions.ns_to_stamp(
            self._world.time_ns or now), self._node.config.map_frame_id))

    def attach(self, entity):
        """Make the scan and contact publishers of a robot (a map is, or will be, loaded)."""
        cfg = entity.group.config
        if cfg.scan and entity not in self._scans:
            self._scans[entity] = publisher(self._node, LaserScan, scoped(entity.scope, 'scan'),
                                            qos_profile_sensor_data)
        if cfg.collisions and entity not in self._contacts:
            self._contacts[entity] = publisher(self._node, String,
                                               scoped(entity.scope, 'contact'), CONTACT_QOS)

    def publish_scans(self, t_ns, scans):
        """Publish the scans [(group, ranges)] a tick at t_ns found due, stamped t_ns."""
        stamp, tap = None, self.tap
        for group, ranges in scans:
            stamp = stamp or conversions.ns_to_stamp(t_ns)
            scanner, frame = group.scanner, group.config.scan_frame_id
            for row, entity in enumerate(group.entities):
                if entity not in self._scans:
                    self.attach(entity)
                pub = self._scans[entity]
                msg = scan_message(scanner, ranges[row], stamp, entity.frame(frame))
                pub.publish(msg)
                if tap is not None:
                    tap.on_publish(pub, msg)
                self.last_scans[entity.name] = (t_ns, ranges[row])

    def publish_contacts(self, began, ended):
        """Publish on each robot's ``contact`` what it began to touch, and '' when led away."""
        for entity, data in list(began) + [(e, '') for e in ended]:
            if entity not in self._contacts:
                self.attach(entity)
            pub = self._contacts[entity]
            msg = String(data=data)
            pub.publish(msg)
            if self.tap is not None:
                self.tap.on_publish(pub, msg)

    def forget(self, entity):
        """Drop what is kept of a robot that left the world, and its publishers."""
        self.last_scans.pop(entity.name, None)
        for pubs in (self._scans, self._contacts):
            pub = pubs.pop(entity, None)
            if pub is not None:
                self._node.destroy_publisher(pub)
