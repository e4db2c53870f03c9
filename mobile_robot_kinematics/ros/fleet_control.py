"""
The controller node's side of a fleet: per-robot odometry in, per-robot commands out.

Robot i (named as the simulator names it) is heard on ``<name>/odom`` and driven on
``<name>/cmd_vel`` (and ``<name>/wheel_cmd``); with ``fleet_feedback`` it also gets
``~/<name>/reference`` and ``~/<name>/tracking_error``. One timer ticks the ``FleetTracker``
(or, with ``trigger: odometry``, every robot's odometry of one stamp: lock-step); the command
messages are made once and refilled.
"""

from geometry_msgs.msg import Vector3Stamped
from mobile_robot_kinematics.core.control import body_error
from mobile_robot_kinematics.core.fleet_tracker import FleetTracker
from mobile_robot_kinematics.core.tracker import (
    FINISHED, LAP, OUTAGE, REFUSED_COMMAND, REFUSED_ODOMETRY, RESUMED, STOPPED)
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.node_common import (
    command_type, on_clock_jump_back, publisher, QOS, replace_timer, scoped)
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray


class FleetIO:
    """The topics and the timer of a fleet controller, around its FleetTracker."""

    def __init__(self, node, cfg, drive, report, logger):
        """Create every robot's topics and the timer; ``report`` logs the events of one robot."""
        self._node, self._cfg, self._drive = node, cfg, drive
        self._node_report, self._logger = report, logger
        self.names = names = cfg.robot_names()
        self.tracker = FleetTracker(cfg.tracker_config(drive), cfg.make_trajectory(),
                                    cfg.start_poses())
        kind = command_type(cfg.cmd_vel_stamped)
        self._cmd = [publisher(node, kind, scoped(n, 'cmd_vel')) for n in names]
        self._msgs = [conversions.make_command((0.0, 0.0, 0.0), cfg.cmd_vel_stamped, None,
                                               scoped(n, cfg.base_frame_id)) for n in names]
        self._wheels = None
        if drive is not None:
            self._wheels = [publisher(node, Float64MultiArray, scoped(n, 'wheel_cmd'))
                            for n in names]
        self._feedback = None
        if cfg.fleet_feedback:
            self._feedback = [(publisher(node, Odometry, f'~/{n}/reference'),
                               publisher(node, Vector3Stamped, f'~/{n}/tracking_error'))
                              for n in names]
        for i, name in enumerate(names):
            node.create_subscription(Odometry, scoped(name, 'odom'),
                                     lambda msg, i=i: self._on_odom(msg, i), QOS)
        self.timer = self._answered = None
        if cfg.trigger == 'timer':
            self.timer = replace_timer(node, None, cfg.dt, self.on_timer)
            self._jump_handle = on_clock_jump_back(node, lambda jump: self.timer.reset())

    def configure(self, cfg, drive):
        """Take new live parameters (the law's settings, dt)."""
        old, self._cfg, self._drive = self._cfg, cfg, drive
        self.tracker.config = cfg.tracker_config(drive)
        if cfg.dt != old.dt and self.timer is not None:
            self.timer = replace_timer(self._node, self.timer, cfg.dt, self.on_timer)

    def listeners_ready(self):
        """Return True when every robot's command topic has a subscriber."""
        pubs = self._cmd if self._wheels is None else self._wheels
        return all(pub.get_subscription_count() for pub in pubs)

    def _on_odom(self, msg, i):
        eta, zeta = conversions.odometry_to_state(msg)
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        by_odometry = self.timer is None
        # Answering odometry, its stamp is the time: the run does not depend on /clock's arrival.
        now = stamp if by_odometry and stamp else self._node.get_clock().now().nanoseconds
        for event in self.tracker.odometry(i, eta, zeta, stamp, now):
            self._report(event)
        # Lock-step: once every robot's odometry of this stamp is in, answer it, once.
        if by_odometry and stamp and stamp != self._answered and \
                (self.tracker.stamp == stamp).all():
            out = self.tracker.tick(stamp, self.listeners_ready)
            self.send(out, stamp)
            if out.command is not None:
                self._answered = stamp

    def on_timer(self):
        """Tick the fleet and send what it says."""
        now = self._node.get_clock().now().nanoseconds or None
        self.send(self.tracker.tick(now, self.listeners_ready), now)

    def send(self, out, now_ns):
        """Publish the commands (before the log lines), the feedback, then report events."""
        cfg = self._cfg
        if out.command is not None:
            stamp = Time(nanoseconds=now_ns or 0).to_msg()
            rows = out.command.tolist()
            for pub, msg, zeta in zip(self._cmd, self._msgs, rows):
                if cfg.cmd_vel_stamped:
                    msg.header.stamp = stamp
                conversions.zeta_to_twist(zeta, msg.twist if cfg.cmd_vel_stamped else msg)
                pub.publish(msg)
            if self._wheels is not None:
                omega = self._drive.to_wheels(out.command).tolist()
                for pub, speeds in zip(self._wheels, omega):
                    pub.publish(conversions.make_wheel_command(speeds))
        if self._feedback is not None and out.reference is not None:
            self._publish_feedback(out, Time(nanoseconds=now_ns or 0).to_msg())
        for event in out.events:
            self._report(event)

    def _publish_feedback(self, out, stamp):
        cfg, tracker = self._cfg, self.tracker
        names, eta_d = self.names, out.reference.tolist()
        error = np.stack(body_error(out.reference.T, tracker.eta.T), axis=-1).tolist()
        for i, (reference, tracking_error) in enumerate(self._feedback):
            reference.publish(conversions.make_odometry(
                eta_d[i], (0.0, 0.0, 0.0), stamp, scoped(names[i], cfg.odom_frame_id),
                scoped(names[i], cfg.base_frame_id)))
            tracking_error.publish(conversions.make_vector3_stamped(
                error[i], stamp, scoped(names[i], cfg.base_frame_id)))

    # Events -----------------------------------------------------------------------------------

    def _report(self, event):
        """Log a fleet event (with robot names); the rest as the single robot's."""
        kind, log, names = event.kind, self._logger, self.names
        if kind in (LAP, FINISHED, STOPPED):
            what = f'lap {len(self.tracker.summaries)}' if kind == LAP else kind
            s = event.value
            log.info(f'{what}: {s["robots"]} robots, {s["duration"]:.2f} s tracked, position '
                     f'error RMS {1e3 * s["rms"]:.3f} mm over the fleet, max {1e3 * s["max"]:.3f} '
                     f'mm, worst {names[s["worst_robot"]]} (RMS {1e3 * s["worst_rms"]:.3f} mm); '
                     f'{s["reached"]} of {s["robots"]} within goal_tolerance at the end')
        elif kind in (OUTAGE, RESUMED):
            robots = [names[i] for i in event.value]
            shown = ', '.join(robots[:5]) + (f' and {len(robots) - 5} more' if robots[5:] else '')
            if kind == OUTAGE:
                log.warning(f'no odometry for {self._cfg.odom_timeout:g} s (odom_timeout) from '
                            f'{shown}: zero commands to them until it returns')
            else:
                log.info(f'odometry is back from {shown}')
        elif kind == REFUSED_ODOMETRY:
            self._node.refused_odometry += 1
            log.warning(f'{names[event.robot]}: ignored odometry with a non-finite value or a '
                        f'bad stamp (ignored so far: {self._node.refused_odometry})',
                        throttle_duration_sec=1.0)
        elif kind == REFUSED_COMMAND:
            self._node.refused_commands += event.value
            log.error(f'{event.value} robots: the tracking error is beyond floating-point '
                      'range: sending zero', throttle_duration_sec=1.0)
        else:
            self._node_report(event)
