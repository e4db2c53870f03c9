"""
The ``controller`` node: tracks a trajectory through zeta = J^-1(psi) (eta_dot_d + K e).

Odometry in, cmd_vel out every dt. The error is taken at the odometry's own stamp (a stale
measurement against a fresh reference would bias the loop by speed x delay); the feedforward and
the heading in J^-1 are evaluated for the middle of the interval over which the command is held.
"""

from dataclasses import dataclass
import math
import sys

from geometry_msgs.msg import Twist, TwistStamped, Vector3Stamped
from mobile_robot_kinematics import conversions
from mobile_robot_kinematics.control import (
    body_error, lookahead_command, saturate, tracking_command)
from mobile_robot_kinematics.kinematics import world_to_body
from mobile_robot_kinematics.node_main import run
from mobile_robot_kinematics.parameters import (
    choice, drive_specs, DriveConfig, frame_id, number, numbers, ParameterTable, Spec)
from mobile_robot_kinematics.trajectories import (
    AnalyticTrajectory, HEADINGS, load_trajectory_csv, SampledTrajectory, SHAPES,
    times_by_arc_length)
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

ZERO = (0.0, 0.0, 0.0)
PATH_SAMPLES = 400


def _trajectory_file(value):
    if not value:
        return None
    try:
        load_trajectory_csv(value)
    except ValueError as error:
        return str(error)
    return None


SPECS = (
    Spec('dt', 0.1, 'Control period, in seconds (s): one cmd_vel per dt on the node clock.',
         number(0.0, 10.0, low_open=True), 1e-4, 10.0),
    Spec('trajectory', 'figure8', 'Built-in trajectory: ' + ', '.join(SHAPES) + '.',
         choice(SHAPES), constraints='one of ' + ', '.join(SHAPES)),
    Spec('trajectory_file', '',
         "CSV file with header t,x,y,psi (t in s, strictly increasing); '' = the built-in one.",
         _trajectory_file),
    Spec('size', 1.0, 'Size of the built-in trajectory in metres (m): line length, circle '
         'radius, figure8 half-width, square side.', number(0.0, 1e4, low_open=True),
         1e-6, 1e4),
    Spec('period', 20.0, 'Duration of one lap of the built-in trajectory, in seconds (s).',
         number(0.0, 1e6, low_open=True), 1e-3, 1e6),
    Spec('center', [0.0, 0.0], 'Centre [x, y] of the built-in trajectory in the odom frame (m).',
         numbers(2), constraints='2 finite numbers'),
    Spec('heading', 'tangent',
         "Heading along the trajectory: 'tangent', 'fixed' (heading_angle) or 'spin'.",
         choice(HEADINGS), constraints='one of ' + ', '.join(HEADINGS)),
    Spec('heading_angle', 0.0, "Heading in rad for 'fixed', and the start heading for 'spin'.",
         number(-1e3, 1e3), -1e3, 1e3),
    Spec('spin_rate', 0.0, "Yaw rate in rad/s for heading 'spin'.", number(-1e3, 1e3),
         -1e3, 1e3),
    Spec('gains', [1.0, 1.0, 1.0],
         'Feedback gains K = diag(kx, ky, kpsi) in 1/s; [0, 0, 0] = pure inverse kinematics.',
         numbers(3, non_negative=True), constraints='3 numbers >= 0'),
    Spec('holonomic', True,
         'true: command (u, v, r); false: no lateral command, track a lookahead point.'),
    Spec('lookahead', 0.1, 'Distance in metres (m) of the tracked point ahead of the axle when '
         'holonomic is false.', number(0.0, 100.0, low_open=True), 1e-4, 100.0),
    Spec('max_linear_speed', 0.0,
         'Limit on |(u, v)| in m/s, scaling (u, v) so its direction is kept; 0 = no limit.',
         number(0.0, 1e6), 0.0, 1e6),
    Spec('max_angular_speed', 0.0, 'Limit on |r| in rad/s; 0 = no limit.',
         number(0.0, 1e6), 0.0, 1e6),
    Spec('cmd_vel_stamped', False, 'Publish geometry_msgs/TwistStamped on cmd_vel, not Twist.'),
    Spec('odom_frame_id', 'odom', 'Frame of the trajectory, of odometry and of ~/path poses.',
         frame_id),
    Spec('base_frame_id', 'base_link', 'Robot body frame: of ~/tracking_error and TwistStamped.',
         frame_id),
    Spec('path_speed', 0.2, 'Speed in m/s that times a ~/path whose stamps are all zero.',
         number(0.0, 100.0, low_open=True), 1e-6, 100.0),
    Spec('loop', False, 'Repeat the trajectory; false: stop at its end and log a summary.'),
    Spec('autostart', True, 'Start at the first odometry; false: wait for ~/start.'),
    Spec('start_delay', 0.25, 'Time in seconds (s) that cmd_vel must have had a subscriber '
         'before the trajectory starts (zero commands meanwhile), so the first commands are not '
         'lost or late while DDS discovery settles.', number(0.0, 60.0), 0.0, 60.0),
    Spec('odom_timeout', 0.5, 'Send zero commands when no odometry came for this long, in '
         'seconds (s).', number(0.0, 3600.0, low_open=True), 1e-3, 3600.0),
) + drive_specs("'body': cmd_vel only; a wheeled drive also gets wheel_cmd = W^+ zeta (rad/s), "
                'and differential or skid_steer use the lookahead law.')


@dataclass(frozen=True)
class ControllerConfig(DriveConfig):
    """The controller's parameters, checked and frozen."""

    dt: float
    trajectory: str
    trajectory_file: str
    size: float
    period: float
    center: tuple
    heading: str
    heading_angle: float
    spin_rate: float
    gains: tuple
    holonomic: bool
    lookahead: float
    max_linear_speed: float
    max_angular_speed: float
    cmd_vel_stamped: bool
    odom_frame_id: str
    base_frame_id: str
    path_speed: float
    loop: bool
    autostart: bool
    start_delay: float
    odom_timeout: float

    def uses_lookahead(self, drive):
        """Return True when the robot cannot move sideways: track the lookahead point."""
        return not self.holonomic if drive is None else not drive.holonomic

    def make_trajectory(self):
        """Return the trajectory these parameters describe."""
        if self.trajectory_file:
            return load_trajectory_csv(self.trajectory_file)
        return AnalyticTrajectory(self.trajectory, self.size, self.period, self.center,
                                  self.heading, self.heading_angle, self.spin_rate)


TRAJECTORY_PARAMETERS = {'trajectory', 'trajectory_file', 'size', 'period', 'center',
                         'heading', 'heading_angle', 'spin_rate'}


@dataclass
class TrackingStats:
    """Position error statistics over the odometry samples of one run of the trajectory."""

    samples: int = 0
    sum_sq: float = 0.0
    max_error: float = 0.0
    final_error: float = math.nan
    duration: float = 0.0

    def add(self, error, tau):
        """Count one sample's position error (m) at trajectory time tau (s)."""
        self.samples += 1
        self.sum_sq += error * error
        self.max_error = max(self.max_error, error)
        self.final_error = error
        self.duration = tau

    @property
    def rms(self):
        """Return the RMS position error in metres."""
        return math.sqrt(self.sum_sq / self.samples) if self.samples else math.nan


class ControllerNode(Node):
    """Publishes cmd_vel that drives the odometry along the desired trajectory."""

    def __init__(self, **kwargs):
        """Declare parameters and create the interfaces; ParameterError on a bad parameter."""
        super().__init__('controller', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        self.config = ControllerConfig(**self._param_table.values())
        self.trajectory = self.config.make_trajectory()
        self.refused_odometry = 0
        self.refused_paths = 0
        self.refused_commands = 0
        self.stats = TrackingStats()
        self.summaries = []
        self.active = self.config.autostart
        self.finished = False
        self.in_outage = False
        self._t0 = None
        self._matched_since = None
        self._odom = None
        self._odom_rx = None
        self._lap = 0
        self._cmd_pub = self._wheel_pub = None
        self._make_cmd_publisher()
        self._apply_drive()
        self._reference_pub = self.create_publisher(Odometry, '~/reference', 10)
        self._error_pub = self.create_publisher(Vector3Stamped, '~/tracking_error', 10)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = self.create_publisher(Path, '~/desired_path', latched)
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.create_subscription(Path, '~/path', self._on_path, 10)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self._timer = self.create_timer(self.config.dt, self._on_timer)
        self._publish_desired_path()

    @property
    def start_time(self):
        """Return the clock time (ns) at which the trajectory started, or None before."""
        return self._t0

    # Set-up -----------------------------------------------------------------------------------

    def _apply_drive(self):
        """Build the drive, choose the law, and warn about a heading the robot cannot hold."""
        cfg = self.config
        self.drive = cfg.make_drive()
        self._lookahead = cfg.uses_lookahead(self.drive)
        if self.drive is not None and self._wheel_pub is None:
            self._wheel_pub = self.create_publisher(Float64MultiArray, 'wheel_cmd', 10)
        if self._lookahead and cfg.heading != 'tangent' and not cfg.trajectory_file:
            self.get_logger().warning(
                f"heading '{cfg.heading}' cannot be held by a robot that cannot move "
                'sideways; only the lookahead point is tracked')

    def _make_cmd_publisher(self):
        if self._cmd_pub is not None:
            self.destroy_publisher(self._cmd_pub)
        msg_type = TwistStamped if self.config.cmd_vel_stamped else Twist
        self._cmd_pub = self.create_publisher(msg_type, 'cmd_vel', 10)

    def _on_parameters_changed(self, names):
        old = self.config
        self.config = ControllerConfig(**self._param_table.values())
        if names & TRAJECTORY_PARAMETERS:
            self._set_trajectory(self.config.make_trajectory())
        if self.config.dt != old.dt:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(self.config.dt, self._on_timer)
        if self.config.cmd_vel_stamped != old.cmd_vel_stamped:
            self._make_cmd_publisher()
        self._apply_drive()

    def _set_trajectory(self, trajectory):
        """Replace the trajectory; its time restarts at the next odometry."""
        self.trajectory = trajectory
        self._restart()
        self.active = self.active or self.config.autostart
        self._publish_desired_path()

    def _restart(self):
        self._t0 = None
        self._lap = 0
        self.finished = False
        self.stats = TrackingStats()

    def _publish_desired_path(self):
        tau = np.linspace(0.0, self.trajectory.duration, PATH_SAMPLES)
        eta, _ = self.trajectory.sample(tau)
        self._path_pub.publish(conversions.make_path(
            eta, self.get_clock().now().to_msg(), self.config.odom_frame_id))

    # Helpers ----------------------------------------------------------------------------------

    def _publish_command(self, zeta, stamp=None):
        cfg = self.config
        if stamp is None and cfg.cmd_vel_stamped:
            stamp = self.get_clock().now().to_msg()
        self._cmd_pub.publish(conversions.make_command(zeta, cfg.cmd_vel_stamped, stamp,
                                                       cfg.base_frame_id))
        if self.drive is not None and self._wheel_pub is not None:
            self._wheel_pub.publish(conversions.make_wheel_command(self.drive.to_wheels(zeta)))

    def _tau(self, t_ns):
        """Return the trajectory time of a clock time, lap-wrapped when looping."""
        tau = (t_ns - self._t0) * 1e-9
        duration = self.trajectory.duration
        if self.config.loop and duration > 0.0:
            return tau % duration
        return tau

    def _finish(self):
        self._publish_command(ZERO)
        self.finished = True
        self._log_summary('finished')

    def _log_summary(self, what):
        s = self.stats
        summary = {'duration': s.duration, 'rms': s.rms, 'max': s.max_error,
                   'final': s.final_error, 'samples': s.samples}
        self.summaries.append(summary)
        self.get_logger().info(
            f'{what}: {s.duration:.2f} s tracked, position error RMS {100 * s.rms:.2f} cm, '
            f'max {100 * s.max_error:.2f} cm, final {100 * s.final_error:.2f} cm '
            f'({s.samples} odometry samples)')

    # Callbacks --------------------------------------------------------------------------------

    def _on_odom(self, msg):
        eta, zeta = conversions.odometry_to_state(msg)
        if not (conversions.is_finite(eta) and conversions.is_finite(zeta)):
            self.refused_odometry += 1
            self.get_logger().warning(
                f'ignored odometry with a non-finite value (ignored so far: '
                f'{self.refused_odometry})', throttle_duration_sec=1.0)
            return
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        if stamp is None:
            self.refused_odometry += 1
            return
        if self._odom is not None and stamp < self._odom[2]:
            return  # older than what we have
        self._odom = (eta, zeta, stamp)
        self._odom_rx = self.get_clock().now().nanoseconds
        if not self.active or self.finished:
            return
        if self._t0 is None:
            return  # the timer starts the trajectory
        tau = (stamp - self._t0) * 1e-9
        if tau < 0.0:
            return  # measured before the start
        if self.config.loop and self.trajectory.duration > 0.0:
            lap = int(tau // self.trajectory.duration)
            if lap > self._lap:
                self._log_summary(f'lap {self._lap + 1}')
                self._lap = lap
                self.stats = TrackingStats()
        tau = self._tau(stamp)
        if tau > self.trajectory.duration + 1e-9:
            return  # past the end, before the timer finishes: not part of the run
        eta_d, _ = self.trajectory.sample(tau)
        error = body_error(eta_d, eta)
        self.stats.add(math.hypot(error[0], error[1]), tau)
        self._error_pub.publish(conversions.make_vector3_stamped(
            error, msg.header.stamp, self.config.base_frame_id))

    def _on_timer(self):
        now = self.get_clock().now().nanoseconds
        if now == 0 or not self.active or self.finished or self._odom is None:
            return
        cfg = self.config
        if (now - self._odom_rx) * 1e-9 > cfg.odom_timeout:
            if not self.in_outage:
                self.in_outage = True
                self.get_logger().warning(
                    f'no odometry for {cfg.odom_timeout:g} s (odom_timeout): sending zero '
                    'commands until it returns')
            self._publish_command(ZERO)
            return
        if self.in_outage:
            self.in_outage = False
            self.get_logger().info('odometry is back: tracking resumed')
        eta, zeta, stamp = self._odom
        if self._t0 is None:
            # Start now, at a tick with odometry, rather than at the stamp of the first
            # odometry: a backlog queued during start-up would put that stamp in the past.
            # And only once someone listens: commands sent before discovery matched would
            # be lost while the reference runs away.
            listeners = self._cmd_pub.get_subscription_count()
            if self._wheel_pub is not None:
                listeners += self._wheel_pub.get_subscription_count()
            if listeners == 0:
                self._matched_since = None
                self.get_logger().info('waiting for a cmd_vel (or wheel_cmd) subscriber to '
                                       'start', once=True)
                return
            if self._matched_since is None:
                self._matched_since = now
            if (now - self._matched_since) * 1e-9 < cfg.start_delay:
                self._publish_command(ZERO)
                return
            self._t0 = now
            self.get_logger().info('trajectory started')
        if not cfg.loop and (stamp - self._t0) * 1e-9 >= self.trajectory.duration:
            self._finish()
            return
        # The command is held over [now, now + dt]: aim the feedforward at its middle.
        t_mid = now + int(0.5 * cfg.dt * 1e9)
        eta_d, _ = self.trajectory.sample(self._tau(stamp))
        eta_ff, eta_dot_ff = self.trajectory.sample(self._tau(t_mid))
        psi = eta[2] + zeta[2] * (t_mid - stamp) * 1e-9
        if not math.isfinite(psi):
            psi = eta[2]  # an absurd yaw rate in the odometry: do not extrapolate
        if not self._lookahead:
            command = tracking_command(eta, eta_d, eta_dot_ff, cfg.gains, psi)
        else:
            command = lookahead_command(eta, eta_d, eta_ff, eta_dot_ff, cfg.gains,
                                        cfg.lookahead, psi)
        command = saturate(command, cfg.max_linear_speed, cfg.max_angular_speed)
        if not conversions.is_finite(command):
            self.refused_commands += 1
            self.get_logger().error(
                'the tracking error is beyond floating-point range: sending zero',
                throttle_duration_sec=1.0)
            command = ZERO
        self._publish_command(command)
        reference_now, reference_rate = self.trajectory.sample(self._tau(now))
        self._reference_pub.publish(conversions.make_odometry(
            reference_now, world_to_body(reference_now[2], reference_rate),
            Time(nanoseconds=now).to_msg(), cfg.odom_frame_id, cfg.base_frame_id))

    def _on_path(self, msg):
        frames = {msg.header.frame_id} | {p.header.frame_id for p in msg.poses}
        frames.discard('')
        reason = None
        if len(msg.poses) < 2:
            reason = f'it has {len(msg.poses)} poses (need at least 2)'
        elif frames != {self.config.odom_frame_id}:
            reason = (f"its poses are in frame '{', '.join(sorted(frames)) or ''}', not "
                      f"'{self.config.odom_frame_id}'")
        else:
            stamps, eta = conversions.path_to_arrays(msg)
            try:
                if not conversions.is_finite(eta.ravel()):
                    raise ValueError('a pose is not finite')
                if np.all(stamps == 0.0):
                    stamps, eta = times_by_arc_length(eta, self.config.path_speed)
                trajectory = SampledTrajectory(stamps, eta)
            except ValueError as error:
                reason = str(error)
        if reason:
            self.refused_paths += 1
            self.get_logger().warning(f'refused ~/path: {reason}; the old trajectory stays',
                                      throttle_duration_sec=1.0)
            return
        self.get_logger().info(f'new path of {len(msg.poses)} poses, '
                               f'{trajectory.duration:.2f} s', throttle_duration_sec=1.0)
        self._set_trajectory(trajectory)

    def _on_start(self, request, response):
        self._restart()
        self.active = True
        response.success = True
        response.message = 'trajectory starts at the next odometry'
        return response

    def _on_stop(self, request, response):
        was_active = self.active and not self.finished
        self.active = False
        self._publish_command(ZERO)
        if was_active and self.stats.samples:
            self._log_summary('stopped')
        response.success = True
        response.message = 'stopped: zero command sent, holding'
        return response


def main(args=None):
    """Run the controller node until Ctrl-C or SIGTERM."""
    sys.exit(run(ControllerNode, 'controller', args))


if __name__ == '__main__':
    main()
