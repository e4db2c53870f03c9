"""
The simulated world without ROS: entities in groups of one configuration, and the simulation state.

In the terms of the ROS 2 simulation standard (simulation_interfaces): every robot is an
``Entity`` (one record: name, topic scope, group, row, start pose, spawned or launched); the
robots of one configuration form a ``Group`` (one ``Plant`` of N rows, one numpy update a tick);
the ``World`` owns both and the simulation state machine (playing, paused, stopped, stepping;
steps owed; reset scopes TIME / STATE / SPAWNED / ALL). Requests are calls that return a
``Reply``: a ``Code`` of the standard with its message, and what the caller must do about time,
I/O and publishing. Every check that refuses a request lives here, once.

As the plant: times are integer nanoseconds given by the caller; nothing here reads a clock,
sleeps or logs. The simulator node adapts it to ROS (``ros.simulator_node``), and so can a test.
"""

from dataclasses import replace
import math

from mobile_robot_kinematics.core import contacts, resources
from mobile_robot_kinematics.core.entities import (
    claim_name, Entity, Group, pose_in_world, scoped, yaw_of)
from mobile_robot_kinematics.core.events import PlantEvent
from mobile_robot_kinematics.core.kinematics import body_to_world_cs
from mobile_robot_kinematics.core.resources import SpawnError
from mobile_robot_kinematics.core.sensors import due_scans
from mobile_robot_kinematics.core.specs import shown
from mobile_robot_kinematics.core.standard import (
    Code, Reply, Scope, SimState, Stepping, Tick, Time)

CONTACTS = (PlantEvent.CONTACT, PlantEvent.CONTACT_ENDED)
__all__ = ['Code', 'Entity', 'Group', 'Reply', 'Scope', 'scoped', 'SimState', 'Stepping', 'Tick',
           'Time', 'World', 'yaw_of']


class World:
    """Entities, groups and the simulation state of one simulator; see the module docstring."""

    def __init__(self, config, read_yaml=None, start_ns=None):
        """
        Make the launched robots of ``config`` (a SimulatorConfig), PLAYING.

        ``read_yaml`` reads YAML spawn resources; ``start_ns`` is where a reset of TIME puts
        the time (None: the time is not the world's to reset, e.g. the node clock).
        """
        self.config, self.read_yaml = config, read_yaml
        self.state = SimState.PLAYING  # so that ``ros2 run`` moves at once (the standard: STOPPED)
        self.time_source(start_ns)
        self.quit_requested = False
        self.stepping = None
        self.time_ns = None            # the time of the latest tick
        self.grid = None               # the map (core.maps.GridMap), None: the endless plane
        poses = config.start_poses(config.initial_pose).tolist()
        self.launched = [(name or config.entity_name, name, pose)  # what a reset of ALL brings
                         for name, pose in zip(config.entity_names(), poses)]
        robots = [Entity(name, scope, pose, False) for name, scope, pose in self.launched]
        self.groups = [Group(config, {}, robots)]
        self.entities = {robot.name: robot for robot in robots}

    def time_source(self, start_ns, pausable=True):
        """
        Take what the time source can do: reset to ``start_ns`` (None: it cannot), and pause.

        A source that cannot pause (a caller that gives every tick's time, as the test kit
        does) refuses pause, play and steps; it is told at construction and whenever it changes.
        """
        self.start_ns, self.pausable = start_ns, pausable

    base = property(lambda self: self.groups[0], doc="The launch's group (the simulator's own "
                    'values); it stays when emptied.')

    @property
    def may_tick(self):
        """Return True when time may run: playing, or stepping while paused."""
        return self.state == SimState.PLAYING or (self.stepping is not None
                                                  and self.stepping.left > 0)

    def configure(self, config):
        """Take new parameters: every group's values and the launched robots' start poses."""
        self.config = config
        starts = dict(zip(config.entity_names(), config.start_poses(config.initial_pose).tolist()))
        for robot in self.entities.values():
            if not robot.spawned:
                robot.start = starts[robot.scope]
        for group in self.groups:
            group.configure(config)

    def latest_ns(self):
        """Return the latest time any robot was given, or None before the first."""
        times = [group.plant.time_ns for group in self.groups if group.plant.time_ns is not None]
        return max(times) if times else None

    # Ticks ------------------------------------------------------------------------------------

    def advance(self, t_ns):
        """Bring every group to t_ns; return [(group, events)] of the groups with events."""
        reports = []
        for group in self.groups:
            events = group.plant.advance(t_ns)
            if events:
                reports.append((group, events))
            if self.grid is not None:  # where the next step starts, for the contact checks
                group.settle()
        return reports

    def tick(self, t_ns):
        """Run the tick at t_ns: every group brought to it; return its ``Tick`` (what happened)."""
        colliding = self.grid is not None and [g for g in self.groups if g.config.collisions]
        if colliding:
            before = [group.settled_poses() for group in colliding]
        reports = self.advance(t_ns)
        if colliding:
            reports += contacts.settle(self.grid, self.groups, colliding, before)
        self.time_ns = t_ns
        return self.outputs(t_ns, reports)

    def outputs(self, t_ns, reports=()):
        """Return the ``Tick`` of the world as it stands at t_ns, with the plants' ``reports``."""
        found = [(group.entities[e.robot], e) for group, events in reports for e in events
                 if e.kind in CONTACTS] if reports else ()
        began = [(robot, e.value) for robot, e in found if e.kind == PlantEvent.CONTACT]
        ended = [robot for robot, e in found if e.kind == PlantEvent.CONTACT_ENDED]
        odometry = [(group, group.plant.odom_eta, group.plant.odom_zeta)
                    for group in self.groups if group.entities]
        return Tick(t_ns, list(reports), odometry, began, ended,
                    self.scans(t_ns) if t_ns is not None else [])

    def scans(self, t_ns):
        """Return [(group, (R, B) float32 ranges)] of the groups whose robots scan at t_ns."""
        return due_scans(self.grid, self.groups, t_ns) if self.grid is not None else []

    def count_step(self):
        """Count a tick that stepped time (after its outputs): it may end the stepping."""
        stepping = self.stepping
        if stepping is not None:
            stepping.left -= 1
            stepping.completed += 1
            stepping.on_progress(stepping.completed, stepping.left)
            if stepping.left <= 0:
                self._end_stepping(canceled=False)

    # Entities ---------------------------------------------------------------------------------

    def _group_for(self, overrides):
        """Return (the group whose configuration these per-robot values give or None, config)."""
        config = replace(self.config, **overrides)
        key = [getattr(config, name) for name in resources.PER_ROBOT]
        for group in self.groups:
            if [getattr(group.config, name) for name in resources.PER_ROBOT] == key:
                return group, config
        return None, config

    def spawn(self, name, position, orientation, *, frame='', allow_renaming=False, uri='',
              resource_string='', namespace='', t_ns=None):
        """
        Spawn a robot at ``position`` (x, y, z), ``orientation`` (x, y, z, w) in ``frame``.

        Its resource: a built-in ``uri`` or a YAML / URDF ``resource_string``; at time t_ns
        (None: no clock yet). Reply.entity is the new robot.
        """
        try:
            resource_name, overrides = resources.parse_resource(uri, resource_string,
                                                                self.read_yaml)
            name, scope = claim_name(self.entities, name or resource_name, allow_renaming,
                                     namespace)
        except SpawnError as error:
            return Reply(Code(error.code), str(error))
        eta, why = pose_in_world(self.entities, position, orientation, frame)
        if why:
            return Reply(Code.INVALID_POSE, 'initial_pose: ' + why)
        group, config = self._group_for(overrides)
        robot = Entity(name, scope, eta, True)
        if group is None:
            try:
                config.plant_config()
            except ValueError as error:
                return Reply(Code.RESOURCE_PARSE_ERROR, str(error))
        why = contacts.in_wall(self.grid, config, eta)
        if why:
            return Reply(Code.INVALID_POSE, 'initial_pose: ' + why)
        if group is None:
            group = Group(config, overrides, [robot])
            self.groups.append(group)
            if t_ns is not None:
                group.plant.advance(t_ns)  # its time starts now
        else:
            group.add(robot)
        self.entities[name] = robot
        return Reply(Code.OK, entity=robot, added=[robot], publish=[robot])

    def delete(self, name):
        """Delete a robot: it leaves its group (the rows after it move up) and the world."""
        robot = self.entities.pop(name, None)
        if robot is None:
            return Reply(Code.NOT_FOUND, f'no entity {name[:100]!r}')
        group = robot.group
        group.remove(robot)
        reply = Reply(Code.OK, entity=robot, removed=[robot])
        if not group.entities and group is not self.base:
            self.groups.remove(group)
            reply.dropped.append(group)
        return reply

    def entity_state(self, name):
        """Reply.state = (stamp ns, eta, world twist (vx, vy, r)): the ground truth."""
        robot = self.entities.get(name)
        if robot is None:
            return Reply(Code.NOT_FOUND, f'no entity {name[:100]!r}')
        plant, row = robot.group.plant, robot.row
        x, y, psi = plant.pose(row)
        twist = body_to_world_cs(math.cos(psi), math.sin(psi), *plant.twist(row))
        return Reply(Code.OK, entity=robot, state=(plant.time_ns or 0, (x, y, psi), twist))

    def set_entity_state(self, name, position, orientation, *, frame='', twist=(0.0, 0.0, 0.0),
                         t_ns=None):
        """Teleport a robot and hold ``twist`` (vx, vy, r in the world frame) as its command."""
        robot = self.entities.get(name)
        if robot is None:
            return Reply(Code.NOT_FOUND, f'no entity {name[:100]!r}')
        eta, why = pose_in_world(self.entities, position, orientation, frame)
        why = why or contacts.in_wall(self.grid, robot.group.config, eta)
        if why:
            return Reply(Code.INVALID_POSE, why)
        if not all(math.isfinite(c) for c in twist):
            return Reply(Code.OPERATION_FAILED, f'twist {list(twist)} is not finite')
        group, row = robot.group, robot.row
        events = group.plant.set_pose(row, eta, t_ns)
        # zeta = J^T(psi) twist: J(-psi) applied to the world velocity
        zeta = body_to_world_cs(math.cos(eta[2]), -math.sin(eta[2]), *twist)
        events += group.plant.command(row, zeta, t_ns)
        return Reply(Code.OK, 'pose set; the twist is held as the command (until cmd_timeout); '
                     'acceleration is ignored (a kinematic model)', entity=robot,
                     events=[(group, events)] if events else [], publish=[robot])

    # Simulation state -------------------------------------------------------------------------

    def set_state(self, state, t_ns):
        """Go to simulation ``state`` (the standard's numbers) at time t_ns."""
        if state not in (SimState.STOPPED, SimState.PLAYING, SimState.PAUSED,
                         SimState.QUITTING):
            if state in (SimState.NO_WORLD, SimState.LOADING_WORLD):
                return Reply(Code.FEATURE_UNSUPPORTED, f'{SimState(state).name}: worlds are '
                             'loaded and unloaded by load_world and unload_world')
            return Reply(Code.OPERATION_FAILED, f'unknown state {state} (one of 0 STOPPED, '
                         '1 PLAYING, 2 PAUSED, 3 QUITTING)')
        state = SimState(state)
        if state == self.state:
            return Reply(Code.ALREADY_IN_TARGET_STATE, f'already {state.name}')
        if not self.pausable and state != SimState.QUITTING:
            return Reply(Code.STATE_TRANSITION_ERROR, 'the time is given tick by tick from '
                         'outside (the test kit): it cannot be paused or played here')
        if state != SimState.PAUSED:
            self._end_stepping(canceled=True)
        if state == SimState.PLAYING:
            self.state = state
            return Reply(Code.OK, time=(Time.RESUME,))
        was_playing = self.state == SimState.PLAYING
        if was_playing:  # the time stands at the latest tick (or now, before the first)
            latest = self.latest_ns()
            self.time_ns = latest if latest is not None else t_ns
        previous, self.state = self.state, state
        reply = Reply(Code.OK, f'from {previous.name}', time=(Time.PAUSE,) if was_playing else ())
        if state == SimState.STOPPED:
            reset = self.reset(Scope.ALL, self.time_ns)
            reply.added, reply.removed, reply.dropped = reset.added, reset.removed, reset.dropped
            reply.publish, reply.publish_all = reset.publish, reset.publish_all
            reply.time += reset.time
        if state == SimState.QUITTING:
            self.quit_requested = True
        return reply

    def step(self, steps, on_progress=None, on_done=None):
        """Run ``steps`` ticks while paused (Reply.time says so), telling the callbacks."""
        if self.state not in (SimState.PAUSED, SimState.STOPPED):
            return Reply(Code.OPERATION_FAILED, f'the simulation is {self.state.name}: steps are '
                         'taken only while paused')
        if steps < 1:
            return Reply(Code.OPERATION_FAILED, f'steps must be at least 1 (got {steps})')
        if self.stepping is not None:
            return Reply(Code.OPERATION_FAILED, 'already stepping (one step request at a time)')
        if not self.pausable:
            return Reply(Code.OPERATION_FAILED, 'the time is given tick by tick from outside '
                         '(the test kit): steps are taken there')
        self.state = SimState.PAUSED
        self.stepping = Stepping(steps, on_progress or (lambda done, left: None),
                                 on_done or (lambda canceled: None))
        return Reply(Code.OK, time=(Time.STEP,))

    def cancel_steps(self):
        """Stop stepping after the tick in progress."""
        self._end_stepping(canceled=True)
        return Reply(Code.OK)

    def _end_stepping(self, canceled):
        stepping, self.stepping = self.stepping, None
        if stepping is not None:
            stepping.on_done(canceled)

    # Worlds -----------------------------------------------------------------------------------

    def clear(self):
        """Remove every entity (launched ones too: they are not brought back by a reset)."""
        reply = Reply(Code.OK)
        for name in list(self.entities):
            deleted = self.delete(name)
            reply.removed += deleted.removed
            reply.dropped += deleted.dropped
        self.launched = []
        return reply

    def load_world(self, grid, clear=True):
        """
        Load ``grid``; every route a map takes (a request, the launch's world, a map topic).

        ``clear`` (the standard's load_world): the scene is cleared and the simulation left
        STOPPED. Else the robots stay where they are, and the state as it is: refused with
        INVALID_POSE, nothing changed, when one of them would stand in a wall of ``grid``.
        """
        summary = f'{grid.name}: {grid.width} x {grid.height} cells of {grid.resolution:g} m'
        if not clear:
            for robot in self.entities.values():
                why = contacts.in_wall(grid, robot.group.config, robot.pose)
                if why:
                    return Reply(Code.INVALID_POSE, f'robot {shown(robot.name)}: {why}')
            self.grid = grid
            return Reply(Code.OK, summary)
        self._end_stepping(canceled=True)
        reply = self.clear()
        self.grid = grid
        if self.state == SimState.PLAYING:
            latest = self.latest_ns()
            self.time_ns = latest if latest is not None else self.time_ns
            reply.time = (Time.PAUSE,)
        self.state = SimState.STOPPED
        reply.message = summary
        return reply

    def unload_world(self):
        """Remove every entity and the map: back to the endless plane (the state is kept)."""
        if self.grid is None:
            return Reply(Code.NO_WORLD_LOADED, 'no world is loaded (the endless plane)')
        self._end_stepping(canceled=True)
        reply = self.clear()
        self.grid = None
        return reply

    # Reset ------------------------------------------------------------------------------------

    def _relaunch(self):
        """Bring back the launched robots that were deleted (at the end of the base rows)."""
        added = []
        for name, scope, start in self.launched:
            if name not in self.entities:
                robot = Entity(name, scope, start, False)
                self.base.add(robot)
                self.entities[name] = robot
                added.append(robot)
        return added

    def reset_state(self, t_ns):
        """Every robot to its start pose at t_ns, stopped, drift and covariance cleared."""
        for group in self.groups:
            group.plant.reset(t_ns)
        return Reply(Code.OK, publish_all=True)

    def reset(self, scope, t_ns):
        """Reset the scopes of the bit field ``scope`` (0 = all) at time t_ns."""
        scope = scope or Scope.ALL
        known = Scope.TIME | Scope.STATE | Scope.SPAWNED
        if scope != Scope.ALL and scope & ~known:
            return Reply(Code.FEATURE_UNSUPPORTED, f'unknown scope bits in {int(scope)}')
        time_too = bool(scope & Scope.TIME)
        if time_too and self.start_ns is None:
            if scope == Scope.TIME:
                return Reply(Code.FEATURE_UNSUPPORTED, 'SCOPE_TIME: the time is not the '
                             "simulator's to reset (the node clock, publish_clock false; or a "
                             'caller that gives each tick)')
            time_too = False
        self._end_stepping(canceled=True)
        reply = Reply(Code.OK)
        if scope & Scope.SPAWNED:
            for robot in [r for r in self.entities.values() if r.spawned]:
                deleted = self.delete(robot.name)
                reply.removed += deleted.removed
                reply.dropped += deleted.dropped
        if scope == Scope.ALL:  # as if launched again: a deleted robot of the launch is back
            reply.added = self._relaunch()
        at = self.start_ns if time_too else t_ns
        if scope & Scope.STATE:
            self.reset_state(at)
        elif time_too:
            for group in self.groups:
                group.plant.rebase(at)
        if time_too:
            self.time_ns = at
            reply.time = (Time.RESTART,)  # the time base runs (and publishes) the start tick
        else:
            reply.publish_all = True
        if not time_too and scope & Scope.TIME:
            reply.message = 'time not reset: the node clock'
        return reply
