"""
The ``simulator`` node: cmd_vel (u, v, r) in, nav_msgs/Odometry out, integrated every dt.

One robot, or a fleet (``robot_count``) scoped by robot name. An adapter: parameters ->
``SimulatorConfig`` -> ``core.world.World`` (entities in groups, each a ``Plant`` of N rows;
the plant owns the time rules, the world the entities and the simulation state) -> messages
(``simulator_io``); the time comes from one ``time_bases.TimeBase`` (``simulator_ticks``).
"""

import struct
import sys

from mobile_robot_kinematics.core import plant
from mobile_robot_kinematics.core.events import PlantEvent
from mobile_robot_kinematics.core.parameters import SIMULATOR_SPECS as SPECS, SimulatorConfig
from mobile_robot_kinematics.core.world import World
from mobile_robot_kinematics.resources import read_yaml
from mobile_robot_kinematics.ros import cdr, conversions
from mobile_robot_kinematics.ros.callbacks import guarded, guarded_service
from mobile_robot_kinematics.ros.map_io import MapIO
from mobile_robot_kinematics.ros.node_common import publisher
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from mobile_robot_kinematics.ros.simulation_services import SimulationServices
from mobile_robot_kinematics.ros.simulator_io import GroupIO, log_prefix, start_line
from mobile_robot_kinematics.ros.simulator_ticks import TickRunner
from mobile_robot_kinematics.ros.time_bases import make_time_base, ns
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock as ClockMessage
from std_srvs.srv import Trigger

REFUSED = (PlantEvent.REFUSED_COMMAND, PlantEvent.REFUSED_OVERFLOW, PlantEvent.REFUSED_WHEELS)


class SimulatorNode(Node):
    """A kinematic robot: integrates eta_dot = J(psi) zeta for the commanded zeta."""

    def __init__(self, **kwargs):
        """Declare parameters, create the interfaces; ParameterError on a bad parameter."""
        super().__init__('simulator', **kwargs)
        self._param_table = ParameterTable(self, SPECS, on_change=self._on_parameters_changed)
        cfg = self.config = SimulatorConfig(**self._param_table.values())
        if cfg.check():
            raise ParameterError(cfg.check())
        self.refused_commands = self.refused_poses = self.timeouts = 0
        self.executor_name = 'events'  # main()'s default: bench/RESULTS.md, sections 3 and 7
        self.names, self._stamped = cfg.entity_names(), cfg.cmd_vel_stamped
        clock_pub = publisher(self, ClockMessage, '/clock', QoSProfile(depth=10)) \
            if cfg.publish_clock else None
        time_base = make_time_base(cfg, self.get_clock(), clock_pub)
        self.world = World(cfg, read_yaml, ns(cfg.clock_start) if time_base.resettable
                           else None)
        self.map_io = MapIO(self, self.world)  # ParameterError on a bad world
        self._tap = None
        self._handlers = (guarded(self, self._on_cmd_vel, 'cmd_vel'),
                          guarded(self, self._on_wheel_cmd, 'wheel_cmd'),
                          guarded(self, self._on_initial_pose, 'initialpose'))
        self._group_io = {}  # group: its GroupIO (which holds its robots' RobotIO)
        for group in self.world.groups:
            self._make_group_io(group)
        guarded_service(self, Trigger, '~/reset', self._on_reset)
        self.get_logger().info(start_line(cfg, self.names, self.world.grid))
        self.world_services = cfg.simulation_services and SimulationServices.create(self)
        self.tick_runner = TickRunner(self, self.world, time_base, self._publish_tick,
                                      self._report, self.command_subscriptions)

    # State ------------------------------------------------------------------------------------

    groups = property(lambda self: self.world.groups, doc='The groups of one configuration.')
    entities = property(lambda self: self.world.entities, doc='Every robot, by entity name.')
    plant = property(lambda self: self.world.base.plant, doc="The launch's plant (N rows).")
    sim_state = property(lambda self: self.world.state, doc='The simulation state (standard).')
    quit_requested = property(lambda self: self.world.quit_requested, doc='QUITTING asked.')
    eta = property(lambda self: self.plant.pose(0), doc='The pose (x, y, psi) in odom.')
    zeta = property(lambda self: self.plant.twist(0), doc='The body velocity (u, v, r) applied.')
    omega = property(lambda self: tuple(self.plant.omega[0].tolist()),
                     doc="The wheel speeds (rad/s) applied; empty for drive 'body'.")
    wheel_angles = property(lambda self: tuple(self.plant.wheel_angles[0].tolist()),
                            doc="The integrated wheel angles (rad); empty for drive 'body'.")
    time_base = property(lambda self: self.tick_runner.time_base,
                         doc='The TimeBase the ticks come from.')
    ticks = property(lambda self: self.tick_runner.count, doc='Ticks that stepped time.')

    def launched(self):
        """Return the entities of the launch's group, in their rows (a fleet's robot_i at i)."""
        return list(self.world.base.entities)

    def latest_scan(self, name):
        """Return (stamp ns, float32 ranges) of robot ``name``'s latest scan, or None."""
        return self.map_io.last_scans.get(name)

    def now(self):
        """Return the time in ns (or None before a clock), after running every tick due."""
        return self.tick_runner.now()

    # For callers that drive the simulator (the pytest kit) ------------------------------------

    def set_clock(self, t_ns):
        """Take the time from the caller from now on (the kit): its timers go, commands at t_ns."""
        self.tick_runner.give_time(t_ns)

    def tick(self, t_ns):
        """Advance to t_ns and publish the tick's odometry: the timer's work, done by a caller."""
        self.set_clock(t_ns)
        self.tick_runner.run([(t_ns, True)])

    def set_tap(self, tap):
        """
        Tell ``tap`` of every message published and taken, and of endpoints made or dropped.

        tap.on_publish(publisher, message or CDR bytes) after each publish, tap.on_receive() at
        each message taken, tap.on_change() when robots come or go (the pytest kit's delivery
        counts). None removes it.
        """
        self._tap = self.map_io.tap = tap
        for group_io in self._group_io.values():
            group_io.tap = tap

    # Requests: the World's, carried out with their I/O, time and publishing (see core.world) --

    def spawn_entity(self, name, position, orientation, **options):
        """Spawn a robot (``World.spawn``'s keyword options) now; its Reply."""
        return self._call(self.world.spawn, name, position, orientation, t_ns=self.now(),
                          **options)

    def delete_entity(self, name):
        """Delete a robot; its Reply."""
        return self._call(self.world.delete, name)

    def set_entity_state(self, name, position, orientation, **options):
        """Teleport a robot (``World.set_entity_state``'s keyword options) now; its Reply."""
        return self._call(self.world.set_entity_state, name, position, orientation,
                          t_ns=self.now(), **options)

    def set_simulation_state(self, state):
        """Go to the standard's simulation ``state`` now; its Reply."""
        return self._call(self.world.set_state, state, self.now())

    def step_simulation(self, steps, on_progress=None, on_done=None):
        """Run ``steps`` ticks while paused, telling the callbacks; its Reply."""
        return self._call(self.world.step, steps, on_progress, on_done)

    def cancel_steps(self):
        """Stop stepping after the tick in progress; its Reply."""
        return self._call(self.world.cancel_steps)

    def reset_simulation(self, scope):
        """Reset the standard's ``scope`` bits (0: all) now; its Reply."""
        return self._call(self.world.reset, scope, self.now())

    def reset_state(self):
        """Every robot to its start pose now, stopped; its Reply."""
        return self._call(self.world.reset_state, self.now())

    def load_world(self, grid):
        """Clear the scene and load ``grid`` (a core.maps.GridMap); its Reply."""
        reply = self._call(self.world.load_world, grid)
        if reply.ok:
            self.map_io.publish_map()
        return reply

    def unload_world(self):
        """Back to the endless plane; its Reply."""
        return self._call(self.world.unload_world)

    def _make_group_io(self, group):
        """Make the I/O of a group and of every robot in it."""
        self._group_io[group] = GroupIO(self, group, self._handlers, self._tap)

    def group_io(self, group):
        """Return the GroupIO of ``group`` (its robots' endpoints and message building)."""
        return self._group_io[group]

    def command_subscriptions(self):
        """Return every robot's command subscriptions (cmd_vel, wheel_cmd)."""
        return [sub for group_io in self._group_io.values()
                for sub in group_io.command_subscriptions()]

    def _call(self, request, *args, **kwargs):
        """Carry out one World request (its time, if any, already read); its Reply."""
        stepping = self.world.stepping
        return self._carry_out(request(*args, **kwargs), stepping)

    def _carry_out(self, reply, stepping):
        """Make and drop the I/O a World reply asks for, run its time actions, publish."""
        world = self.world
        for entity in reply.removed:
            # it left its group already: the GroupIO that holds it
            next(g for g in self._group_io.values() if entity in g.robots).detach(entity)
            self.map_io.forget(entity)
        for group in reply.dropped:
            self._group_io.pop(group).destroy()
        for entity in reply.added:
            group_io = self._group_io.get(entity.group)
            if group_io is None:
                self._make_group_io(entity.group)
            elif entity not in group_io.robots:
                group_io.attach(entity)
        if reply.added or reply.removed:
            self.tick_runner.changed()
            if self._tap is not None:
                self._tap.on_change()
        for group, events in reply.events:
            self._report(events, group)
        for action in reply.time:
            self.tick_runner.apply_time_action(action)
        if stepping is not None and world.stepping is None:  # ended (or cancelled) by this
            self.tick_runner.stepping_ended()
        if reply.publish_all:
            self._publish_tick(world.outputs(world.time_ns))
        elif reply.publish:
            self._publish(reply.publish)
        return reply

    # Outputs ----------------------------------------------------------------------------------

    def _report(self, events, group=None):
        """Count the plant's events and log them (warnings throttled; some only once)."""
        for event in events:
            if event.kind in REFUSED:
                self.refused_commands += 1
            elif event.kind == PlantEvent.REFUSED_POSE:
                self.refused_poses += 1
            elif event.kind == PlantEvent.TIMEOUT:
                self.timeouts += 1
        group = group or self.world.base
        self._group_io[group].log.log(events)

    def _publish_tick(self, tick):
        """Publish a core ``Tick``: every robot's odometry (TF, joints), contacts, then scans."""
        for group, eta, zeta in tick.odometry:
            self._group_io[group].publish(odometry=(eta, zeta))
        if tick.contacts_began or tick.contacts_ended:
            self.map_io.publish_contacts(tick.contacts_began, tick.contacts_ended)
        if tick.scans:
            self.map_io.publish_scans(tick.t_ns, tick.scans)

    def _publish(self, entities):
        """Publish the state of ``entities`` (a request moved them) at the plant's time."""
        for entity in entities:
            self._group_io[entity.group].publish([entity])

    # Callbacks --------------------------------------------------------------------------------

    def _on_parameters_changed(self, names):
        cfg = self.config = SimulatorConfig(**self._param_table.values())
        self.world.configure(cfg)
        for group in self.world.groups:
            self._group_io[group].configure(group.config)
        self.tick_runner.configure(cfg)

    def _taken(self, robot):
        """Tell the tap of a message taken; return its robot (the first robot by default)."""
        if self._tap is not None:
            self._tap.on_receive()
        return robot or self.world.base.entities[0]

    def _on_cmd_vel(self, data, robot=None):
        """Take a robot's serialized Twist (or TwistStamped); the first robot's by default."""
        robot = self._taken(robot)
        try:
            zeta, stamp = cdr.twist_from_cdr(data, self._stamped)
        except (IndexError, struct.error, TypeError, ValueError, RuntimeError):
            self.refused_commands += 1
            self.get_logger().warning(f'{log_prefix(robot)}refused cmd_vel: {len(data)} bytes '
                                      'that are not a serialized Twist',
                                      throttle_duration_sec=1.0)
            return
        group = robot.group
        if self._stamped and stamp is None:
            self.refused_commands += 1
            self.get_logger().warning(
                f'{log_prefix(robot)}refused cmd_vel with a negative stamp: stopping',
                throttle_duration_sec=1.0)
            self._report(group.plant.command(robot.row, plant.ZETA_ZERO, self.now()), group)
            return
        events = group.plant.command(robot.row, zeta, self.now(), stamp or None)
        if events:
            self._report(events, group)
        self.tick_runner.answered(stamp or None)

    def _on_wheel_cmd(self, msg, robot=None):
        robot = self._taken(robot)
        group = robot.group
        events = group.plant.command_wheels(robot.row, msg.data, self.now())
        if events and events[-1].kind == PlantEvent.REFUSED_WHEELS:
            names = group.joint_names
            self.get_logger().warning(
                f'{log_prefix(robot)}refused wheel_cmd {list(msg.data)[:8]}: need '
                f'{len(names)} finite wheel speeds ({", ".join(names)}): stopping',
                throttle_duration_sec=1.0)
        self._report(events, group)
        self.tick_runner.answered(None)

    def _on_initial_pose(self, msg, robot=None):
        robot = self._taken(robot)
        group = robot.group
        frame, odom = msg.header.frame_id, robot.frames[0]
        if frame != odom and (frame != self.config.map_frame_id or self.world.grid is None):
            self.refused_poses += 1
            self.get_logger().warning(f'{log_prefix(robot)}refused initialpose in frame '
                                      f"'{frame}': poses must be in '{odom}' (or the map's)",
                                      throttle_duration_sec=1.0)
            return
        events = group.plant.set_pose(robot.row, conversions.pose_to_eta(msg.pose.pose),
                                      self.now())
        self._report(events, group)
        if not events or events[-1].kind != PlantEvent.REFUSED_POSE:
            x, y, psi = group.plant.pose(robot.row)
            self.get_logger().info(f'{log_prefix(robot)}pose set to x={x:.3g} y={y:.3g} '
                                   f'psi={psi:.3f}', throttle_duration_sec=1.0)
            self._publish([robot])

    def _on_reset(self, request, response):
        self.reset_state()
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
