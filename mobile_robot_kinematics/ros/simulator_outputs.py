"""
What the simulator publishes each tick, for one robot or a fleet.

odom, ground_truth, joint_states and one TFMessage of every robot's odom -> base_link.

Robot i's topics and frames are scoped by its name (``scoped``): '' for the single robot (the
plain names), else ``<name>/odom`` and frames ``<name>/odom`` -> ``<name>/base_link``. The
odom messages are written as bytes (``conversions.CdrWriter``), which keeps a fleet's tick near
the cost of publishing.
"""

from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.node_common import publisher, scoped, tf_broadcaster
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState


class Outputs:
    """The publishers of the robots of a plant, by row: robot i's topics are scoped names[i]."""

    def __init__(self, node, names, plant, joint_names, cfg):
        """Create odom (and joint_states for a wheeled drive) publishers for every robot."""
        self._node, self._plant, self._cfg = node, plant, cfg
        self._joint_names = joint_names
        self.names, self.frames, self._odom, self._writers = [], [], [], []
        self._joints = [] if plant.drive is not None else None
        self._truth = self._tf = self._tf_on = self._pose_cov = None
        for name in names:
            self.add(name)

    def add(self, name):
        """Add the publishers of a robot scoped by ``name``, as the last row."""
        node, cfg = self._node, self._cfg
        self.names.append(name)
        self._odom.append(publisher(node, Odometry, scoped(name, 'odom')))
        # The frames are read-only: each robot's messages are made once, with them.
        frames = (scoped(name, cfg.odom_frame_id), scoped(name, cfg.base_frame_id))
        self.frames.append(frames)
        self._writers.append(conversions.CdrWriter('odometry', *frames))
        if self._joints is not None:
            self._joints.append(publisher(node, JointState, scoped(name, 'joint_states')))
        if self._truth is not None:
            self._add_truth(len(self.names) - 1)
        if self._pose_cov is not None:
            self._writers[-1].covariances(self._pose_cov, self._twist_cov)

    def remove(self, i):
        """Destroy robot i's publishers; the rows after it move up."""
        node = self._node
        for publishers in (self._odom, self._joints, self._truth):
            if publishers is not None:
                node.destroy_publisher(publishers.pop(i))
        for rows in (self.names, self.frames, self._writers):
            rows.pop(i)
        if self._truth is not None:
            self._truth_writers.pop(i)

    def _add_truth(self, i):
        self._truth.append(publisher(self._node, Odometry, scoped(self.names[i],
                                                                  'ground_truth')))
        self._truth_writers.append(conversions.CdrWriter('odometry', *self.frames[i]))

    def configure(self, cfg):
        """Take the covariances from the config; create ground_truth and TF once they are on."""
        self._pose_cov = conversions.diagonal_covariance(cfg.pose_covariance_diagonal)
        self._twist_cov = conversions.diagonal_covariance(cfg.twist_covariance_diagonal)
        for writer in self._writers:
            writer.covariances(self._pose_cov, self._twist_cov)
        self._cfg = cfg
        if self._truth is None and (cfg.publish_ground_truth or self._plant.noisy):
            self._truth, self._truth_writers = [], []
            for i in range(len(self.names)):
                self._add_truth(i)
        if cfg.publish_tf != self._tf_on:
            self._tf_on = cfg.publish_tf
            self._tf = tf_broadcaster(self._node, cfg.publish_tf)

    def publish(self, stamp_ns, robots=None):
        """Publish the tick of every robot (or of the robots given) stamped ``stamp_ns``."""
        plant = self._plant
        if not self.names:  # every robot of the group was deleted
            return
        robots = range(len(self.names)) if robots is None else robots
        eta, zeta = plant.odom_eta.tolist(), plant.odom_zeta.tolist()
        noisy, writers, odom = plant.noisy, self._writers, self._odom
        for i in robots:
            if noisy:
                pose_block, twist_block = plant.odom_covariance(i)
                writers[i].covariances(
                    conversions.planar_covariance(self._pose_cov, pose_block, add=True),
                    conversions.planar_covariance(self._twist_cov, twist_block, add=False))
            odom[i].publish(writers[i].message(zeta[i], eta[i], stamp_ns))
        if self._truth is not None:
            truth_eta, truth_zeta = plant.eta.tolist(), plant.zeta.tolist()
            for i in robots:
                self._truth[i].publish(self._truth_writers[i].message(
                    truth_zeta[i], truth_eta[i], stamp_ns))
        if self._tf is None and self._joints is None:
            return
        stamp = conversions.ns_to_stamp(stamp_ns)
        if self._tf is not None:
            self._tf.sendTransform([conversions.make_transform(eta[i], stamp, *self.frames[i])
                                    for i in robots])
        if self._joints is not None:
            angles, omega = plant.odom_wheel_angles, plant.odom_omega
            for i in robots:
                self._joints[i].publish(conversions.make_joint_state(
                    self._joint_names, angles[i], omega[i], stamp))
