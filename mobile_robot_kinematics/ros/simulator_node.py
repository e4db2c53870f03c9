"""
The ``simulator`` node: cmd_vel (u, v, r) in, nav_msgs/Odometry out, integrated every dt.

One robot, or with ``robot_count`` a fleet whose topics and frames are scoped by robot name.

An adapter: parameters -> ``SimulatorConfig`` -> ``plant.Plant`` -> messages. The plant owns the
time rules (a command applies from when it arrives, catch-up, cmd_timeout, clock jumps, gaps);
this node gives it the node clock's time (sim time aware; 0 means no clock yet) and turns the
events it returns into log lines.
"""

import sys

from geometry_msgs.msg import PoseWithCovarianceStamped
from mobile_robot_kinematics.core import plant
from mobile_robot_kinematics.core.events import ClockEvent, PlantEvent
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.clock_driver import ClockDriver
from mobile_robot_kinematics.ros.node_common import (
    command_type, EventLog, on_clock_jump_back, ONCE, QOS, replace_timer, scoped, WARN)
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.node_parameters import SIMULATOR_SPECS as SPECS, SimulatorConfig
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from mobile_robot_kinematics.ros.simulator_outputs import Outputs
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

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
    ClockEvent.WAITING: (ONCE, 'lock-step: the clock stands at clock_start until a controller '
                         'answers the odometry'),
    ClockEvent.TIMED_OUT: (WARN, 'lock-step: no answer within lockstep_timeout ({value:g} s): '
                           'the clock runs on at speed_factor'),
    ClockEvent.RESUMED: (WARN, 'lock-step: answers are back, the clock waits for them again'),
}
REFUSED = (PlantEvent.REFUSED_COMMAND, PlantEvent.REFUSED_OVERFLOW, PlantEvent.REFUSED_WHEELS)
LATE_TICKS = 25  # at most this many overdue ticks are published at once; older ones are skipped


class SimulatorNode(Node):
    """A kinematic robot: integrates eta_dot = J(psi) zeta for the commanded zeta."""

    def __init__(self, **kwargs):
        """Declare parameters, create the interfaces; ParameterError on a bad parameter."""
        super().__init__('simulator', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        cfg = self.config = SimulatorConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.plant = plant.Plant(cfg.plant_config(), cfg.start_poses(cfg.initial_pose))
        self.refused_commands = self.refused_poses = self.timeouts = self.ticks = 0
        self.executor_name = 'events'  # main()'s default: see the README's Performance
        names = self.names = cfg.robot_names()
        self._log = EventLog(self, MESSAGES, names)
        self._joint_names = []
        if self.plant.drive is not None:
            self._joint_names = [cfg.wheel_joint_prefix + n for n in self.plant.drive.wheel_names]
        self._command_subs, self._stamped = [], cfg.cmd_vel_stamped
        for i, name in enumerate(names):  # each callback knows its robot by index
            self._command_subs.append(self.create_subscription(  # raw: see conversions' CDR
                command_type(cfg.cmd_vel_stamped), scoped(name, 'cmd_vel'),
                lambda data, i=i: self._on_cmd_vel(data, i), QOS, raw=True))
            if self.plant.drive is not None:
                self._command_subs.append(self.create_subscription(
                    Float64MultiArray, scoped(name, 'wheel_cmd'),
                    lambda msg, i=i: self._on_wheel_cmd(msg, i), QOS))
            self.create_subscription(PoseWithCovarianceStamped, scoped(name, 'initialpose'),
                                     lambda msg, i=i: self._on_initial_pose(msg, i), QOS)
        self._outputs = Outputs(self, names, self.plant, self._joint_names, cfg)
        self._outputs.configure(cfg)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.get_logger().info(  # also the first log line, which costs a few milliseconds
            (f'{len(names)} robots {names[0]} .. {names[-1]}, ' if cfg.fleet else '')
            + f'drive {cfg.drive}, dt {cfg.dt:g} s, {cfg.integration_method}, time: '
            + ('publishes /clock' + (' in lock-step' if cfg.lockstep else
                                     f' at speed_factor {cfg.speed_factor:g}')
               if cfg.publish_clock else 'the node clock'))
        self._driver = self._external_ns = self._expected = None
        if cfg.publish_clock:  # the simulator owns time: it steps it and publishes /clock
            self._driver = ClockDriver(self, cfg, self._on_clock_tick, self._report)
            return
        self._next_tick = None  # on the timer's schedule: t0 + k dt (see _catch_up)
        self._timer = replace_timer(self, None, cfg.dt, self._on_timer)
        self._jump_handle = on_clock_jump_back(self, self._on_clock_jump)  # re-arm, new base

    # State ------------------------------------------------------------------------------------

    eta = property(lambda self: self.plant.pose(0), doc='The pose (x, y, psi) in odom.')
    zeta = property(lambda self: self.plant.twist(0), doc='The body velocity (u, v, r) applied.')
    omega = property(lambda self: tuple(self.plant.omega[0].tolist()),
                     doc="The wheel speeds (rad/s) applied; empty for drive 'body'.")
    wheel_angles = property(lambda self: tuple(self.plant.wheel_angles[0].tolist()),
                            doc="The integrated wheel angles (rad); empty for drive 'body'.")

    def set_clock(self, t_ns):
        """Take the time from the caller from now on (the test kit): commands apply at t_ns."""
        self._external_ns = t_ns

    def tick(self, t_ns):
        """Advance to t_ns and publish the tick's odometry: the timer's work, done by a caller."""
        self.set_clock(t_ns)
        self._on_clock_tick(t_ns, True)

    # Set-up -----------------------------------------------------------------------------------

    def _on_parameters_changed(self, names):
        old, cfg = self.config, SimulatorConfig(**self._param_table.values())
        self.config = cfg
        self.plant.configure(cfg.plant_config())
        self.plant.set_initial_poses(cfg.start_poses(cfg.initial_pose))
        self._outputs.configure(cfg)
        if self._driver is not None:
            self._driver.configure(cfg)
        elif cfg.dt != old.dt:
            self._timer = replace_timer(self, self._timer, cfg.dt, self._on_timer)
            self._next_tick = None

    # Time -------------------------------------------------------------------------------------

    def _now(self):
        """Return the time in ns: ours with publish_clock, else the node clock's (or None)."""
        if self._driver is not None:
            return self._driver.time_ns
        if self._external_ns is not None:
            return self._external_ns
        return self.get_clock().now().nanoseconds or None

    _dt_ns = property(lambda self: int(round(self.config.dt * 1e9)))

    def _time(self):
        """Return the time in ns (or None), after running every tick due by then."""
        now = self._now()
        if now is not None and self._driver is None and self._external_ns is None:
            self._catch_up(now)
        return now

    def _catch_up(self, now):
        """
        Run the ticks due by ``now`` on the timer's grid, each at its own time.

        Ticks are stamped t0 + k dt. A tick comes from the timer, or first from a callback
        that needs the time (a command): so a late timer (a flood of commands, a busy machine)
        delays ticks but loses none, and a command never moves the plant past a due tick.
        """
        tick = self._next_tick
        if tick is None or now < tick:
            return
        dt = self._dt_ns
        due = (now - tick) // dt + 1
        if due > LATE_TICKS:  # a long stall: only the latest tick, the plant integrates the gap
            tick += (due - 1) * dt
            due = 1
        for _ in range(due):
            self._on_clock_tick(tick, True)
            tick += dt
        self._next_tick = tick

    def _answered(self, stamp_ns):
        """In lock-step, count a command as an answer of the tick (see sim_clock)."""
        if self._driver is not None:
            if self._expected is None:  # counted once a tick: a fleet has many subscriptions
                self._expected = sum(sub.get_publisher_count() for sub in self._command_subs)
            self._driver.answer(stamp_ns, self._expected)

    def _report(self, events):
        """Count the plant's events and log them (warnings throttled; some only once)."""
        for event in events:
            if event.kind in REFUSED:
                self.refused_commands += 1
            elif event.kind == PlantEvent.REFUSED_POSE:
                self.refused_poses += 1
            elif event.kind == PlantEvent.TIMEOUT:
                self.timeouts += 1
        self._log.log(events)

    def _on_clock_jump(self, jump):
        now = self._now()
        if now is not None:
            self._report(self.plant.advance(now))
        self._next_tick = None
        self._timer.reset()

    def _publish(self, robots=None):
        self._outputs.publish(self.plant.time_ns or 0, robots)

    # Callbacks --------------------------------------------------------------------------------

    def _on_timer(self):
        now = self._now()
        if now is None:
            return
        if self._next_tick is None:  # the time this call was due: the grid's origin
            until = self._timer.time_until_next_call()
            self._next_tick = now if until is None else min(now, now + until - self._dt_ns)
        self._catch_up(now)

    def _on_clock_tick(self, t_ns, stepped):
        events = self.plant.advance(t_ns)
        if events:
            self._report(events)
        self._expected = None
        self.ticks += stepped
        self._publish()

    def _who(self, i):
        """Return 'name: ' of robot i in a fleet, '' for the single robot (log lines)."""
        return f'{self.names[i]}: ' if self.names[i] else ''

    def _on_cmd_vel(self, data, i=0):
        """Take robot i's serialized Twist (or TwistStamped)."""
        zeta, stamp = conversions.twist_from_cdr(data, self._stamped)
        if self._stamped and stamp is None:
            self.refused_commands += 1
            self.get_logger().warning(
                f'{self._who(i)}refused cmd_vel with a negative stamp: stopping',
                throttle_duration_sec=1.0)
            self._report(self.plant.command(i, plant.ZETA_ZERO, self._time()))
            return
        events = self.plant.command(i, zeta, self._time(), stamp or None)
        if events:
            self._report(events)
        self._answered(stamp or None)

    def _on_wheel_cmd(self, msg, i=0):
        events = self.plant.command_wheels(i, msg.data, self._time())
        if events and events[-1].kind == PlantEvent.REFUSED_WHEELS:
            self.get_logger().warning(
                f'{self._who(i)}refused wheel_cmd {list(msg.data)[:8]}: need '
                f'{len(self._joint_names)} finite wheel speeds '
                f'({", ".join(self._joint_names)}): stopping',
                throttle_duration_sec=1.0)
        self._report(events)
        self._answered(None)

    def _on_initial_pose(self, msg, i=0):
        frame, odom = msg.header.frame_id, self._outputs.frames[i][0]
        if frame != odom:
            self.refused_poses += 1
            self.get_logger().warning(
                f"{self._who(i)}refused initialpose in frame '{frame}': poses must be in "
                f"'{odom}'", throttle_duration_sec=1.0)
            return
        events = self.plant.set_pose(i, conversions.pose_to_eta(msg.pose.pose), self._time())
        self._report(events)
        if not events or events[-1].kind != PlantEvent.REFUSED_POSE:
            x, y, psi = self.plant.pose(i)
            self.get_logger().info(f'{self._who(i)}pose set to x={x:.3g} y={y:.3g} '
                                   f'psi={psi:.3f}', throttle_duration_sec=1.0)
            self._publish([i])

    def _on_reset(self, request, response):
        self.plant.reset(self._time())
        self._publish()
        response.success = True
        response.message = (f'{self.plant.count} robots reset to their initial poses, commands '
                            'cleared' if self.config.fleet else
                            f'pose reset to {list(self.eta)}, command cleared')
        return response


def main(args=None):
    """Run the simulator node until Ctrl-C or SIGTERM."""
    sys.exit(run(SimulatorNode, 'simulator', args))


if __name__ == '__main__':
    main()
