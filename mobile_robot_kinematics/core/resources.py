"""
What a spawn request describes: a built-in drive (its uri), a YAML map of parameters, or a URDF.

A spawned robot takes the simulator's per-robot parameters (``PER_ROBOT``: drive, geometry,
limits) from its resource, the rest from the simulator. Every value is checked by the same
``Spec`` as the parameter itself, so a resource is refused with the same words as a
``ros2 param set``. Names and namespaces are checked here too, by rcl's rules for a namespace.

ROS-free: YAML is read by the function the caller gives (``yaml.safe_load`` on the nodes), so
the core itself loads nothing but the standard library and numpy.
"""

import re

from mobile_robot_kinematics.core.parameters import ENTITY_NAME, SIMULATOR_SPECS
from mobile_robot_kinematics.core.robot_description import read_geometry
from mobile_robot_kinematics.core.specs import shown

URI_PREFIX = 'model://mobile_robot_kinematics/'
SPAWN_FORMATS = ('yaml', 'urdf')
MAX_RESOURCE_BYTES = 1 << 20
PER_ROBOT = ('drive', 'wheel_radius', 'track_width', 'half_length', 'half_width',
             'base_radius', 'omni_angles', 'holonomic', 'max_linear_speed', 'max_angular_speed',
             'max_wheel_speed', 'max_linear_accel', 'max_angular_accel', 'max_wheel_accel',
             'scan', 'scan_range_min', 'scan_range_max', 'scan_angle_min', 'scan_angle_max',
             'scan_angle_increment', 'scan_use_inf', 'scan_noise_std', 'robot_radius',
             'footprint')
SPECS = {spec.name: spec for spec in SIMULATOR_SPECS if spec.name in PER_ROBOT}
DRIVES = SPECS['drive'].choices  # body and the wheeled drives
DESCRIPTIONS = {
    'body': 'a rigid body commanded by its twist (u, v, r)',
    'differential': 'two wheels on one axle, track_width apart',
    'skid_steer': 'four wheels, skid steering',
    'mecanum': 'four mecanum wheels in the X arrangement',
    'omni': 'omni wheels on a circle of base_radius',
}


class SpawnError(ValueError):
    """A resource that cannot be spawned: ``code`` is the SpawnEntity result code's name."""

    def __init__(self, code, message):
        """Keep the result code's name (e.g. 'RESOURCE_PARSE_ERROR') with the message."""
        super().__init__(message)
        self.code = code


def spawnables():
    """Return (uri, description) of each built-in drive, with the default geometry."""
    defaults = ', '.join(f'{name} {SPECS[name].default}' for name in
                         ('wheel_radius', 'track_width', 'half_length', 'half_width',
                          'base_radius'))
    return [(URI_PREFIX + drive, f'{drive}: {DESCRIPTIONS[drive]} ({defaults})')
            for drive in DRIVES]


def parse_resource(uri, resource_string, read_yaml=None):
    """
    Return (the name the resource gives or '', {parameter: value}) for a spawn request.

    The uri wins when both are given (as SpawnEntity says). SpawnError otherwise. ``read_yaml``
    turns YAML text into Python values (raising on bad YAML); without it YAML is unsupported.
    """
    if uri:
        if not uri.startswith(URI_PREFIX):
            raise SpawnError('UNSUPPORTED_FORMAT', f'uri {uri[:200]!r}: the spawnable uris are '
                             f'{URI_PREFIX}<drive> (see get_spawnables); a resource goes in '
                             'resource_string as YAML or URDF')
        drive = uri[len(URI_PREFIX):]
        if drive not in DRIVES:
            raise SpawnError('RESOURCE_PARSE_ERROR', f'uri {uri[:200]!r}: no drive {drive!r} '
                             f"(one of {', '.join(DRIVES)})")
        return '', {'drive': drive}
    if not resource_string:
        raise SpawnError('NO_RESOURCE', 'both uri and resource_string are empty')
    size = len(resource_string.encode())
    if size > MAX_RESOURCE_BYTES:
        raise SpawnError('RESOURCE_PARSE_ERROR', f'resource_string of {size} bytes is over '
                         f'the limit of {MAX_RESOURCE_BYTES} bytes')
    if resource_string.lstrip().startswith('<'):
        try:
            name, values = read_geometry(resource_string)
        except ValueError as error:
            raise SpawnError('RESOURCE_PARSE_ERROR', f'URDF: {error}') from None
        return name, _checked(values, 'URDF')
    if read_yaml is None:
        raise SpawnError('UNSUPPORTED_FORMAT', 'this world reads no YAML resources (no YAML '
                         'reader was given); spawn a uri or a URDF')
    try:
        values = read_yaml(resource_string)
    except Exception as error:  # the reader's own error type, whatever the reader
        raise SpawnError('RESOURCE_PARSE_ERROR',
                         f'not YAML: {str(error).splitlines()[0]}') from None
    if not isinstance(values, dict):
        raise SpawnError('UNSUPPORTED_FORMAT', 'resource_string must be a YAML map of '
                         f"parameters ({', '.join(PER_ROBOT)}) or a URDF made by "
                         f'robot_description (got {type(values).__name__})')
    name = values.pop('name', '')
    if not isinstance(name, str):
        raise SpawnError('RESOURCE_PARSE_ERROR', f"'name' must be a string (got {shown(name)})")
    return name, _checked(values, 'YAML')


def _checked(values, where):
    """Check each value by its parameter's Spec; return them typed as the parameters are."""
    checked = {}
    for key, value in values.items():
        spec = SPECS.get(key)
        if spec is None:
            raise SpawnError('RESOURCE_PARSE_ERROR', f'{where}: {shown(key)} is not a per-robot '
                             f"parameter (one of {', '.join(PER_ROBOT)})")
        value = _typed(spec, value)
        reason = 'has the wrong type' if value is None else spec.reason(value)
        if reason:
            raise SpawnError('RESOURCE_PARSE_ERROR', f'{where}: {key} {reason}')
        checked[key] = value
    return checked


def _typed(spec, value):
    """Return value as the type of spec's default (int to float, list items to float)."""
    default = spec.default
    if isinstance(default, bool):
        return value if isinstance(value, bool) else None
    if isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        return float(value) if ok else None
    if isinstance(default, list):
        if not isinstance(value, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return None
        return [float(v) for v in value]
    return value if isinstance(value, type(default)) else None


def check_name(name):
    """Return why ``name`` cannot name an entity (it is also its default namespace), or None."""
    if not ENTITY_NAME.match(name):
        return (f'entity name {name[:100]!r} must start with a letter and hold only letters, '
                'digits and underscores (it is also the default namespace)')
    return None


NAMESPACE_MAX_LENGTH = 245  # rmw's RMW_NODE_NAME_MAX_NAME_LENGTH leaves this for a namespace
NAMESPACE_TOKEN = re.compile(r'[A-Za-z_][A-Za-z0-9_]*\Z')


def check_namespace(namespace):
    """Return why ``namespace`` cannot hold a robot's topics (rcl's namespace rules), or None."""
    if namespace in ('/', ''):
        return 'entity_namespace must not be the root namespace'
    why = None
    full = namespace if namespace.startswith('/') else '/' + namespace
    tokens = full[1:].split('/')
    if len(full) > NAMESPACE_MAX_LENGTH:
        why = f'namespace should not exceed {NAMESPACE_MAX_LENGTH} characters'
    elif full.endswith('/'):
        why = "namespace must not end with a '/'"
    elif '' in tokens:
        why = "namespace must not contain repeated '/'"
    elif re.search(r'[^A-Za-z0-9_/]', full):
        why = "namespace must not contain characters other than alphanumerics, '_', or '/'"
    elif not all(NAMESPACE_TOKEN.match(token) for token in tokens):
        why = 'namespace must not have a token that starts with a number'
    return f'entity_namespace {namespace[:100]!r}: {why}' if why else None
