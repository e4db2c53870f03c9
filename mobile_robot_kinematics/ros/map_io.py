"""
The simulator's map I/O: the world loaded from a map, /map, every robot's scan and contacts.

``MapIO`` loads the ``world`` parameter (or follows ``map_topic``), publishes /map as
nav2_map_server does (reliable, transient local), and after each tick casts the scans of every
robot due one (``scan_publish_dur`` of simulated time) in one pass per group
(``core.scan``), stamped with the tick's time. Contacts (``core.contacts``, applied by the World)
go out per robot on ``contact`` as std_msgs/String: what the robot touched ('map' or a robot's
name) when the contact starts, '' when a command leads it away.
"""

from array import array
import math
import zlib

from mobile_robot_kinematics.core import maps, scan as scans
from mobile_robot_kinematics.core.events import PlantEvent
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
    maps.check_extent(info.width, info.height, 0.0, (0.0, 0.0), 'the grid')
    yaw = 2.0 * math.atan2(q.z, q.w)
    data = np.frombuffer(bytes(array('b', msg.data)), dtype=np.int8)
    return maps.grid_from_cells(data.reshape(info.height, info.width), info.resolution,
                                (info.origin.position.x, info.origin.position.y, yaw),
                                name=msg.header.frame_id or 'map')


class Scanner:
    """The scans of one group's robots: when they are due, their noise, their message."""

    def __init__(self, config):
        """Take the scan parameters of ``config`` (a group's SimulatorConfig)."""
        self.config = config
        self.beams = scans.beam_angles(config.scan_angle_min, config.scan_angle_max,
                                       config.scan_angle_increment)
        self.period_ns = int(round(config.scan_publish_dur * 1e9))
        self.next_ns = None
        self.noise = {}  # entity name: its generator

    def due(self, t_ns):
        """Return True when the group's robots scan at t_ns (then the next scan is set)."""
        if self.next_ns is not None and t_ns < self.next_ns:
            return False
        self.next_ns = t_ns + self.period_ns
        return True

    def ranges(self, world, group):
        """Return the (R, B) float32 ranges of the group's robots, now."""
        cfg, plant = self.config, group.plant
        eta = plant.eta
        ranges = scans.cast_grid(world.grid, eta[:, 0], eta[:, 1], (eta[:, 2], self.beams),
                                 cfg.scan_range_max)
        robots, x, y, radius = world.discs()
        first = sum(len(g.entities) for g in world.groups[:world.groups.index(group)])
        own = np.arange(first, first + len(group.entities))
        if len(robots) > 1:
            scans.cast_bodies(eta[:, 0], eta[:, 1], eta[:, 2], self.beams, ranges,
                              cfg.scan_range_max, x, y, radius, own, world.footprints())
        ranges[ranges > cfg.scan_range_max] = np.inf
        if cfg.scan_noise_std > 0.0:
            for row, entity in enumerate(group.entities):
                rng = self.noise.get(entity.name)
                if rng is None:
                    seed = [world.config.noise_seed, zlib.crc32(entity.name.encode())]
                    rng = self.noise[entity.name] = np.random.default_rng(seed)
                finite = np.isfinite(ranges[row])
                ranges[row, finite] = np.maximum(
                    ranges[row, finite] + rng.normal(0.0, cfg.scan_noise_std, finite.sum()), 0.0)
        if not cfg.scan_use_inf:
            ranges[~np.isfinite(ranges)] = cfg.scan_range_max + 1.0
        return ranges.astype(np.float32)

    def message(self, ranges, stamp, frame_id):
        """Return the LaserScan of one robot's ranges."""
        cfg = self.config
        msg = LaserScan()
        msg.header.stamp, msg.header.frame_id = stamp, frame_id
        msg.angle_min = float(self.beams[0])
        msg.angle_max = float(self.beams[-1])
        msg.angle_increment = cfg.scan_angle_increment
        msg.scan_time = cfg.scan_publish_dur
        msg.range_min, msg.range_max = cfg.scan_range_min, cfg.scan_range_max
        msg.ranges = array('f', ranges.tobytes())
        return msg


class MapIO:
    """The map, scans and contacts of a SimulatorNode (``node.map_io``)."""

    def __init__(self, node, world):
        """Load the ``world`` parameter (MapError: the node cannot start), or follow map_topic."""
        self._node, self._world, cfg = node, world, node.config
        self._map_pub = None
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
        io, cfg = entity.io, entity.group.config
        if cfg.scan and io.scan is None:
            io.scan = publisher(self._node, LaserScan, scoped(entity.scope, 'scan'),
                                qos_profile_sensor_data)
        if cfg.collisions and io.contact is None:
            io.contact = publisher(self._node, String, scoped(entity.scope, 'contact'),
                                   CONTACT_QOS)

    def on_tick(self, t_ns):
        """Cast and publish the scans due at t_ns (after the tick's odometry)."""
        world = self._world
        if world.grid is None:
            return
        stamp = None
        for group in world.groups:
            cfg = group.config
            if not cfg.scan or not group.entities:
                continue
            scanner = group.io.scanner
            if scanner is None or scanner.config is not cfg:
                scanner = group.io.scanner = Scanner(cfg)
            if not scanner.due(t_ns):
                continue
            stamp = stamp or conversions.ns_to_stamp(t_ns)
            ranges = scanner.ranges(world, group)
            tap = group.io.tap
            for row, entity in enumerate(group.entities):
                io = entity.io
                if io.scan is None:
                    self.attach(entity)
                msg = scanner.message(ranges[row], stamp, scoped(entity.scope, cfg.scan_frame_id))
                io.scan.publish(msg)
                if tap is not None:
                    tap.on_publish(io.scan, msg)
                self.last_scans[entity.name] = (t_ns, ranges[row])

    def on_events(self, group, events):
        """Publish the contacts among a group's events on each robot's ``contact``."""
        for event in events:
            if event.kind not in (PlantEvent.CONTACT, PlantEvent.CONTACT_ENDED):
                continue
            entity = group.entities[event.robot]
            io = entity.io
            if io.contact is None:
                self.attach(entity)
            msg = String(data=event.value if event.kind == PlantEvent.CONTACT else '')
            io.contact.publish(msg)
            if group.io.tap is not None:
                group.io.tap.on_publish(io.contact, msg)

    def forget(self, entity):
        """Drop what is kept of a robot that left the world."""
        self.last_scans.pop(entity.name, None)
