"""
Parameters declared once: each ``Spec`` row gives everything else (ROS-free).

From a Spec come the check with its reason, the field of a frozen config (``make_config``), the
ROS descriptor (``ros.parameters.descriptor``), and the rows of config/*.yaml and of the
documentation tables (``parameter_docs``). The core's world checks a spawned robot's values with
the same rows as the node checks its parameters, so both refuse with the same words.
"""

from dataclasses import dataclass, fields as dataclass_fields, make_dataclass
import math
import re
from typing import Callable, Optional

from mobile_robot_kinematics.core.wheels import DRIVE_NAMES, make_drive, omni
import numpy as np


SHOWN = 60  # characters of a value a message quotes


def shown(value):
    """Return a value for a message, never long: a short one as repr() gives it, else cut."""
    sequence = not isinstance(value, (str, bytes, dict, set, frozenset)) and hasattr(
        value, '__len__')
    if sequence and len(value) <= 8 and all(isinstance(v, (int, float)) for v in value):
        text = repr([v.item() if hasattr(v, 'item') else v for v in value])
    elif sequence or isinstance(value, (dict, set, frozenset)):
        return f'a {type(value).__name__} of {len(value)} items'
    elif isinstance(value, (str, bytes, int, float, bool, type(None))):
        text = repr(value[:SHOWN + 1] if isinstance(value, (str, bytes)) else value)
    else:
        return f'a {type(value).__name__}'
    return text if len(text) <= SHOWN else text[:SHOWN] + '...'


@dataclass(frozen=True)
class Spec:
    """One parameter: default, description with its unit, range or values, read-only."""

    name: str
    default: object
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: tuple = ()
    length: Optional[int] = None
    min_length: Optional[int] = None
    non_negative: bool = False
    read_only: bool = False
    check: Optional[Callable[[object], Optional[str]]] = None
    dynamic: bool = False  # a list that may be empty: rclpy cannot type [] (see _list_reason)
    words: str = ''        # the range or values in words, when the fields above cannot say it

    @property
    def constraints(self):
        """Return the range or values in words (the README column, ``ros2 param describe``)."""
        if self.words:
            return self.words
        if self.choices:
            return 'one of ' + ', '.join(self.choices)
        if self.low is not None:
            return f'{self.low:g} .. {self.high:g}'
        if isinstance(self.default, list):
            count = (f'{self.length}' if self.length is not None
                     else f'{self.min_length} or more')
            return f'{count} finite numbers' + (' >= 0' if self.non_negative else '')
        return 'true / false' if isinstance(self.default, bool) else ''

    def reason(self, value):
        """Return why ``value`` is refused, or None when it is accepted."""
        if self.dynamic:
            return _list_reason(value) or (self.check(value) if self.check else None)
        if value is None:  # rclpy's NOT_SET, e.g. from -p name:=[]
            return f'has no value (an empty list has no type; expected {type_words(self.default)})'
        if isinstance(self.default, (float, int)) and not isinstance(self.default, bool):
            if not math.isfinite(value):
                return f'must be a finite number (got {value})'
            if self.low is not None and not self.low <= value <= self.high:
                return f'must be in {self.low:g} .. {self.high:g} (got {value:g})'
        if isinstance(self.default, list) and not (self.default
                                                   and isinstance(self.default[0], str)):
            if self.length is not None and len(value) != self.length:
                return f'must have {self.length} values (got {len(value)})'
            if self.min_length is not None and len(value) < self.min_length:
                return f'must have at least {self.min_length} values (got {len(value)})'
            if not all(math.isfinite(v) for v in value):
                return f'must be finite numbers (got {shown(value)})'
            if self.non_negative and any(v < 0.0 for v in value):
                return f'must be >= 0 (got {shown(value)})'
        if self.choices and value not in self.choices:
            return f"must be one of {', '.join(self.choices)} (got {shown(value)})"
        return self.check(value) if self.check is not None else None


def _list_reason(value):
    """
    Judge a list parameter that may be empty: [] reaches rclpy typed as bytes, or unset.

    Such a parameter is declared with dynamic typing, so its type is checked here: a list of
    finite numbers (integers accepted), or nothing.
    """
    if value is None or (isinstance(value, (list, tuple, bytes)) and len(value) == 0):
        return None
    if isinstance(value, (str, bytes, bool)) or not hasattr(value, '__len__') or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return f'must be a list of numbers (got {shown(value)})'
    if not all(math.isfinite(v) for v in value):
        return f'must be finite numbers (got {shown(value)})'
    return None


def frame_id(value):
    """Check a TF frame id: not empty, no leading slash or space (tf2 refuses those)."""
    if not value or value.startswith('/') or ' ' in value:
        return f'must be a frame name without spaces or a leading slash (got {shown(value)})'
    return None


def make_config(name, specs, base=object):
    """Return a frozen dataclass with one field per spec, for the values of a ParameterTable."""
    fields = [(spec.name, type(spec.default)) for spec in specs]
    return make_dataclass(name, fields, bases=(base,), frozen=True)


def core_defaults(config_class):
    """Return {field: default} of a core config dataclass: the one place each is stated."""
    return {f.name: list(f.default) if isinstance(f.default, tuple) else f.default
            for f in dataclass_fields(config_class)}


def core_config(config_class, values, **extra):
    """Return ``config_class`` built by keyword from the parameter values of its field names."""
    names = {f.name for f in dataclass_fields(config_class)} - set(extra)
    return config_class(**{name: getattr(values, name) for name in names}, **extra)


def type_words(default):
    """Return a short name of the type of a default value."""
    if isinstance(default, list):
        return 'a list of numbers such as [1.0, 2.0]'
    if isinstance(default, bool):
        return 'true or false'
    if isinstance(default, float):
        return 'a floating-point number such as 1.0 (write 1.0, not 1)'
    if isinstance(default, int):
        return 'an integer'
    return 'a string'


# Shared by both nodes -------------------------------------------------------------------------

def speed_limit_specs(defaults):
    """Return the speed-limit parameters (same meaning in the simulator and the controller)."""
    return (
        Spec('max_linear_speed', defaults['max_linear_speed'], 'Limit on |(u, v)| in m/s, '
             'scaling (u, v) so its direction is kept; 0 = no limit.', 0.0, 1e6),
        Spec('max_angular_speed', defaults['max_angular_speed'], 'Limit on |r| in rad/s; '
             '0 = no limit.', 0.0, 1e6),
    )


def frame_specs(odom, base):
    """Return odom_frame_id and base_frame_id, read-only, described by ``odom`` and ``base``."""
    return (Spec('odom_frame_id', 'odom', odom, read_only=True, check=frame_id),
            Spec('base_frame_id', 'base_link', base, read_only=True, check=frame_id))


def drive_specs(what):
    """Return the wheel-drive parameters shared by the nodes; ``what`` says what drive does."""
    return (
        Spec('drive', 'body', what, choices=DRIVE_NAMES, read_only=True),
        Spec('wheel_radius', 0.05, 'Wheel radius in metres (m).', 1e-4, 10.0),
        Spec('track_width', 0.3, 'Distance between left and right wheels in metres (m) '
             '(differential, skid_steer).', 1e-4, 100.0),
        Spec('half_length', 0.15, 'Half the distance between front and rear axles in metres (m) '
             '(mecanum, skid_steer).', 1e-4, 100.0),
        Spec('half_width', 0.15, 'Half the distance between left and right wheels in metres (m) '
             '(mecanum).', 1e-4, 100.0),
        Spec('base_radius', 0.15, 'Distance of each omni wheel from the centre in metres (m).',
             1e-4, 100.0),
        Spec('omni_angles', [0.0, 120.0, 240.0], 'Omni wheel positions in degrees, '
             'counter-clockwise from the x axis (3 or more).', min_length=3, read_only=True,
             check=_omni_rank),
    )


def _name_prefix(value):
    if not re.fullmatch(r'[A-Za-z][A-Za-z0-9_]*', value):
        return ('must start with a letter and hold only letters, digits and underscores '
                f'(a topic name token; got {shown(value)})')
    return None


def _robot_names(value):
    if list(value) == ['']:
        return None  # not given: named by robot_prefix
    for name in value:
        why = _name_prefix(name) if isinstance(name, str) else 'must be a string'
        if why:
            return f'every name {why}'
    if len(set(value)) != len(value):
        return 'must not repeat a name (each robot its own topics and frames)'
    return None


def fleet_specs():
    """Return the fleet parameters shared by the nodes: how many robots, their names, poses."""
    return (
        Spec('robot_count', 1, 'Number of robots; 1 with robot_offset 0 keeps the plain topic '
             'and frame names, more scope them by robot name.', 1, 100000, read_only=True),
        Spec('robot_names', [''], "The robots' names (as nav2_bringup's robots: robot1, "
             'robot2 ...), each scoping its topics; when given, robot_count is their number '
             "and robot_prefix / robot_offset are not used. [''] = named by robot_prefix.",
             read_only=True, check=_robot_names),
        Spec('robot_prefix', 'robot_', 'Robot i is named <robot_prefix><robot_offset + i>: its '
             'topics <name>/cmd_vel, <name>/odom ..., its frames <name>/odom -> '
             '<name>/base_link.', read_only=True, check=_name_prefix),
        Spec('robot_offset', 0, 'Index of the first robot, so that several processes can share '
             'one fleet (e.g. 0 and 500).', 0, 1000000, read_only=True),
        Spec('initial_poses', [], 'Start poses of a fleet, flat [x0, y0, psi0, x1, ...] in m and '
             'rad; empty: the grid (formation_spacing, formation_columns).', read_only=True,
             dynamic=True, words='empty, or 3 x robot_count finite numbers'),
        Spec('formation_spacing', 1.0, 'Distance in metres (m) between neighbours of the start '
             'grid: robot_0 at (0, 0), columns along +x, rows along +y, headings 0.', 1e-3,
             1e4, read_only=True),
        Spec('formation_columns', 0, 'Robots per row of the start grid, by global index; '
             '0 = ceil(sqrt(robot_count)). Processes sharing a fleet set the same value.',
             0, 100000, read_only=True),
    )


@dataclass(frozen=True)
class FleetConfig:
    """The frozen values of ``fleet_specs``: the robots' names and start poses."""

    def __post_init__(self):
        """With robot_names given, robot_count is their number (a conflict: fleet_check)."""
        if self.named:
            object.__setattr__(self, '_count_given', self.robot_count)
            object.__setattr__(self, 'robot_count', len(self.robot_names))

    @property
    def named(self):
        """Return True when the robots are named by robot_names (not by robot_prefix)."""
        return list(self.robot_names) != ['']

    @property
    def fleet(self):
        """Return True when the topics and frames are scoped by robot name."""
        return self.named or self.robot_count > 1 or self.robot_offset > 0

    def entity_names(self):
        """Return the robots' names: [''] for the single unscoped robot."""
        if self.named:
            return list(self.robot_names)
        if not self.fleet:
            return ['']
        return [f'{self.robot_prefix}{self.robot_offset + i}' for i in range(self.robot_count)]

    def fleet_check(self):
        """Return why robot_names or initial_poses does not fit robot_count, or None."""
        given = getattr(self, '_count_given', 1)
        if given not in (1, self.robot_count):
            return (f"parameter 'robot_count': {given} robots, but robot_names names "
                    f'{self.robot_count} (leave robot_count at 1, or give as many names)')
        poses = self.initial_poses or ()
        if poses and len(poses) != 3 * self.robot_count:
            return (f"parameter 'initial_poses': must have 3 x robot_count = "
                    f'{3 * self.robot_count} values (got {len(poses)})')
        return None

    def start_poses(self, single=(0.0, 0.0, 0.0)):
        """Return the robots' start poses (N, 3): initial_poses, else the grid (or ``single``)."""
        n = self.robot_count
        if self.initial_poses:
            return np.array(self.initial_poses, dtype=float).reshape(n, 3)
        if not self.fleet:
            return np.array([single], dtype=float)
        return grid_poses(n, self.formation_spacing, self.formation_columns, self.robot_offset)


def grid_poses(count, spacing, columns=0, offset=0):
    """
    Return the start grid (count, 3): global index g at column g mod c, row g div c.

    c = columns, or ceil(sqrt(count)) when 0; robot_0 at (0, 0), ``spacing`` metres apart.
    """
    columns = columns or math.ceil(math.sqrt(count))
    index = offset + np.arange(count)
    poses = np.zeros((count, 3))
    poses[:, 0] = (index % columns) * spacing
    poses[:, 1] = (index // columns) * spacing
    return poses


def _omni_rank(value):
    try:
        omni(1.0, 1.0, value)
    except ValueError as error:
        return f'{error} (got {shown(value)})'
    return None


@dataclass(frozen=True)
class DriveConfig:
    """The frozen values of ``drive_specs``, shared by the nodes' configs."""

    def make_drive(self):
        """Return the WheelConfiguration of a wheeled drive, or None for 'body'."""
        if self.drive == 'body':
            return None
        return make_drive(self.drive, self.wheel_radius, self.track_width, self.half_length,
                          self.half_width, self.base_radius, self.omni_angles)
