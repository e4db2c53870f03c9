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

from dataclasses import dataclass, field, replace
import enum
import math

from mobile_robot_kinematics.core import contacts, resources
from mobile_robot_kinematics.core.kinematics import body_to_world_cs, xyzw_yaw
from mobile_robot_kinematics.core.plant import Plant
from mobile_robot_kinematics.core.resources import SpawnError

WORLD_FRAMES = ('', 'world')
QUATERNION_TOLERANCE = 1e-3  # |q| may differ from 1 by this much (hand-written quaternions)


class SimState(enum.IntEnum):
    """The standard's SimulationState values."""

    STOPPED = 0
    PLAYING = 1
    PAUSED = 2
    QUITTING = 3
    NO_WORLD = 4
    LOADING_WORLD = 5


class Scope(enum.IntFlag):
    """The standard's ResetSimulation scopes (DEFAULT, 0, means ALL)."""

    DEFAULT = 0
    TIME = 1
    STATE = 2
    SPAWNED = 4
    ALL = 255


class Code(enum.Enum):
    """A result by the name the standard gives it; each service maps the name to its number."""

    OK = 'OK'
    NOT_FOUND = 'NOT_FOUND'
    OPERATION_FAILED = 'OPERATION_FAILED'
    FEATURE_UNSUPPORTED = 'FEATURE_UNSUPPORTED'
    NAME_NOT_UNIQUE = 'NAME_NOT_UNIQUE'
    NAME_INVALID = 'NAME_INVALID'
    UNSUPPORTED_FORMAT = 'UNSUPPORTED_FORMAT'
    MISSING_ASSETS = 'MISSING_ASSETS'
    UNSUPPORTED_ASSETS = 'UNSUPPORTED_ASSETS'
    UNSUPPORTED_ELEMENTS = 'UNSUPPORTED_ELEMENTS'
    NO_WORLD_LOADED = 'NO_WORLD_LOADED'
    NO_RESOURCE = 'NO_RESOURCE'
    NAMESPACE_INVALID = 'NAMESPACE_INVALID'
    RESOURCE_PARSE_ERROR = 'RESOURCE_PARSE_ERROR'
    INVALID_POSE = 'INVALID_POSE'
    ALREADY_IN_TARGET_STATE = 'ALREADY_IN_TARGET_STATE'
    STATE_TRANSITION_ERROR = 'STATE_TRANSITION_ERROR'


class Time(enum.Enum):
    """What a reply asks of the time base, in order."""

    PAUSE = 'pause'      # stand at World.time_ns
    RESUME = 'resume'    # run again from where it stood
    STEP = 'step'        # run the owed steps (World.stepping)
    RESTART = 'restart'  # back to the world's start time; its start tick is run


@dataclass
class Reply:
    """The answer to a request: its code and message, and what changed."""

    code: Code
    message: str = ''
    entity: object = None                         # the entity spawned, found or changed
    state: tuple = None                           # entity_state: (stamp ns, eta, world twist)
    events: list = field(default_factory=list)   # [(group, plant events)]
    added: list = field(default_factory=list)    # entities that need their I/O made
    removed: list = field(default_factory=list)  # entities whose I/O goes
    dropped: list = field(default_factory=list)  # groups emptied and gone
    time: tuple = ()                              # Time actions, in order
    publish: list = field(default_factory=list)  # entities whose state to publish now
    publish_all: bool = False                     # every robot's tick to publish now

    @property
    def ok(self):
        """Return True when the request was carried out."""
        return self.code is Code.OK


def scoped(name, item):
    """Return a topic or frame of the robot called name ('' = the single robot: unchanged)."""
    return f'{name}/{item}' if name else item


class Entity:
    """One robot: its name, topic scope, group and row, start pose; ``io`` is the adapter's."""

    __slots__ = ('name', 'scope', 'group', 'row', 'start', 'spawned', 'io', 'touching')

    def __init__(self, name, scope, start, spawned):
        """Make robot ``name`` starting at ``start``; its topics and frames scoped by scope."""
        self.name, self.scope, self.start, self.spawned = name, scope, list(start), spawned
        self.group, self.row, self.io = None, None, None
        self.touching = None  # what it stands in contact with: 'map', a robot's name, or None

    @property
    def label(self):
        """Return the name its log lines carry: '' for the single robot of a launch."""
        return self.name if self.spawned else self.scope

    @property
    def frames(self):
        """Return (odom frame, base frame) of this robot."""
        config = self.group.config
        return scoped(self.scope, config.odom_frame_id), scoped(self.scope, config.base_frame_id)

    @property
    def pose(self):
        """Return eta = (x, y, psi), the true pose now."""
        return self.group.plant.pose(self.row)

    @property
    def twist(self):
        """Return zeta = (u, v, r) being applied now."""
        return self.group.plant.twist(self.row)


class Group:
    """Robots of one configuration: one plant of N rows, row i the entity entities[i]."""

    def __init__(self, config, overrides, entities):
        """Make the plant of ``entities`` (at their start poses) with ``config``."""
        self.config, self.overrides, self.io = config, overrides, None
        self.version = 0  # counts the changes of rows: what is derived from them can tell
        self._settled = None  # (poses after the last tick's contacts, version)
        self.plant = Plant(config.plant_config(), [e.start for e in entities])
        self.entities = []
        for entity in entities:
            self._join(entity)

    def _join(self, entity):
        entity.group, entity.row = self, len(self.entities)
        self.entities.append(entity)
        self.version += 1

    @property
    def joint_names(self):
        """Return the wheel joints' names (joint_states), [] for drive 'body'."""
        drive = self.plant.drive
        return ([self.config.wheel_joint_prefix + n for n in drive.wheel_names]
                if drive is not None else [])

    @property
    def labels(self):
        """Return each row's log name."""
        return [entity.label for entity in self.entities]

    def add(self, entity):
        """Add ``entity`` as the last row, at its start pose."""
        self.plant.add(entity.start)
        self._join(entity)

    def remove(self, entity):
        """Remove ``entity``'s row: the rows after it move up."""
        row = entity.row
        self.plant.remove(row)
        self.entities.pop(row)
        for later in self.entities[row:]:
            later.row -= 1
        entity.group = entity.row = None
        self.version += 1

    def settled_poses(self):
        """
        Return where each robot stood after the last tick's contacts (the start of its step).

        A robot moved by a command between ticks moved from there, so the contact check sweeps
        that too; a robot placed since (spawned, teleported, reset) starts where it was placed.
        """
        plant = self.plant
        if self._settled is None or self._settled[1] != self.version:
            return plant.eta.copy()
        poses = self._settled[0].copy()
        poses[plant.placed] = plant.eta[plant.placed]
        return poses

    def settle(self):
        """Keep the poses after this tick's contacts: the next step starts there."""
        self._settled = (self.plant.eta.copy(), self.version)
        self.plant.placed[:] = False

    def configure(self, base):
        """Take the world's new configuration, with this group's own values over it."""
        self.config = replace(base, **self.overrides)
        self.plant.configure(self.config.plant_config())
        self.plant.set_initial_poses([entity.start for entity in self.entities])


class Stepping:
    """A request to run ``steps`` ticks while paused: progress and end told to its caller."""

    def __init__(self, steps, on_progress, on_done):
        """Run ``steps`` ticks; on_progress(completed, remaining) after each; on_done(canceled)."""
        self.left, self.completed = steps, 0
        self.on_progress, self.on_done = on_progress, on_done


def yaw_of(q):
    """Return the yaw of quaternion q (x, y, z, w), or None when q is not finite and unit."""
    norm = math.sqrt(sum(c * c for c in q))
    if not math.isfinite(norm) or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return None
    return xyzw_yaw(*q)


class World:
    """Entities, groups and the simulation state of one simulator; see the module docstring."""

    def __init__(self, config, read_yaml=None, start_ns=None):
        """
        Make the launched robots of ``config`` (a SimulatorConfig), PLAYING.

        ``read_yaml`` reads YAML spawn resources; ``start_ns`` is where a reset of TIME puts
        the time (None: the time is not the world's to reset, e.g. the node clock).
        """
        self.config, self.read_yaml, self.start_ns = config, read_yaml, start_ns
        self.state = SimState.PLAYING  # so that ``ros2 run`` moves at once (the standard: STOPPED)
        self.external_time = False     # the time is given from outside (the test kit)
        self.quit_requested = False
        self.stepping = None
        self.time_ns = None            # the time of the latest tick
        self.grid = None               # the map (core.maps.GridMap), None: the endless plane
        poses = config.start_poses(config.initial_pose).tolist()
        self.launched = [(name or config.entity_name, name, pose)  # what a reset of ALL brings
                         for name, pose in zip(config.robot_names(), poses)]
        robots = [Entity(name, scope, pose, False) for name, scope, pose in self.launched]
        self.groups = [Group(config, {}, robots)]
        self.entities = {robot.name: robot for robot in robots}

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
        starts = dict(zip(config.robot_names(), config.start_poses(config.initial_pose).tolist()))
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
        """Run the tick at t_ns: every group brought to it; return [(group, events)]."""
        colliding = self.grid is not None and [g for g in self.groups if g.config.collisions]
        if colliding:
            before = [group.settled_poses() for group in colliding]
        reports = self.advance(t_ns)
        if colliding:
            reports += self._contacts(colliding, before)
        self.time_ns = t_ns
        return reports

    def discs(self):
        """Return (entities, x, y, radius) of every robot as it stands (its footprint's disc)."""
        return contacts.bodies(self.groups)

    def footprints(self):
        """Return the polygon footprints in the world (C, E, 2), NaN for discs; None: all discs."""
        return contacts.footprints(self.groups)

    def _contacts(self, colliding, before):
        """Hold every robot of ``colliding`` groups at its first contact of this tick."""
        return contacts.settle(self.grid, self.groups, colliding, before)

    def clear_of_walls(self, config, eta):
        """Return why a robot of ``config`` cannot stand at eta in the map, or None."""
        if self.grid is None or not config.collisions:
            return None
        if contacts.grid_overlaps(self.grid, [eta[0]], [eta[1]], config.footprint_radius())[0]:
            return (f'x={eta[0]:.3f} y={eta[1]:.3f} is in a wall of {self.grid.name!r} (a '
                    f'footprint of radius {config.footprint_radius():.3f} m)')
        return None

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

    def find(self, name):
        """Return the entity called name, or None."""
        return self.entities.get(name)

    def _frame_ok(self, frame):
        """Return True for a frame the world knows: '', 'world' or a robot's odom frame."""
        return frame in WORLD_FRAMES or any(frame == robot.frames[0]
                                            for robot in self.entities.values())

    def _pose_of(self, position, orientation, frame):
        """Return (eta, None) of a pose in the world, or (None, why it is refused)."""
        if not self._frame_ok(frame):
            return None, (f"unknown frame {frame[:100]!r}: poses are in 'world' (or ''), the "
                          "common frame of every robot's odom")
        psi = yaw_of(orientation)
        if psi is None:
            return None, f'orientation {list(orientation)} is not a unit quaternion'
        if not all(math.isfinite(c) for c in position):
            return None, f'position {list(position)} is not finite'
        return (position[0], position[1], psi), None

    def _group_for(self, overrides):
        """Return (the group whose configuration these per-robot values give or None, config)."""
        config = replace(self.config, **overrides)
        key = [getattr(config, name) for name in resources.PER_ROBOT]
        for group in self.groups:
            if [getattr(group.config, name) for name in resources.PER_ROBOT] == key:
                return group, config
        return None, config

    def _unique_name(self, wanted):
        base, k = wanted or 'robot', 0
        while f'{base}_{k}' in self.entities:
            k += 1
        return f'{base}_{k}'

    def _named(self, name, allow_renaming, namespace):
        """Return (name, scope) for a spawn, or raise SpawnError with the standard's code."""
        if not name and not allow_renaming:
            raise SpawnError('NAME_INVALID', 'name is empty and allow_renaming is false')
        if name and resources.check_name(name):
            raise SpawnError('NAME_INVALID', resources.check_name(name))
        if not name or name in self.entities:
            if not allow_renaming:
                raise SpawnError('NAME_NOT_UNIQUE', f'an entity is already called {name!r}')
            name = self._unique_name(name)
        scope = (namespace or name).strip('/')
        why = resources.check_namespace(namespace) if namespace else None
        taken = [robot.name for robot in self.entities.values() if robot.scope == scope]
        if why or taken:
            raise SpawnError('NAMESPACE_INVALID', why or (f'namespace {scope!r} is the namespace '
                                                          f'of {taken[0]!r}'))
        return name, scope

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
            name, scope = self._named(name or resource_name, allow_renaming, namespace)
        except SpawnError as error:
            return Reply(Code(error.code), str(error))
        eta, why = self._pose_of(position, orientation, frame)
        if why:
            return Reply(Code.INVALID_POSE, 'initial_pose: ' + why)
        group, config = self._group_for(overrides)
        robot = Entity(name, scope, eta, True)
        if group is None:
            try:
                config.plant_config()
            except ValueError as error:
                return Reply(Code.RESOURCE_PARSE_ERROR, str(error))
        why = self.clear_of_walls(config, eta)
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
        robot = self.find(name)
        if robot is None:
            return Reply(Code.NOT_FOUND, f'no entity {name[:100]!r}')
        plant, row = robot.group.plant, robot.row
        x, y, psi = plant.pose(row)
        twist = body_to_world_cs(math.cos(psi), math.sin(psi), *plant.twist(row))
        return Reply(Code.OK, entity=robot, state=(plant.time_ns or 0, (x, y, psi), twist))

    def set_entity_state(self, name, position, orientation, *, frame='', twist=(0.0, 0.0, 0.0),
                         t_ns=None):
        """Teleport a robot and hold ``twist`` (vx, vy, r in the world frame) as its command."""
        robot = self.find(name)
        if robot is None:
            return Reply(Code.NOT_FOUND, f'no entity {name[:100]!r}')
        eta, why = self._pose_of(position, orientation, frame)
        why = why or self.clear_of_walls(robot.group.config, eta)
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
        if self.external_time and state != SimState.QUITTING:
            return Reply(Code.STATE_TRANSITION_ERROR, 'the test kit gives this simulator its time')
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
        if self.external_time:
            return Reply(Code.OPERATION_FAILED, 'the test kit gives this simulator its time')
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

    def load_world(self, grid):
        """Clear the scene and load ``grid``: the simulation is left STOPPED (the standard)."""
        self._end_stepping(canceled=True)
        reply = self.clear()
        self.grid = grid
        if self.state == SimState.PLAYING:
            latest = self.latest_ns()
            self.time_ns = latest if latest is not None else self.time_ns
            reply.time = (Time.PAUSE,)
        self.state = SimState.STOPPED
        reply.message = f'{grid.name}: {grid.width} x {grid.height} cells of {grid.resolution:g} m'
        return reply

    def unload_world(self):
        """Remove every entity and the map: back to the endless plane (the state is kept)."""
        if self.grid is None:
            return Reply(Code.NO_WORLD_LOADED, 'no world is loaded (the endless plane)')
        self._end_stepping(canceled=True)
        reply = self.clear()
        self.grid = None
        return reply

    def check_launched(self):
        """Return why a launched robot cannot stand where it starts in the map, or None."""
        for robot in self.entities.values():
            why = self.clear_of_walls(robot.group.config, robot.start)
            if why:
                return f'robot {robot.name!r}: {why}'
        return None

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
        if time_too and (self.start_ns is None or self.external_time):
            if scope == Scope.TIME:
                return Reply(Code.FEATURE_UNSUPPORTED, 'SCOPE_TIME: the time is the node clock '
                             '(publish_clock is false)')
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
