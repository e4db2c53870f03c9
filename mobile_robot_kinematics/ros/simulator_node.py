"""
The ``simulator`` node: cmd_vel (u, v, r) in, nav_msgs/Odometry out, integrated every dt.

One robot, or with ``robot_count`` a fleet whose topics and frames are scoped by robot name.

An adapter: parameters -> ``SimulatorConfig`` -> ``plant.Plant`` -> messages. The plant owns the
time rules (a command applies from when it arrives, catch-up, cmd_timeout, clock jumps, gaps);
this node gives it the node clock's time (sim time aware; 0 means no clock yet) and turns the
events it returns into log lines.
"""

from dataclasses import replace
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
from mobile_robot_kinematics.ros.world_control import WorldControl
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


class Robot:
    """An entity: a robot of a group (its row), its name, its topic scope, its subscriptions."""

    def __init__(self, name, scope, group, row, spawned, start):
        """Make robot ``name``, its topics and frames scoped by ``scope``."""
        self.name, self.scope, self.group, self.row = name, scope, group, row
        self.spawned, self.start, self.subscriptions = spawned, start, []


class Group:
    """Robots of one configuration: one plant of N rows, their publishers and log names."""

    def __init__(self, node, config, overrides, scopes, poses, labels):
        """Make the plant of robots starting at ``poses`` and their publishers."""
        self.config, self.overrides = config, overrides
        self.plant = plant.Plant(config.plant_config(), poses)
        drive = self.plant.drive
        self.joint_names = ([config.wheel_joint_prefix + n for n in drive.wheel_names]
                            if drive is not None else [])
        self.robots, self.labels = [], list(labels)
        self.outputs = Outputs(node, scopes, self.plant, self.joint_names, config)
        self.outputs.configure(config)
        self.log = EventLog(node, MESSAGES, self.labels)

    def configure(self, base):
        """Take the simulator's new parameters, with this group's own values over them."""
        self.config = replace(base, **self.overrides)
        self.plant.configure(self.config.plant_config())
        self.plant.set_initial_poses([robot.start for robot in self.robots])
        self.outputs.configure(self.config)


class SimulatorNode(WorldControl, Node):
    """A kinematic robot: integrates eta_dot = J(psi) zeta for the commanded zeta."""

    def __init__(self, **kwargs):
        """Declare parameters, create the interfaces; ParameterError on a bad parameter."""
        super().__init__('simulator', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        cfg = self.config = SimulatorConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.refused_commands = self.refused_poses = self.timeouts = self.ticks = 0
        self.executor_name = 'events'  # main()'s default: see the README's Performance
        names = self.names = cfg.robot_names()
        self.groups, self.entities, self._command_subs = [], {}, []
        self._stamped = cfg.cmd_vel_stamped
        poses = cfg.start_poses(cfg.initial_pose)
        base = self._base = Group(self, cfg, {}, names, poses, names)
        self.groups.append(base)
        self.plant, self._outputs = base.plant, base.outputs
        self._launched = [(name or cfg.entity_name, name, poses[i].tolist())
                          for i, name in enumerate(names)]  # what a reset of ALL brings back
        for i, (entity, name, start) in enumerate(self._launched):
            self._attach(base, entity, name, i, False, start)
        self._first = base.robots[0]
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.get_logger().info(  # also the first log line, which costs a few milliseconds
            (f'{len(names)} robots {names[0]} .. {names[-1]}, ' if cfg.fleet else '')
            + f'drive {cfg.drive}, dt {cfg.dt:g} s, {cfg.integration_method}, time: '
            + ('publishes /clock' + (' in lock-step' if cfg.lockstep else
                                     f' at speed_factor {cfg.speed_factor:g}')
               if cfg.publish_clock else 'the node clock'))
        self._driver = self._external_ns = self._expected = None
        self._init_world_control()
        if cfg.publish_clock:  # the simulator owns time: it steps it and publishes /clock
            self._driver = ClockDriver(self, cfg, self._on_clock_tick, self._report,
                                       self._may_tick)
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

    def _attach(self, group, name, scope, row, spawned, start):
        """Make robot ``name`` of group's row ``row`` an entity and subscribe its commands."""
        robot = Robot(name, scope, group, row, spawned, start)
        group.robots.insert(row, robot)
        self.entities[name] = robot
        subs = robot.subscriptions
        subs.append(self.create_subscription(  # raw: see conversions' CDR
            command_type(self._stamped), scoped(scope, 'cmd_vel'),
            lambda data: self._on_cmd_vel(data, robot), QOS, raw=True))
        if group.plant.drive is not None:
            subs.append(self.create_subscription(
                Float64MultiArray, scoped(scope, 'wheel_cmd'),
                lambda msg: self._on_wheel_cmd(msg, robot), QOS))
        self._command_subs += subs
        subs.append(self.create_subscription(
            PoseWithCovarianceStamped, scoped(scope, 'initialpose'),
            lambda msg: self._on_initial_pose(msg, robot), QOS))
        return robot

    def _on_parameters_changed(self, names):
        old, cfg = self.config, SimulatorConfig(**self._param_table.values())
        self.config = cfg
        starts = cfg.start_poses(cfg.initial_pose).tolist()
        for robot in self.entities.values():
            if not robot.spawned:
                robot.start = starts[self.names.index(robot.scope)]
        for group in self.groups:
            group.configure(cfg)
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
        if self._frozen_ns is not None:  # paused: the time base stands
            return self._frozen_ns
        return (self.get_clock().now().nanoseconds - self._offset_ns) or None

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

    def _report(self, events, group=None):
        """Count the plant's events and log them (warnings throttled; some only once)."""
        for event in events:
            if event.kind in REFUSED:
                self.refused_commands += 1
            elif event.kind == PlantEvent.REFUSED_POSE:
                self.refused_poses += 1
            elif event.kind == PlantEvent.TIMEOUT:
                self.timeouts += 1
        (group or self._base).log.log(events)

    def _on_clock_jump(self, jump):
        now = self._now()
        if now is not None:
            for group in self.groups:
                self._report(group.plant.advance(now), group)
        self._next_tick = None
        self._timer.reset()

    def _publish(self, robot=None):
        """Publish every robot's tick, or only ``robot``'s."""
        for group in self.groups if robot is None else (robot.group,):
            group.outputs.publish(group.plant.time_ns or 0,
                                  None if robot is None else [robot.row])

    # Callbacks --------------------------------------------------------------------------------

    def _on_timer(self):
        now = self._now()
        if now is None or self._frozen_ns is not None:
            return
        if self._next_tick is None:  # the time this call was due: the grid's origin
            until = self._timer.time_until_next_call()
            self._next_tick = now if until is None else min(now, now + until - self._dt_ns)
        self._catch_up(now)

    def _on_clock_tick(self, t_ns, stepped):
        for group in self.groups:
            events = group.plant.advance(t_ns)
            if events:
                self._report(events, group)
        self._expected = None
        self.ticks += stepped
        self._publish()
        if stepped and self._stepping is not None:
            self._stepped()

    def _who(self, robot):
        """Return 'name: ' of a fleet's or a spawned robot, '' for the single robot (logs)."""
        return f'{robot.name}: ' if robot.scope else ''

    def _on_cmd_vel(self, data, robot=None):
        """Take a robot's serialized Twist (or TwistStamped); the first robot's by default."""
        robot = robot or self._first
        zeta, stamp = conversions.twist_from_cdr(data, self._stamped)
        group = robot.group
        if self._stamped and stamp is None:
            self.refused_commands += 1
            self.get_logger().warning(
                f'{self._who(robot)}refused cmd_vel with a negative stamp: stopping',
                throttle_duration_sec=1.0)
            self._report(group.plant.command(robot.row, plant.ZETA_ZERO, self._time()), group)
            return
        events = group.plant.command(robot.row, zeta, self._time(), stamp or None)
        if events:
            self._report(events, group)
        self._answered(stamp or None)

    def _on_wheel_cmd(self, msg, robot=None):
        robot = robot or self._first
        group = robot.group
        events = group.plant.command_wheels(robot.row, msg.data, self._time())
        if events and events[-1].kind == PlantEvent.REFUSED_WHEELS:
            self.get_logger().warning(
                f'{self._who(robot)}refused wheel_cmd {list(msg.data)[:8]}: need '
                f'{len(group.joint_names)} finite wheel speeds '
                f'({", ".join(group.joint_names)}): stopping',
                throttle_duration_sec=1.0)
        self._report(events, group)
        self._answered(None)

    def _on_initial_pose(self, msg, robot=None):
        robot = robot or self._first
        group = robot.group
        frame, odom = msg.header.frame_id, group.outputs.frames[robot.row][0]
        if frame != odom:
            self.refused_poses += 1
            self.get_logger().warning(
                f"{self._who(robot)}refused initialpose in frame '{frame}': poses must be in "
                f"'{odom}'", throttle_duration_sec=1.0)
            return
        events = group.plant.set_pose(robot.row, conversions.pose_to_eta(msg.pose.pose),
                                      self._time())
        self._report(events, group)
        if not events or events[-1].kind != PlantEvent.REFUSED_POSE:
            x, y, psi = group.plant.pose(robot.row)
            self.get_logger().info(f'{self._who(robot)}pose set to x={x:.3g} y={y:.3g} '
                                   f'psi={psi:.3f}', throttle_duration_sec=1.0)
            self._publish(robot)

    def _on_reset(self, request, response):
        self.reset_state(self._time())
        self._publish()
        response.success = True
        response.message = (f'{len(self.entities)} robots reset to their initial poses, '
                            'commands cleared' if len(self.entities) > 1 else
                            f'pose reset to {list(self.eta)}, command cleared')
        return response


def main(args=None):
    """Run the simulator node until Ctrl-C or SIGTERM."""
    sys.exit(run(SimulatorNode, 'simulator', args))


if __name__ == '__main__':
    main()
