"""
The simulator's ROS I/O, made and dropped with its entity: what a robot takes and publishes.

Each group of the core world (``core.entities.Group``) gets a ``GroupIO``: the covariances,
the TF broadcaster, the joint names and the event log of its robots, the per-tick publishing in
one pass over its rows, and for each of its entities one ``RobotIO`` record
(``GroupIO.robots[entity]``): its cmd_vel, wheel_cmd and initialpose subscriptions and its odom,
ground_truth and joint_states publishers, with the frames its messages carry. The core objects
hold none of this: the node keeps its own map from each group to its GroupIO.

Robot topics and frames are scoped by the robot's scope (``scoped``): '' for the single robot
(the plain names), else ``<name>/odom`` and frames ``<name>/odom`` -> ``<name>/base_link``. The
odom messages are written as bytes (``cdr.CdrWriter``), which keeps a fleet's tick near
the cost of publishing. A ``tap`` (the kit's, see ``SimulatorNode.set_tap``) is told of every
message published and taken.
"""

from geometry_msgs.msg import PoseWithCovarianceStamped
from mobile_robot_kinematics.core.events import ClockEvent, PlantEvent
from mobile_robot_kinematics.core.kinematics import map_to_odom
from mobile_robot_kinematics.ros import cdr, conversions
from mobile_robot_kinematics.ros.node_common import (
    command_type, EventLog, INFO, ONCE, publisher, QOS, robot_tf_publisher, scoped, tf_broadcaster,
    TFMessage, WARN)
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

MESSAGES = {  # event kind: (level, text); info lines are said once
    PlantEvent.TIMEOUT: (WARN, 'no command for {value:g} s (cmd_timeout): stopping'),
    PlantEvent.CLOCK_BACK: (WARN, 'clock jumped back by {value:.3f} s: time base reset, '
                            'pose kept'),
    PlantEvent.GAP_SKIPPED: (WARN, 'clock gap of {value:.3f} s exceeds max_catchup: skipped '
                             'without moving'),
    PlantEvent.REFUSED_COMMAND: (WARN, 'refused cmd_vel with a non-finite value {value}: '
                                 'stopping'),
    PlantEvent.REFUSED_OVERFLOW: (WARN, 'the command {value} would move the pose out of '
                                  'floating-point range: stopping, pose kept'),
    PlantEvent.REFUSED_POSE: (WARN, 'refused initialpose with a non-finite value {value}'),
    PlantEvent.LATERAL_DROPPED: (ONCE, 'holonomic is false: ignoring the lateral velocity '
                                 'linear.y'),
    PlantEvent.PROJECTED: (ONCE, 'the drive cannot make {value[0]}: projecting onto {value[1]}'),
    PlantEvent.CONTACT: (INFO, 'contact with {value}: stopped there until a command leads '
                         'away'),
    ClockEvent.WAITING: (ONCE, 'lock-step: the clock stands at clock_start until a controller '
                         'answers the odometry'),
    ClockEvent.TIMED_OUT: (WARN, 'lock-step: no answer within lockstep_timeout ({value:g} s): '
                           'the clock runs on at speed_factor'),
    ClockEvent.RESUMED: (WARN, 'lock-step: answers are back, the clock waits for them again'),
}


def start_line(cfg, names, grid):
    """Return the simulator's first log line: its robots, drive, dt, time and world."""
    return ((f'{len(names)} robots {names[0]} .. {names[-1]}, ' if cfg.fleet else '')
            + f'drive {cfg.drive}, dt {cfg.dt:g} s, {cfg.integration_method}, time: '
            + ('publishes /clock' + (' in lock-step' if cfg.lockstep else
                                     f' at speed_factor {cfg.speed_factor:g}')
               if cfg.publish_clock else 'the node clock')
            + (f', world {grid.name} ({grid.width} x {grid.height} cells of '
               f'{grid.resolution:g} m)' if grid is not None else ''))


def log_prefix(robot):
    """Return 'name: ' of a fleet's or a spawned robot, '' for the single robot (logs)."""
    return f'{robot.name}: ' if robot.scope else ''


BATCH = 8  # robots in a group from which its tick's odometry is written in one numpy fill


class RowNames:
    """Row i's log name, read from the group as it is now (rows move when a robot goes)."""

    def __init__(self, group):
        """Name the rows of ``group``."""
        self._group = group

    def __getitem__(self, row):
        """Return row's label: '' for the single robot of a launch."""
        return self._group.entities[row].label


class RobotIO:
    """One robot's subscriptions and publishers, and the writers of its odometry."""

    def __init__(self, node, entity, group_io, handlers):
        """Subscribe the robot's commands (``handlers``: cmd_vel, wheel_cmd, initialpose)."""
        on_cmd_vel, on_wheel_cmd, on_initial_pose = handlers
        scope, stamped = entity.scope, node.config.cmd_vel_stamped
        self.scope, self.frames = scope, entity.frames  # read-only: messages made once with them
        self.commands = [node.create_subscription(  # raw: the bytes cdr reads
            command_type(stamped), scoped(scope, 'cmd_vel'),
            lambda data: on_cmd_vel(data, entity), QOS, raw=True)]
        if group_io.joint_names:
            self.commands.append(node.create_subscription(
                Float64MultiArray, scoped(scope, 'wheel_cmd'),
                lambda msg: on_wheel_cmd(msg, entity), QOS))
        self.pose = node.create_subscription(
            PoseWithCovarianceStamped, scoped(scope, 'initialpose'),
            lambda msg: on_initial_pose(msg, entity), QOS)
        self.odom = publisher(node, Odometry, scoped(scope, 'odom'))
        self.writer = cdr.CdrWriter('odometry', *self.frames)
        self.joints = (publisher(node, JointState, scoped(scope, 'joint_states'))
                       if group_io.joint_names else None)
        self.truth = self.truth_writer = None
        self.tf = None  # its own TF publisher (tf_layout namespaced)

    def add_truth(self, node):
        """Publish ground_truth too."""
        self.truth = publisher(node, Odometry, scoped(self.scope, 'ground_truth'))
        self.truth_writer = cdr.CdrWriter('odometry', *self.frames)

    def destroy(self, node):
        """Destroy every endpoint of this robot."""
        for subscription in (*self.commands, self.pose):
            node.destroy_subscription(subscription)
        for pub in (self.odom, self.joints, self.truth, self.tf):
            if pub is not None:
                node.destroy_publisher(pub)


class GroupIO:
    """The I/O of a group's robots: their records, covariances, TF and log."""

    def __init__(self, node, group, handlers, tap=None):
        """Make the I/O of every robot of ``group``."""
        self._node, self._group, self._handlers, self.tap = node, group, handlers, tap
        self.joint_names = group.joint_names
        self.log = EventLog(node, MESSAGES, RowNames(group))
        self._truth = self._tf = self._tf_on = self._pose_cov = None
        self._tf_batch = None  # ((group version, with a map), cdr.TransformBatch) of own TF
        self._tf_own = False  # each robot's TF on its own <name>/tf (tf_layout namespaced)
        self._senders, self._version = None, None  # (publishes, batch) by row, while unchanged
        self.robots = {}  # entity: its RobotIO
        for entity in group.entities:
            self.attach(entity)
        self.configure(group.config)

    def attach(self, entity):
        """Make the I/O of ``entity`` (a robot of this group)."""
        node = self._node
        io = self.robots[entity] = RobotIO(node, entity, self, self._handlers)
        if node.world.grid is not None or node.config.map_topic:
            node.map_io.attach(entity)
        self._version = None
        if self._truth:
            io.add_truth(self._node)
        if self._tf_on and self._group.config.tf_layout == 'namespaced':
            self._own_tf(entity)
        if self._pose_cov is not None:
            io.writer.covariances(self._pose_cov, self._twist_cov)

    def detach(self, entity):
        """Destroy the I/O of ``entity`` (a robot that left this group)."""
        self.robots.pop(entity).destroy(self._node)
        self._version = None

    def command_subscriptions(self):
        """Return the command subscriptions of every robot of the group."""
        return [sub for io in self.robots.values() for sub in io.commands]

    def destroy(self):
        """Destroy what the group itself holds (its robots left before it): its TF."""
        if self._tf is not None:
            self._node.destroy_publisher(self._tf.pub_tf)  # tf2_ros's publisher
            self._tf = None

    def configure(self, cfg):
        """Take the covariances from the config; ground_truth and TF once they are on."""
        self._pose_cov = conversions.diagonal_covariance(cfg.pose_covariance_diagonal)
        self._twist_cov = conversions.diagonal_covariance(cfg.twist_covariance_diagonal)
        entities = self._group.entities
        for entity in entities:
            self.robots[entity].writer.covariances(self._pose_cov, self._twist_cov)
        self._version = None  # the batch takes the writers' bytes as they stand
        if not self._truth and (cfg.publish_ground_truth or self._group.plant.noisy):
            self._truth = True
            for entity in entities:
                self.robots[entity].add_truth(self._node)
        if cfg.publish_tf != self._tf_on:
            self._tf_on = cfg.publish_tf
            if cfg.tf_layout == 'namespaced':
                self._tf_own = bool(cfg.publish_tf and TFMessage is not None)
                for entity in entities:
                    self._own_tf(entity)
            else:
                self._tf = tf_broadcaster(self._node, cfg.publish_tf)

    def _own_tf(self, entity):
        """Give ``entity`` its TF publisher on <name>/tf, or take it (tf_layout namespaced)."""
        io = self.robots[entity]
        if io.tf is not None and not self._tf_on:
            self._node.destroy_publisher(io.tf)
            io.tf = None
        elif io.tf is None and self._tf_on:
            io.tf = robot_tf_publisher(self._node, entity.scope)

    def publish(self, entities=None, odometry=None):
        """
        Publish every robot's state (or ``entities``'), stamped with the plant's time.

        ``odometry``: the (eta, zeta) arrays a core ``Tick`` gives (None: the plant's now).
        """
        group = self._group
        plant, rows = group.plant, group.entities
        if not rows:  # every robot of the group was deleted
            return
        stamp_ns = plant.time_ns or 0
        entities = rows if entities is None else entities
        noisy, tap, robots = plant.noisy, self.tap, self.robots
        odom_eta, odom_zeta = odometry or (plant.odom_eta, plant.odom_zeta)
        each = entities
        if entities is rows and not noisy and tap is None and len(rows) >= BATCH:
            if self._version != group.version:
                self._senders = ([robots[e].odom.publish for e in rows],
                                 cdr.OdometryBatch([robots[e].writer for e in rows]))
                self._version = group.version
            sends, batch = self._senders
            for row, data in batch.messages(odom_eta, odom_zeta, stamp_ns):
                sends[row](data)
            each = ()
        if each:
            eta, zeta = odom_eta.tolist(), odom_zeta.tolist()
        for entity in each:
            io, i = robots[entity], entity.row
            if noisy:
                pose_block, twist_block = plant.odom_covariance(i)
                io.writer.covariances(
                    conversions.planar_covariance(self._pose_cov, pose_block, add=True),
                    conversions.planar_covariance(self._twist_cov, twist_block, add=False))
            data = io.writer.message(zeta[i], eta[i], stamp_ns)
            io.odom.publish(data)
            if tap is not None:
                tap.on_publish(io.odom, data)
        if self._truth:
            truth_eta, truth_zeta = plant.eta.tolist(), plant.zeta.tolist()
            for entity in entities:
                io, i = robots[entity], entity.row
                data = io.truth_writer.message(truth_zeta[i], truth_eta[i], stamp_ns)
                io.truth.publish(data)
                if tap is not None:
                    tap.on_publish(io.truth, data)
        if self._tf is None and not self._tf_own and not self.joint_names:
            return
        stamp = conversions.ns_to_stamp(stamp_ns)
        if self._tf is not None:
            transforms = [t for tree in self.transforms(entities, odom_eta.tolist(), odom_eta,
                                                        stamp) for t in tree]
            self._tf.sendTransform(transforms)
            if tap is not None:  # tf2_ros's publisher of TFMessage
                tf = self._tf.pub_tf
                tap.on_publish(tf, tf.msg_type(transforms=transforms))
        elif self._tf_own:
            self._send_own_tf(entities, odom_eta, stamp_ns)
        if self.joint_names:
            angles, omega = plant.odom_wheel_angles, plant.odom_omega
            for entity in entities:
                msg = conversions.make_joint_state(self.joint_names, angles[entity.row],
                                                   omega[entity.row], stamp)
                robots[entity].joints.publish(msg)
                if tap is not None:
                    tap.on_publish(robots[entity].joints, msg)

    def _send_own_tf(self, entities, odom_eta, stamp_ns):
        """Publish each robot's TF on its own <name>/tf: a whole tick's in one batch."""
        group, robots, tap = self._group, self.robots, self.tap
        pubs = [robots[e].tf for e in entities]
        if not pubs or None in pubs:
            return  # TF off (no tf2_msgs), or not yet on for every robot
        with_map = self._node.world.grid is not None and group.config.publish_map_odom_tf
        frames = [robots[entities[0]].frames]  # the same for every robot: plain frame ids
        frames += [(group.config.map_frame_id, frames[0][0])] if with_map else []
        if entities is group.entities:  # a tick: its batch kept while the rows stay
            key = (group.version, with_map)
            if self._tf_batch is None or self._tf_batch[0] != key:
                self._tf_batch = key, cdr.TransformBatch(frames, len(entities))
            batch, truth = self._tf_batch[1], group.plant.eta
        else:  # robots a request moved
            rows = [e.row for e in entities]
            batch, truth, odom_eta = (cdr.TransformBatch(frames, len(entities)),
                                      group.plant.eta[rows], odom_eta[rows])
        poses = [odom_eta] + ([map_to_odom(truth, odom_eta)] if with_map else [])
        for pub, msg in zip(pubs, batch.messages(poses, stamp_ns)):
            pub.publish(msg)
            if tap is not None:
                tap.on_publish(pub, msg)

    def transforms(self, entities, eta, odom_eta, stamp):
        """
        Return each robot's transforms: odom -> base, and map -> odom with a map loaded.

        ``eta`` the odometry poses as lists, ``odom_eta`` as an array; frames as the robot's
        ``frames`` say (prefixed, or plain with each robot's own TF).
        """
        group, robots = self._group, self.robots
        trees = [[conversions.make_transform(eta[e.row], stamp, *robots[e].frames)]
                 for e in entities]
        if self._node.world.grid is not None and group.config.publish_map_odom_tf:
            rows = [e.row for e in entities]
            offsets = map_to_odom(group.plant.eta[rows], odom_eta[rows]).tolist()
            for tree, offset, e in zip(trees, offsets, entities):
                tree.append(conversions.make_transform(
                    offset, stamp, group.config.map_frame_id, robots[e].frames[0]))
        return trees
