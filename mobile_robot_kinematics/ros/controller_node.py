"""
The ``controller`` node: tracks a trajectory through zeta = J^-1(psi) (eta_dot_d + K e).

One robot, or with ``robot_count`` a fleet scoped by robot name as the simulator's. An adapter:
parameters -> ``ControllerConfig`` -> ``core.tracker.Tracker`` (N rows) -> messages.

In real time (``trigger: timer``) a robot counts as listening once a command sent to it has been
acknowledged by a subscriber (reliable delivery confirmed), not merely when a subscriber is
matched: DDS discovery can show a publisher its subscriber before the subscriber has matched
it, and the first commands would be lost. Until then it gets zero commands, which is what the
start waits on. Answering odometry (lock-step), the simulator's next odometry is that evidence.
"""

import sys
import time

from geometry_msgs.msg import Vector3Stamped
from mobile_robot_kinematics.core.events import TrackerEvent
from mobile_robot_kinematics.core.tracker import State, Tracker
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.node_common import (
    command_type, drop_clock_subscription, EventLog, INFO, on_clock_jump_back, ONCE, publisher,
    QOS, replace_timer, scoped, WARN)
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.node_parameters import (
    CONTROLLER_SPECS as SPECS, ControllerConfig, TRAJECTORY_PARAMETERS)
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

PATH_SAMPLES = 400
MESSAGES = {  # event kind: (level, text) of the events logged as they are
    TrackerEvent.STARTED: (INFO, 'trajectory started'),
    TrackerEvent.RESUMED: (INFO, 'odometry is back: tracking resumed'),
    TrackerEvent.WAITING: (ONCE, 'waiting for a cmd_vel (or wheel_cmd) subscriber to start'),
    TrackerEvent.LOST: (WARN, 'no odometry {value:g} s (odom_timeout) after the others were '
                        'ready: starting without it'),
    TrackerEvent.OUTAGE: (WARN, 'no odometry for {value:g} s (odom_timeout): sending zero '
                          'commands until it returns'),
    TrackerEvent.CLOCK_BACK: (WARN, 'odometry jumped back by {value:.3f} s (a new time base): '
                              'the trajectory starts again'),
    TrackerEvent.REFUSED_ODOMETRY: (WARN, 'ignored odometry with a non-finite value or a bad '
                                    'stamp'),
    TrackerEvent.REFUSED_COMMAND: (WARN, 'the tracking error is beyond floating-point range: '
                                   'sending zero'),
}
SUMMARIES = (TrackerEvent.LAP, TrackerEvent.FINISHED, TrackerEvent.STOPPED)
ACK_WAIT = 0.02  # s a tick may wait, all robots together, for acknowledgements at the start


def summary_line(what, s, names):
    """Return the log line of a run's summary: the robot's, or the fleet's with its worst."""
    goal = '' if s['goal'] is None else (
        f'; goal {s["goal"]}: {1e3 * s["goal_error"][0]:.1f} mm, '
        f'{s["goal_error"][1]:.3f} rad off')
    if s['robots'] == 1:
        return (f'{what}: {s["duration"]:.2f} s tracked, position error RMS '
                f'{1e3 * s["rms"]:.3f} mm, max {1e3 * s["max"]:.3f} mm, final '
                f'{1e3 * s["final"]:.3f} mm ({s["samples"]} odometry samples){goal}')
    lost = [names[i] for i in s['lost']]
    lost = f'; no odometry from {_few(lost)}' if lost else ''
    return (f'{what}: {s["robots"]} robots, {s["duration"]:.2f} s tracked, position error RMS '
            f'{1e3 * s["rms"]:.3f} mm over the fleet, max {1e3 * s["max"]:.3f} mm, worst '
            f'{names[s["worst_robot"]]} (RMS {1e3 * s["worst_rms"]:.3f} mm); {s["reached"]} of '
            f'{s["robots"]} within goal_tolerance{lost}')


def _few(names):
    return ', '.join(names[:5]) + (f' and {len(names) - 5} more' if names[5:] else '')


class ControllerNode(Node):
    """Publishes cmd_vel that drives each robot's odometry along the desired trajectory."""

    def __init__(self, **kwargs):
        """Declare parameters and create the interfaces; ParameterError on a bad parameter."""
        super().__init__('controller', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        cfg = self.config = ControllerConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.drive = cfg.make_drive()
        self.refused_odometry = self.refused_paths = self.refused_commands = 0
        self.executor_name = 'events'  # main()'s default: see the README's Performance
        names = self.names = cfg.robot_names()
        self._log = EventLog(self, MESSAGES, names)
        self.tracker = Tracker(cfg.tracker_config(self.drive), cfg.make_trajectory(),
                               cfg.start_poses() if cfg.fleet else None)
        self._warn_heading(None)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = publisher(self, Path, '~/desired_path', latched)
        self.create_subscription(Path, '~/path', self._on_path, QOS)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/stop', self._on_stop)
        kind = command_type(cfg.cmd_vel_stamped)
        self._cmd = [publisher(self, kind, scoped(n, 'cmd_vel')) for n in names]
        self._writers = [conversions.CdrWriter('twist_stamped', scoped(n, cfg.base_frame_id))
                         if cfg.cmd_vel_stamped else conversions.CdrWriter('twist')
                         for n in names]
        self._wheels = None
        if self.drive is not None:
            self._wheels = [publisher(self, Float64MultiArray, scoped(n, 'wheel_cmd'))
                            for n in names]
        self._feedback = None
        if not cfg.fleet or cfg.fleet_feedback:
            self._feedback = [(publisher(self, Odometry, '~/' + scoped(n, 'reference')),
                               publisher(self, Vector3Stamped, '~/' + scoped(n, 'tracking_error')))
                              for n in names]
        self._confirmed = np.zeros(len(names), dtype=bool)  # a subscriber acknowledged one
        self._sent_any, self._all_sent = np.zeros(len(names), dtype=bool), False
        for i, name in enumerate(names):
            self.create_subscription(Odometry, scoped(name, 'odom'),  # raw: conversions' CDR
                                     lambda data, i=i: self._on_odom(data, i), QOS, raw=True)
        # Answering odometry, its stamp is the time: with sim time the clock follows the stamps
        # (set on each odometry) rather than waking for /clock as well each tick.
        self._clock_from_odometry = cfg.trigger == 'odometry' and drop_clock_subscription(self)
        # Lock-step: the stamp being gathered, how many robots have sent it, the last answered.
        self._answering, self._answers, self._answered = None, 0, None
        self._reference_listeners = []  # robots whose ~/reference has a subscriber (per tick)
        self._timer = None
        if cfg.trigger == 'timer':
            self._timer = replace_timer(self, None, cfg.dt, self._on_timer)
            self._jump_handle = on_clock_jump_back(self, lambda jump: self._timer.reset())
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
        if cfg.dt != old.dt and self._timer is not None:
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

    def _listeners(self):
        """Return each robot's listening: its subscribers, once one acknowledged a command."""
        wheels = self._wheels or [None] * len(self._cmd)
        counts = [cmd.get_subscription_count() + (
            wheel.get_subscription_count() if wheel is not None else 0)
            for cmd, wheel in zip(self._cmd, wheels)]
        if self._timer is None:
            return counts
        counts = np.array(counts)
        deadline = time.monotonic() + ACK_WAIT
        for i in np.flatnonzero(~self._confirmed & self._sent_any & (counts > 0)).tolist():
            # Acknowledged: the subscriber has matched us too, so what follows arrives.
            wait = Duration(seconds=max(0.0, deadline - time.monotonic()))
            self._confirmed[i] = all(p.wait_for_all_acked(wait) for p in (self._cmd[i], wheels[i])
                                     if p is not None and p.get_subscription_count())
        self._confirmed &= counts > 0
        self._sent_any &= counts > 0
        self._all_sent = bool(self._sent_any.all())
        return counts * self._confirmed

    def _send(self, out, now_ns):
        """Publish commands (zeros to robots not yet confirmed), feedback; return if sent."""
        command = out.command
        if command is None and self._timer is not None and not self._confirmed.all() and \
                self.tracker.state is State.WAITING_FOR_LISTENER:
            command = np.zeros((len(self.names), 3))  # zeros until each robot confirmed one
        if command is not None:  # before the log lines, which can take milliseconds
            stamp = now_ns or 0
            for pub, writer, zeta in zip(self._cmd, self._writers, command.tolist()):
                pub.publish(writer.message(zeta, stamp_ns=stamp))
            if self._wheels is not None:
                for pub, speeds in zip(self._wheels, self.drive.to_wheels(command).tolist()):
                    pub.publish(conversions.make_wheel_command(speeds))
            if not self._all_sent:
                self._sent_any[:] = self._all_sent = True
        if self._feedback is not None:
            if out.reference is not None:
                self._publish_references(out.reference, now_ns)
            for i, stamp_ns, error in zip(*(out.errors or ((), (), ()))):
                self._publish_error(i, error, conversions.ns_to_stamp(stamp_ns))
        self._report(out.events)
        return command is not None

    def _publish_references(self, reference, now_ns):
        cfg, eta_d, zeta_d = self.config, *reference
        stamp = Time(nanoseconds=now_ns).to_msg()
        for i in self._reference_listeners:
            name = self.names[i]
            self._feedback[i][0].publish(conversions.make_odometry(
                eta_d[i].tolist(), zeta_d[i].tolist(), stamp,
                scoped(name, cfg.odom_frame_id), scoped(name, cfg.base_frame_id)))

    def _publish_error(self, i, error, stamp):
        pub = self._feedback[i][1]
        if pub.get_subscription_count():
            pub.publish(conversions.make_vector3_stamped(
                error, stamp, scoped(self.names[i], self.config.base_frame_id)))

    def _report(self, events):
        """Count the refused inputs, log the summaries and the events of the table."""
        for event in events:
            if event.kind is TrackerEvent.REFUSED_ODOMETRY:
                self.refused_odometry += 1
            elif event.kind is TrackerEvent.REFUSED_COMMAND:
                self.refused_commands += 1
            elif event.kind in SUMMARIES:
                what = f'lap {len(self.tracker.summaries)}' if event.kind is TrackerEvent.LAP \
                    else event.kind.value
                self.get_logger().info(summary_line(what, event.value, self.names))
        self._log.log(events)

    # Callbacks --------------------------------------------------------------------------------

    def _on_odom(self, data, i=0):
        """Take robot i's serialized Odometry."""
        eta, zeta, stamp = conversions.odometry_from_cdr(data)
        by_odometry = self._timer is None
        if self._clock_from_odometry and stamp:
            self.get_clock().set_ros_time_override(Time(nanoseconds=stamp))
        # Answering odometry, its stamp is the time: the run does not depend on /clock's arrival.
        now = stamp if by_odometry and stamp else self.get_clock().now().nanoseconds
        previous = self.tracker.stamp.item(i)
        events = self.tracker.odometry(eta, zeta, stamp, now, i)
        if events:
            if any(event.kind is TrackerEvent.CLOCK_BACK for event in events):
                self._answering = self._answered = None  # a new simulator: start as the first
            self._report(events)
        if by_odometry and stamp and self.tracker.stamp.item(i) == stamp:
            self._answer(stamp, fresh=previous != stamp)

    def _answer(self, stamp, fresh):
        """Lock-step: once every robot not lost has odometry of a stamp, answer it, once."""
        if self._answered is not None and stamp <= self._answered:
            return  # answered already (a repeated or late sample)
        if stamp != self._answering:
            self._answering, self._answers = stamp, 0
        self._answers += fresh
        if self._answers >= self.tracker.live_count:
            if self._send(self._tick(stamp), stamp):
                self._answered = stamp

    def _tick(self, now):
        """Tick the tracker; references only when someone listens to them."""
        self._reference_listeners = [] if self._feedback is None else [
            i for i, (pub, _) in enumerate(self._feedback) if pub.get_subscription_count()]
        return self.tracker.tick(now, self._listeners(),
                                 references=bool(self._reference_listeners))

    def _on_timer(self):
        now = self.get_clock().now().nanoseconds or None
        self._send(self._tick(now), now)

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
