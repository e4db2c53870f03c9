"""
Entities in groups: every robot is one record, the robots of one configuration one plant.

Every robot is an ``Entity`` (one record: name, topic scope, group, row, start pose, spawned or
launched); the robots of one configuration form a ``Group`` (one
``Plant`` of N rows, one numpy update a tick). The ``World`` owns both; a new entity's name and
pose are checked here (``claim_name``, ``pose_in_world``).
"""

from dataclasses import replace
import math

from mobile_robot_kinematics.core import resources
from mobile_robot_kinematics.core.kinematics import xyzw_yaw
from mobile_robot_kinematics.core.plant import Plant
from mobile_robot_kinematics.core.resources import SpawnError
from mobile_robot_kinematics.core.specs import shown

WORLD_FRAMES = ('', 'world')
QUATERNION_TOLERANCE = 1e-3  # |q| may differ from 1 by this much (hand-written quaternions)


def scoped(name, item):
    """Return a topic or frame of the robot called name ('' = the single robot: unchanged)."""
    return f'{name}/{item}' if name else item


class Entity:
    """One robot: its name, topic scope, group and row, start pose (no adapter state)."""

    __slots__ = ('name', 'scope', 'group', 'row', 'start', 'spawned', 'touching')

    def __init__(self, name, scope, start, spawned):
        """Make robot ``name`` starting at ``start``; its topics and frames scoped by scope."""
        self.name, self.scope, self.start, self.spawned = name, scope, list(start), spawned
        self.group, self.row = None, None
        self.touching = None  # what it stands in contact with: 'map', a robot's name, or None

    @property
    def label(self):
        """Return the name its log lines carry: '' for the single robot of a launch."""
        return self.name if self.spawned else self.scope

    @property
    def frames(self):
        """Return (odom frame, base frame) of this robot."""
        config = self.group.config
        return self.frame(config.odom_frame_id), self.frame(config.base_frame_id)

    def frame(self, frame_id):
        """Return this robot's name of ``frame_id``: scoped, unless each robot has its own TF."""
        if self.group.config.tf_layout == 'namespaced':
            return frame_id
        return scoped(self.scope, frame_id)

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
        self.config, self.overrides = config, overrides
        self.scanner = None  # the group's sensors.Scanner, made at its first scan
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


def yaw_of(q):
    """Return the yaw of quaternion q (x, y, z, w), or None when q is not finite and unit."""
    norm = math.sqrt(sum(c * c for c in q))
    if not math.isfinite(norm) or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return None
    return xyzw_yaw(*q)


def pose_in_world(entities, position, orientation, frame):
    """Return (eta, None) of a pose in the world, or (None, why it is refused)."""
    if frame not in WORLD_FRAMES and not any(frame == robot.frames[0]
                                             for robot in entities.values()):
        return None, (f"unknown frame {frame[:100]!r}: poses are in 'world' (or ''), the "
                      "common frame of every robot's odom")
    psi = yaw_of(orientation)
    if psi is None:
        return None, f'orientation {list(orientation)} is not a unit quaternion'
    if not all(math.isfinite(c) for c in position):
        return None, f'position {list(position)} is not finite'
    return (position[0], position[1], psi), None


def claim_name(entities, name, allow_renaming, namespace):
    """Return (name, scope) for a new entity, or raise SpawnError with the standard's code."""
    if not name and not allow_renaming:
        raise SpawnError('NAME_INVALID', 'name is empty and allow_renaming is false')
    if name and resources.check_name(name):
        raise SpawnError('NAME_INVALID', resources.check_name(name))
    if not name or name in entities:
        if not allow_renaming:
            raise SpawnError('NAME_NOT_UNIQUE', f'an entity is already called {shown(name)}')
        base, k = name or 'robot', 0
        while f'{base}_{k}' in entities:
            k += 1
        name = f'{base}_{k}'
    scope = (namespace or name).strip('/')
    why = resources.check_namespace(namespace) if namespace else None
    taken = [robot.name for robot in entities.values() if robot.scope == scope]
    if why or taken:
        raise SpawnError('NAMESPACE_INVALID', why or (f'namespace {shown(scope)} is the '
                                                      f'namespace of {shown(taken[0])}'))
    return name, scope
