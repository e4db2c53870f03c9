"""
The ``simulator`` node: cmd_vel (u, v, r) in, nav_msgs/Odometry out, integrated every dt.

The pose stamped t is the integral of the held commands up to t on the node clock (sim time
aware): a command applies from when it arrives, late ticks are caught up in steps of at most dt,
a backwards clock jump resets the time base without moving the robot, and a forward gap longer
than ``max_catchup`` is skipped with a warning.
"""

from dataclasses import dataclass
import math
import sys

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist, TwistStamped
from mobile_robot_kinematics import conversions
from mobile_robot_kinematics.control import saturate
from mobile_robot_kinematics.integrators import METHODS, step_function
from mobile_robot_kinematics.kinematics import wrap_angle_scalar
from mobile_robot_kinematics.node_main import run
from mobile_robot_kinematics.parameters import (
    choice, drive_specs, DriveConfig, frame_id, number, numbers, ParameterTable, Spec)
from mobile_robot_kinematics.wheels import saturate_wheels
from nav_msgs.msg import Odometry
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

try:
    from tf2_ros import TransformBroadcaster
except ImportError:
    TransformBroadcaster = None

ZERO = (0.0, 0.0, 0.0)

SPECS = (
    Spec('dt', 0.1, 'Timer period and integration step, in seconds (s).',
         number(0.0, 10.0, low_open=True), 1e-4, 10.0),
    Spec('initial_pose', [0.0, 0.0, 0.0],
         'Pose [x (m), y (m), psi (rad)] in the odom frame at start-up and after ~/reset.',
         numbers(3), constraints='3 finite numbers'),
    Spec('integration_method', 'euler',
         "Integrator of eta_dot = J(psi) zeta: 'euler' (the lecture's), 'rk4' or 'exact'.",
         choice(METHODS), constraints='one of ' + ', '.join(METHODS)),
    Spec('cmd_timeout', 0.5,
         'Stop when no command came for this long, in seconds (s); 0 disables the timeout.',
         number(0.0, 3600.0), 0.0, 3600.0),
    Spec('holonomic', True,
         "With drive 'body': true applies u, v and r; false ignores v (a unicycle). A wheeled "
         'drive decides this itself.'),
    Spec('max_linear_speed', 0.0,
         'Limit on |(u, v)| in m/s, scaling (u, v) so its direction is kept; 0 = no limit.',
         number(0.0, 1e6), 0.0, 1e6),
    Spec('max_angular_speed', 0.0, 'Limit on |r| in rad/s; 0 = no limit.',
         number(0.0, 1e6), 0.0, 1e6),
    Spec('cmd_vel_stamped', False,
         'Subscribe geometry_msgs/TwistStamped on cmd_vel instead of Twist (a zero stamp = now).'),
    Spec('odom_frame_id', 'odom', 'Frame of the pose: header.frame_id of odom and the TF parent.',
         frame_id),
    Spec('base_frame_id', 'base_link', 'Frame of the robot body: child_frame_id of odom.',
         frame_id),
    Spec('publish_tf', True,
         'Broadcast odom -> base_link on /tf when tf2_ros is installed.'),
    Spec('pose_covariance_diagonal', [1e-6, 1e-6, 1e12, 1e12, 1e12, 1e-6],
         'Variances (x, y, z, roll, pitch, yaw) on the diagonal of odom pose.covariance.',
         numbers(6, non_negative=True), constraints='6 numbers >= 0'),
    Spec('twist_covariance_diagonal', [1e-6, 1e-6, 1e12, 1e12, 1e12, 1e-6],
         'Variances (u, v, w, roll, pitch, yaw rates) on the diagonal of odom twist.covariance.',
         numbers(6, non_negative=True), constraints='6 numbers >= 0'),
    Spec('max_catchup', 1.0,
         'Longest clock gap, in seconds (s), that is integrated; a longer one is skipped.',
         number(0.0, 3600.0, low_open=True), 1e-6, 3600.0),
) + drive_specs("'body': commands are body twists; a wheeled drive also takes wheel_cmd "
                '(rad/s) and publishes joint_states.') + (
    Spec('max_wheel_speed', 0.0, 'Limit on every wheel speed in rad/s, scaling all wheels '
         'together so the motion keeps its direction; 0 = no limit.', number(0.0, 1e6),
         0.0, 1e6),
    Spec('wheel_joint_prefix', '', 'Prefix of the wheel joint names in joint_states '
         "(e.g. 'robot1_')."),
)


@dataclass(frozen=True)
class SimulatorConfig(DriveConfig):
    """The simulator's parameters, checked and frozen."""

    dt: float
    initial_pose: tuple
    integration_method: str
    cmd_timeout: float
    holonomic: bool
    max_linear_speed: float
    max_angular_speed: float
    cmd_vel_stamped: bool
    odom_frame_id: str
    base_frame_id: str
    publish_tf: bool
    pose_covariance_diagonal: tuple
    twist_covariance_diagonal: tuple
    max_catchup: float
    max_wheel_speed: float
    wheel_joint_prefix: str


class SimulatorNode(Node):
    """A kinematic robot: integrates eta_dot = J(psi) zeta for the commanded zeta."""

    def __init__(self, **kwargs):
        """Declare parameters, create the interfaces; ParameterError on a bad parameter."""
        super().__init__('simulator', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        self.config = SimulatorConfig(**self._param_table.values())
        self.refused_commands = 0
        self.refused_poses = 0
        self.timeouts = 0
        self.ticks = 0
        self._eta = tuple(self.config.initial_pose)
        self._zeta = ZERO
        self._cmd_time = None
        self._t_state = None
        self._timed_out = False
        self._warned_lateral = False
        self._warned_infeasible = False
        self._wheel_sub = self._joint_pub = None
        self._apply_config()
        self._odom_pub = self.create_publisher(Odometry, 'odom', QoSProfile(depth=10))
        self._cmd_sub = None
        self._make_cmd_subscription()
        self._make_wheel_interfaces()
        self.create_subscription(PoseWithCovarianceStamped, 'initialpose', self._on_initial_pose,
                                 QoSProfile(depth=10))
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._tf = None
        self._make_tf_broadcaster()
        self._timer = self.create_timer(self.config.dt, self._on_timer)
        # A backwards jump of sim time (a simulator restart) would leave the timer waiting for
        # the old time: re-arm it and restart the time base.
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1),
                          on_clock_change=False),
            post_callback=self._on_clock_jump)

    # Interfaces -------------------------------------------------------------------------------

    def _apply_config(self):
        cfg = self.config
        self.drive = cfg.make_drive()
        count = self.drive.wheel_count if self.drive else 0
        if getattr(self, '_wheel_count', None) != count:
            self._wheel_count = count
            self.wheel_angles = [0.0] * count
            self._omega = [0.0] * count
        if self.drive:
            self._joint_names = [cfg.wheel_joint_prefix + n for n in self.drive.wheel_names]
        self._step = step_function(cfg.integration_method)
        self._pose_cov = conversions.diagonal_covariance(cfg.pose_covariance_diagonal)
        self._twist_cov = conversions.diagonal_covariance(cfg.twist_covariance_diagonal)
        self._dt_ns = int(round(cfg.dt * 1e9))

    def _make_cmd_subscription(self):
        if self._cmd_sub is not None:
            self.destroy_subscription(self._cmd_sub)
        msg_type = TwistStamped if self.config.cmd_vel_stamped else Twist
        self._cmd_sub = self.create_subscription(msg_type, 'cmd_vel', self._on_cmd_vel,
                                                 QoSProfile(depth=10))

    def _make_wheel_interfaces(self):
        for entity, destroy in ((self._wheel_sub, self.destroy_subscription),
                                (self._joint_pub, self.destroy_publisher)):
            if entity is not None:
                destroy(entity)
        self._wheel_sub = self._joint_pub = None
        if self.drive is not None:
            self._wheel_sub = self.create_subscription(Float64MultiArray, 'wheel_cmd',
                                                       self._on_wheel_cmd, QoSProfile(depth=10))
            self._joint_pub = self.create_publisher(JointState, 'joint_states',
                                                    QoSProfile(depth=10))

    def _make_tf_broadcaster(self):
        if not self.config.publish_tf:
            self._tf = None
        elif TransformBroadcaster is None:
            self._tf = None
            self.get_logger().info('tf2_ros is not installed: odom -> base_link TF is off '
                                   '(odometry is still published on odom)')
        elif self._tf is None:
            self._tf = TransformBroadcaster(self)

    def _on_parameters_changed(self, names):
        old = self.config
        self.config = SimulatorConfig(**self._param_table.values())
        self._apply_config()
        if self.config.dt != old.dt:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(self.config.dt, self._on_timer)
        if self.config.cmd_vel_stamped != old.cmd_vel_stamped:
            self._make_cmd_subscription()
        if self.config.publish_tf != old.publish_tf:
            self._make_tf_broadcaster()
        if self.config.drive != old.drive:
            self._make_wheel_interfaces()

    # State ------------------------------------------------------------------------------------

    @property
    def eta(self):
        """Return the pose (x, y, psi) in the odom frame."""
        return self._eta

    @property
    def zeta(self):
        """Return the body velocity (u, v, r) being applied."""
        return self._zeta

    @property
    def omega(self):
        """Return the wheel speeds (rad/s) being applied; empty for drive 'body'."""
        return tuple(self._omega)

    def step(self, dt):
        """Advance the model by dt seconds with the held command and publish odometry."""
        dt = float(dt)
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f'step: dt must be a finite number >= 0 (got {dt})')
        self._integrate(dt)
        if self._t_state is not None:
            self._t_state += int(round(dt * 1e9))
        self._publish()
        return self._eta

    def _integrate(self, duration):
        """Integrate the held command over ``duration`` s in equal steps of at most dt."""
        if duration <= 0.0:
            return
        if self._zeta == ZERO:
            return
        n = max(1, math.ceil(duration / self.config.dt - 1e-9))
        h = duration / n
        eta, zeta, step = self._eta, self._zeta, self._step
        for _ in range(n):
            eta = step(eta, zeta, h)
            eta = (eta[0], eta[1], wrap_angle_scalar(eta[2]))
        if not conversions.is_finite(eta):
            self.refused_commands += 1
            self.get_logger().error(
                f'the command {zeta} would move the pose out of floating-point range: '
                'stopping, pose kept', throttle_duration_sec=1.0)
            self._stop()
            return
        self._eta = eta
        self.wheel_angles = [a + w * duration for a, w in zip(self.wheel_angles, self._omega)]

    def _stop(self):
        self._zeta = ZERO
        self._omega = [0.0] * self._wheel_count

    def _advance_to(self, t_ns):
        """Bring the state to the clock time t_ns (see the module docstring)."""
        if t_ns == 0:
            return  # sim time with no /clock yet
        if self._t_state is None:
            self._t_state = t_ns
            return
        gap = (t_ns - self._t_state) * 1e-9
        if gap < 0.0:
            self._reset_time_base(t_ns, -gap)
            return
        if gap > self.config.max_catchup:
            self.get_logger().warning(
                f'clock gap of {gap:.3f} s exceeds max_catchup '
                f'({self.config.max_catchup:g} s): skipped without moving')
            self._t_state = t_ns
            return
        timeout = self.config.cmd_timeout
        if timeout > 0.0 and self._cmd_time is not None and not self._timed_out:
            deadline = self._cmd_time + int(round(timeout * 1e9))
            if deadline <= t_ns:
                self._integrate((deadline - self._t_state) * 1e-9)
                self._t_state = max(self._t_state, deadline)
                self._timed_out = True
                if self._zeta != ZERO:
                    self.timeouts += 1
                    self.get_logger().warning(
                        f'no command for {timeout:g} s (cmd_timeout): stopping')
                self._stop()
        self._integrate((t_ns - self._t_state) * 1e-9)
        self._t_state = t_ns

    def _reset_time_base(self, t_ns, back):
        self.get_logger().warning(f'clock jumped back by {back:.3f} s: time base reset, '
                                  'pose kept')
        self._t_state = t_ns or None
        if self._cmd_time is not None:
            self._cmd_time = min(self._cmd_time, t_ns)

    def _on_clock_jump(self, jump):
        t_ns = self._now_ns()
        if self._t_state is not None and t_ns < self._t_state:
            self._reset_time_base(t_ns, (self._t_state - t_ns) * 1e-9)
        self._timer.reset()

    def _now_ns(self):
        return self.get_clock().now().nanoseconds

    def _publish(self):
        stamp = Time(nanoseconds=self._t_state or 0).to_msg()
        cfg = self.config
        self._odom_pub.publish(conversions.make_odometry(
            self._eta, self._zeta, stamp, cfg.odom_frame_id, cfg.base_frame_id,
            self._pose_cov, self._twist_cov))
        if self._tf is not None:
            self._tf.sendTransform(conversions.make_transform(
                self._eta, stamp, cfg.odom_frame_id, cfg.base_frame_id))
        if self._joint_pub is not None:
            self._joint_pub.publish(conversions.make_joint_state(
                self._joint_names, self.wheel_angles, self._omega, stamp))

    # Callbacks --------------------------------------------------------------------------------

    def _on_timer(self):
        t_ns = self._now_ns()
        if t_ns == 0:
            return
        self._advance_to(t_ns)
        self.ticks += 1
        self._publish()

    def _on_cmd_vel(self, msg):
        now = self._now_ns()
        if isinstance(msg, TwistStamped):
            stamp = conversions.stamp_to_ns(msg.header.stamp)
            zeta = conversions.twist_to_zeta(msg.twist)
            if stamp is None:
                self.refused_commands += 1
                self.get_logger().warning('refused cmd_vel with a negative stamp: stopping',
                                          throttle_duration_sec=1.0)
                stamp, zeta = 0, ZERO
        else:
            stamp = 0
            zeta = conversions.twist_to_zeta(msg)
        if not conversions.is_finite(zeta):
            self.refused_commands += 1
            self.get_logger().warning(
                f'refused cmd_vel with a non-finite value {zeta} (refused so far: '
                f'{self.refused_commands}): stopping', throttle_duration_sec=1.0)
            zeta = ZERO
        t_cmd = now
        if stamp and self._t_state is not None:
            t_cmd = min(max(stamp, self._t_state), now)
        self._advance_to(t_cmd)
        cfg = self.config
        if self.drive is None and not cfg.holonomic and zeta[1] != 0.0:
            if not self._warned_lateral:
                self.get_logger().warning(
                    'holonomic is false: ignoring the lateral velocity linear.y')
                self._warned_lateral = True
            zeta = (zeta[0], 0.0, zeta[2])
        zeta = saturate(zeta, cfg.max_linear_speed, cfg.max_angular_speed)
        if self.drive is None:
            self._zeta = zeta
        else:
            if zeta != ZERO and not self.drive.is_feasible(zeta) and not self._warned_infeasible:
                self.get_logger().warning(
                    f'a {self.drive.name} drive cannot make {zeta}: projecting onto '
                    f'{tuple(round(c, 6) for c in self.drive.nearest_feasible(zeta))}')
                self._warned_infeasible = True
            self._set_wheels(self.drive.to_wheels(zeta))
        self._cmd_time = t_cmd if t_cmd else None
        self._timed_out = False

    def _set_wheels(self, omega):
        omega = saturate_wheels(omega, self.config.max_wheel_speed)
        self._omega = [float(w) for w in omega]
        self._zeta = tuple(float(c) for c in self.drive.to_body(omega))

    def _on_wheel_cmd(self, msg):
        omega = tuple(msg.data)
        now = self._now_ns()
        self._advance_to(now)
        if len(omega) != self._wheel_count or not conversions.is_finite(omega):
            self.refused_commands += 1
            self.get_logger().warning(
                f'refused wheel_cmd {list(omega)[:8]}: need {self._wheel_count} finite wheel '
                f'speeds ({", ".join(self._joint_names)}): stopping',
                throttle_duration_sec=1.0)
            self._stop()
            return
        self._set_wheels(omega)
        self._cmd_time = now or None
        self._timed_out = False

    def _on_initial_pose(self, msg):
        frame = msg.header.frame_id
        eta = conversions.pose_to_eta(msg.pose.pose)
        if frame != self.config.odom_frame_id:
            self.refused_poses += 1
            self.get_logger().warning(
                f"refused initialpose in frame '{frame}': poses must be in "
                f"'{self.config.odom_frame_id}'", throttle_duration_sec=1.0)
            return
        if not conversions.is_finite(eta):
            self.refused_poses += 1
            self.get_logger().warning(f'refused initialpose with a non-finite value {eta}',
                                      throttle_duration_sec=1.0)
            return
        self._advance_to(self._now_ns())
        self._eta = (eta[0], eta[1], wrap_angle_scalar(eta[2]))
        self.get_logger().info(f'pose set to x={eta[0]:.3g} y={eta[1]:.3g} psi={eta[2]:.3f}',
                               throttle_duration_sec=1.0)
        self._publish()

    def _on_reset(self, request, response):
        now = self._now_ns()
        self._eta = tuple(self.config.initial_pose)
        self._stop()
        self.wheel_angles = [0.0] * self._wheel_count
        self._cmd_time = None
        self._timed_out = False
        self._t_state = now or None
        self._publish()
        response.success = True
        response.message = f'pose reset to {list(self._eta)}, command cleared'
        return response


def main(args=None):
    """Run the simulator node until Ctrl-C or SIGTERM."""
    sys.exit(run(SimulatorNode, 'simulator', args))


if __name__ == '__main__':
    main()
