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

from mobile_robot_kinematics.core.events import TrackerEvent
from mobile_robot_kinematics.core.parameters import (
    CONTROLLER_SPECS as SPECS, ControllerConfig, TRAJECTORY_PARAMETERS)
from mobile_robot_kinematics.core.tracker import State, Tracker
from mobile_robot_kinematics.resources import TrajectoryFiles
from mobile_robot_kinematics.ros import cdr, conversions
from mobile_robot_kinematics.ros.callbacks import guarded
from mobile_robot_kinematics.ros.controller_io import (
    Commands, Feedback, MESSAGES, PATH_SAMPLES, robot_lines, SUMMARIES, summary_line)
from mobile_robot_kinematics.ros.node_common import (
    drop_clock_subscription, EventLog, on_clock_jump_back, publisher, QOS, replace_timer, scoped)
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time
from std_srvs.srv import Trigger


class ControllerNode(Node):
    """Publishes cmd_vel that drives each robot's odometry along the desired trajectory."""

    def __init__(self, **kwargs):
        """Declare parameters and create the interfaces; ParameterError on a bad parameter."""
        super().__init__('controller', **kwargs)
        self._trajectory_files = TrajectoryFiles()
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed,
                                           checks={'trajectory_file':
                                                   self._trajectory_files.reason})
        cfg = self.config = ControllerConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.drive = cfg.make_drive()
        self.refused_odometry = self.refused_paths = self.refused_commands = 0
        self.executor_name = 'events'  # main()'s default: bench/RESULTS.md, sections 3 and 7
        names = self.names = cfg.entity_names()
        self._log = EventLog(self, MESSAGES, names)
        self.tracker = Tracker(cfg.tracker_config(self.drive),
                               cfg.make_trajectory(self._trajectory_files.load),
                               cfg.start_poses() if cfg.fleet else None)
        self._warn_heading(None)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._path_pub = publisher(self, Path, '~/desired_path', latched)
        self.create_subscription(Path, '~/path', self._on_path, QOS)
        self.create_service(Trigger, '~/start', self._on_start)
        self.create_service(Trigger, '~/stop', self._on_stop)
        self.commands = Commands(self, names, cfg, self.drive)
        self._feedback = Feedback(self, names) if not cfg.fleet or cfg.fleet_feedback else None
        for i, name in enumerate(names):
            self.create_subscription(Odometry, scoped(name, 'odom'), guarded(  # raw: the CDR
                self, lambda data, i=i: self._on_odom(data, i), scoped(name, 'odom')), QOS,
                raw=True)
        # Answering odometry, its stamp is the time: with sim time the clock follows the stamps
        # (set on each odometry) rather than waking for /clock as well each tick.
        self._clock_from_odometry = cfg.trigger == 'odometry' and drop_clock_subscription(self)
        # Lock-step: the stamp being gathered, how many robots have sent it, the last answered.
        self._answering, self._answers, self._answered = None, 0, None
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
            self._set_trajectory(cfg.make_trajectory(self._trajectory_files.load))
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

    def _send(self, out, now_ns):
        """Publish commands (zeros to robots not yet confirmed), feedback; return if sent."""
        command = out.command
        if command is None and self._timer is not None and not self.commands.confirmed.all() \
                and self.tracker.state is State.WAITING_FOR_LISTENER:
            command = np.zeros((len(self.names), 3))  # zeros until each robot confirmed one
        if command is not None:  # before the log lines, which can take milliseconds
            self.commands.send(command, now_ns or 0, self.drive)
        if self._feedback is not None:
            self._feedback.publish(out, now_ns)
        self._report(out.events)
        return command is not None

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
                logger = self.get_logger()
                logger.info(summary_line(what, event.value, self.names))
                for line in robot_lines(event.value, self.names, self.config.summary_robots):
                    logger.info(line)
        self._log.log(events)

    # Callbacks --------------------------------------------------------------------------------

    def _on_odom(self, data, i=0):
        """Take robot i's serialized Odometry."""
        eta, zeta, stamp = cdr.odometry_from_cdr(data)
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
        listening = self._feedback is not None and self._feedback.count_listeners()
        return self.tracker.tick(now, self.commands.listeners(self._timer is not None),
                                 references=bool(listening))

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
