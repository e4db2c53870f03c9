"""
The ``controller`` node: tracks a trajectory through zeta = J^-1(psi) (eta_dot_d + K e).

An adapter: parameters -> ``ControllerConfig`` -> ``tracker.Tracker`` -> messages. Odometry in,
cmd_vel (and wheel_cmd for a wheeled drive) out every dt; the tracker holds the start / track /
outage / finish logic and this node logs the events it returns.
"""

import sys

from geometry_msgs.msg import Vector3Stamped
from mobile_robot_kinematics.core import tracker
from mobile_robot_kinematics.core.kinematics import ZETA_ZERO
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.fleet_control import FleetIO
from mobile_robot_kinematics.ros.node_common import (
    command_type, drop_clock_subscription, on_clock_jump_back, publisher, QOS, replace_timer)
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.node_parameters import (
    CONTROLLER_SPECS as SPECS, ControllerConfig, TRAJECTORY_PARAMETERS)
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

PATH_SAMPLES = 400


def _summary_line(what, s):
    goal = '' if s['goal'] is None else (
        f'; goal {s["goal"]}: {1e3 * s["goal_error"][0]:.1f} mm, '
        f'{s["goal_error"][1]:.3f} rad off')
    return (f'{what}: {s["duration"]:.2f} s tracked, position error RMS {1e3 * s["rms"]:.3f} mm, '
            f'max {1e3 * s["max"]:.3f} mm, final {1e3 * s["final"]:.3f} mm '
            f'({s["samples"]} odometry samples){goal}')


class ControllerNode(Node):
    """Publishes cmd_vel that drives the odometry along the desired trajectory."""

    def __init__(self, **kwargs):
        """Declare parameters and create the interfaces; ParameterError on a bad parameter."""
        super().__init__('controller', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        cfg = self.config = ControllerConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.drive = cfg.make_drive()
        self.refused_odometry = self.refused_paths = self.refused_commands = 0
        self.executor_name = 'events' if cfg.fleet else 'single_threaded'  # main()'s default
        self._warn_heading(None)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = publisher(self, Path, '~/desired_path', latched)
        self.create_subscription(Path, '~/path', self._on_path, QOS)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self._fleet = None
        if cfg.fleet:  # per-robot topics and one vectorized tracker: see fleet_control
            self._fleet = FleetIO(self, cfg, self.drive, self._report, self.get_logger())
            self.tracker = self._fleet.tracker
            self._started(cfg)
            return
        self.tracker = tracker.Tracker(cfg.tracker_config(self.drive), cfg.make_trajectory())
        self._cmd_pub = publisher(self, command_type(cfg.cmd_vel_stamped), 'cmd_vel')
        self._cmd_msg = conversions.make_command(ZETA_ZERO, cfg.cmd_vel_stamped, None,
                                                 cfg.base_frame_id)  # refilled each tick
        self._wheel_pub = None
        if self.drive is not None:
            self._wheel_pub = publisher(self, Float64MultiArray, 'wheel_cmd')
        self._reference_pub = publisher(self, Odometry, '~/reference')
        self._error_pub = publisher(self, Vector3Stamped, '~/tracking_error')
        self.create_subscription(Odometry, 'odom', self._on_odom, QOS)
        self._answered = None
        self._timer = None
        # Answering odometry, its stamp is the time: with sim time the clock follows the stamps
        # (set on each odometry) rather than waking for /clock as well each tick.
        self._clock_from_odometry = cfg.trigger == 'odometry' and drop_clock_subscription(self)
        if cfg.trigger == 'timer':
            self._timer = replace_timer(self, None, cfg.dt, self._on_timer)
            self._jump_handle = on_clock_jump_back(self, lambda jump: self._timer.reset())
        self._started(cfg)

    def _started(self, cfg):
        self._publish_desired_path()
        fleet = f'{cfg.robot_count} robots, ' if cfg.fleet else ''
        self.get_logger().info(  # also the first log line, which costs a few milliseconds
            f'{fleet}{cfg.trajectory_file or cfg.trajectory}, '
            f'{self.tracker.trajectory.duration:g} s, dt {cfg.dt:g} s, trigger {cfg.trigger}: '
            f"{'starts at the first odometry' if cfg.autostart else 'waiting for ~/start'}")

    @property
    def start_time(self):
        """Return the clock time (ns) at which the trajectory started, or None before."""
        return self.tracker.start_time

    # Set-up -----------------------------------------------------------------------------------

    def _warn_heading(self, old):
        """Warn, when it newly applies, that the robot cannot hold the configured heading."""
        def applies(cfg):
            lookahead = cfg is not None and cfg.tracker_config(self.drive).lookahead_law
            return lookahead and cfg.heading != 'tangent' and not cfg.trajectory_file
        if applies(self.config) and not applies(old):
            self.get_logger().warning(
                f"heading '{self.config.heading}' cannot be held by a robot that cannot move "
                'sideways; only the lookahead point is tracked')

    def _on_parameters_changed(self, names):
        old = self.config
        cfg = self.config = ControllerConfig(**self._param_table.values())
        self.drive = cfg.make_drive()
        self.tracker.config = cfg.tracker_config(self.drive)
        if names & TRAJECTORY_PARAMETERS:
            self._set_trajectory(cfg.make_trajectory())
        if self._fleet is not None:
            self._fleet.configure(cfg, self.drive)
        elif cfg.dt != old.dt and self._timer is not None:
            self._timer = replace_timer(self, self._timer, cfg.dt, self._on_timer)
        self._warn_heading(old)

    def _set_trajectory(self, trajectory):
        self.tracker.set_trajectory(trajectory)
        self._publish_desired_path()

    def _publish_desired_path(self):
        trajectory = self.tracker.trajectory
        eta, _ = trajectory.sample(np.linspace(0.0, trajectory.duration, PATH_SAMPLES))
        self._path_pub.publish(conversions.make_path(
            eta, self.get_clock().now().to_msg(), self.config.odom_frame_id))

    # Output -----------------------------------------------------------------------------------

    def _send(self, out, now_ns):
        if self._fleet is not None:
            return self._fleet.send(out, now_ns)
        cfg = self.config
        if out.command is not None:  # before the log lines, which can take milliseconds
            msg = self._cmd_msg
            if cfg.cmd_vel_stamped:
                conversions.ns_to_stamp(now_ns or 0, msg.header.stamp)
                conversions.zeta_to_twist(out.command, msg.twist)
            else:
                conversions.zeta_to_twist(out.command, msg)
            self._cmd_pub.publish(msg)
            if self._wheel_pub is not None:
                self._wheel_pub.publish(conversions.make_wheel_command(
                    self.drive.to_wheels(out.command)))
        if out.reference is not None and self._reference_pub.get_subscription_count():
            eta_d, zeta_d = out.reference
            self._reference_pub.publish(conversions.make_odometry(
                eta_d, zeta_d, Time(nanoseconds=now_ns).to_msg(), cfg.odom_frame_id,
                cfg.base_frame_id))
        for event in out.events:
            self._report(event)

    def _report(self, event):
        log = self.get_logger()
        kind = event.kind
        if kind in (tracker.LAP, tracker.FINISHED, tracker.STOPPED):
            name = f'lap {len(self.tracker.summaries)}' if kind == tracker.LAP else kind
            log.info(_summary_line(name, event.value))
        elif kind == tracker.STARTED:
            log.info('trajectory started')
        elif kind == tracker.WAITING:
            log.info('waiting for a cmd_vel (or wheel_cmd) subscriber to start', once=True)
        elif kind == tracker.OUTAGE:
            log.warning(f'no odometry for {event.value:g} s (odom_timeout): sending zero '
                        'commands until it returns')
        elif kind == tracker.CLOCK_BACK:
            log.warning(f'odometry jumped back by {event.value:.3f} s (a new time base): the '
                        'trajectory starts again')
        elif kind == tracker.RESUMED:
            log.info('odometry is back: tracking resumed')
        elif kind == tracker.REFUSED_ODOMETRY:
            self.refused_odometry += 1
            log.warning(f'ignored odometry with a non-finite value or a bad stamp (ignored so '
                        f'far: {self.refused_odometry})', throttle_duration_sec=1.0)
        elif kind == tracker.REFUSED_COMMAND:
            self.refused_commands += 1
            log.error('the tracking error is beyond floating-point range: sending zero',
                      throttle_duration_sec=1.0)

    # Callbacks --------------------------------------------------------------------------------

    def _on_odom(self, msg):
        eta, zeta = conversions.odometry_to_state(msg)
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        by_odometry = self.config.trigger == 'odometry'
        if self._clock_from_odometry and stamp:
            self.get_clock().set_ros_time_override(Time(nanoseconds=stamp))
        # Answering odometry, its stamp is the time: the run does not depend on /clock's arrival.
        now = stamp if by_odometry and stamp else self.get_clock().now().nanoseconds
        out = self.tracker.odometry(eta, zeta, stamp, now)
        for event in out.events:
            self._report(event)
        if out.error is not None and self._error_pub.get_subscription_count():
            self._error_pub.publish(conversions.make_vector3_stamped(
                out.error, msg.header.stamp, self.config.base_frame_id))
        if by_odometry and stamp and stamp != self._answered:  # each stamp answered once
            out = self.tracker.tick(stamp, self._listeners())
            self._send(out, stamp)
            if out.command is not None:
                self._answered = stamp

    def _listeners(self):
        listeners = self._cmd_pub.get_subscription_count()
        if self._wheel_pub is not None:
            listeners += self._wheel_pub.get_subscription_count()
        return listeners

    def _on_timer(self):
        now = self.get_clock().now().nanoseconds or None
        self._send(self.tracker.tick(now, self._listeners()), now)

    def _on_path(self, msg):
        trajectory, reason = conversions.path_to_trajectory(msg, self.config.odom_frame_id,
                                                            self.config.path_speed)
        if reason:
            self.refused_paths += 1
            self.get_logger().warning(f'refused ~/path: {reason}; the old trajectory stays',
                                      throttle_duration_sec=1.0)
            return
        self.get_logger().info(f'new path of {len(msg.poses)} poses, '
                               f'{trajectory.duration:.2f} s', throttle_duration_sec=1.0)
        self._set_trajectory(trajectory)

    def _on_start(self, request, response):
        self.tracker.start()
        response.success = True
        response.message = 'trajectory starts at the next odometry'
        return response

    def _on_stop(self, request, response):
        self._send(self.tracker.stop(), self.get_clock().now().nanoseconds)
        response.success = True
        response.message = 'stopped: zero command sent, holding'
        return response


def main(args=None):
    """Run the controller node until Ctrl-C or SIGTERM."""
    sys.exit(run(ControllerNode, 'controller', args))


if __name__ == '__main__':
    main()
