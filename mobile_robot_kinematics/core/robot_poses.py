"""
The ``robots`` argument of nav2_bringup's multi-robot launch files, read without YAML.

``robot1={x: 1.0, y: 1.0, yaw: 1.5707}; robot2={x: 2.0, y: 1.0, yaw: 0.0}``: robots separated
by ';', each a name and a flow mapping of x, y, z, roll, pitch, yaw in m and rad (nav2_common's
``ParseMultiRobotPose``; a key left out is 0). A planar robot keeps x, y and yaw; z, roll and
pitch are accepted and ignored. Where the original skips what it cannot read, anything
malformed here is refused with one line naming it (``RobotsError``), so nothing starts.
"""

import math
import re

KEYS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')
MAX_TEXT = 1 << 20   # characters of the argument
MAX_ROBOTS = 100000  # the simulator's robot_count limit
_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*')
_NUMBER = re.compile(r'[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?')


class RobotsError(ValueError):
    """A ``robots`` string that cannot be read: the message says where and why."""


def _short(text, limit=40):
    return repr(text if len(text) <= limit else text[:limit] + '...')


def parse_robots(text):
    """Return [(name, (x, y, yaw))] of a ``robots`` string, in its order; RobotsError if bad."""
    if not isinstance(text, str) or len(text) > MAX_TEXT:
        raise RobotsError(f'must be a string of at most {MAX_TEXT} characters')
    entries = [entry.strip() for entry in text.split(';')]
    if entries and not entries[-1]:
        entries.pop()  # a trailing ';'
    if not entries or entries == ['']:
        raise RobotsError("no robots (e.g. 'robot1={x: 0.0, y: 0.0, yaw: 0.0}')")
    if len(entries) > MAX_ROBOTS:
        raise RobotsError(f'{len(entries)} robots: at most {MAX_ROBOTS}')
    robots, seen = [], set()
    for k, entry in enumerate(entries, 1):
        name, equals, pose = entry.partition('=')
        name, pose = name.strip(), pose.strip()
        where = f'robot {k} ({_short(name or entry)})'
        if not equals:
            raise RobotsError(f'{where}: expected name={{x: ..., y: ..., yaw: ...}}')
        if not _NAME.fullmatch(name):
            raise RobotsError(f'{where}: the name must start with a letter and hold only '
                              'letters, digits and underscores (it is the namespace)')
        if name in seen:
            raise RobotsError(f'{where}: the name is given twice')
        seen.add(name)
        values = _mapping(pose, where)
        robots.append((name, (values['x'], values['y'], values['yaw'])))
    return robots


def _mapping(text, where):
    """Return {key: float} of a flow mapping '{x: 1.0, yaw: 0.5}' (keys of KEYS, others 0)."""
    if not (text.startswith('{') and text.endswith('}')):
        raise RobotsError(f'{where}: the pose must be a mapping in braces (got {_short(text)})')
    values = dict.fromkeys(KEYS, 0.0)
    body = text[1:-1].strip()
    given = set()
    for item in ([] if not body else body.split(',')):
        key, colon, value = item.partition(':')
        key, value = key.strip(), value.strip()
        if not colon or key not in KEYS:
            raise RobotsError(f'{where}: {_short(item.strip())} is not one of '
                              f'{", ".join(KEYS)} with a value')
        if key in given:
            raise RobotsError(f'{where}: {key} is given twice')
        given.add(key)
        if not _NUMBER.fullmatch(value) or not math.isfinite(float(value)):
            raise RobotsError(f'{where}: {key} must be a finite number (got {_short(value)})')
        values[key] = float(value)
    return values
