"""
The worlds there are: the package's own and the map YAMLs of any folder, listed within bounds.

Any folder may be named, whatever it holds: a listing looks at its first ``MAX_ENTRIES``
entries and reads at most ``MAX_LISTED`` YAML files of it, each of at most
``MAX_LISTED_BYTES``. ``load_prepared`` reads a world and makes what its first tick needs.
"""

import os

from mobile_robot_kinematics.core import scan
from mobile_robot_kinematics.resources import maps
from mobile_robot_kinematics.resources.files import read_text, read_yaml

PACKAGE = 'mobile_robot_kinematics'
MAX_ENTRIES = 10000     # directory entries a folder's listing looks at
MAX_LISTED = 64         # map YAMLs read from one folder
MAX_LISTED_BYTES = 16384  # a YAML longer than this is not listed as a world (map_saver's: 150)


def package_worlds():
    """Return the folder of the worlds this package ships, or None when it is not installed."""
    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    try:
        return os.path.join(get_package_share_directory(PACKAGE), 'worlds')
    except PackageNotFoundError:
        return None


def load_prepared(uri, resource_string=''):
    """Return the GridMap of a world with what its first tick needs made (MapError: why not)."""
    grid = maps.load(uri, resource_string)
    grid.clearance()
    scan.prepare(grid)
    return grid


def world_files(folder):
    """Return ([(name, path)] of the map YAMLs in ``folder``, sorted by name; what was cut)."""
    found, cut = [], []
    names = []
    try:
        with os.scandir(folder) as entries:
            for count, entry in enumerate(entries):
                if count >= MAX_ENTRIES:
                    cut.append(f'{folder}: only its first {MAX_ENTRIES} entries were looked at')
                    break
                if entry.name.endswith('.yaml'):
                    names.append(entry.name)
    except OSError:
        return found, cut
    names.sort()
    if len(names) > MAX_LISTED:
        cut.append(f'{folder}: {len(names)} YAML files, the first {MAX_LISTED} read')
    for name in names[:MAX_LISTED]:
        path = os.path.join(folder, name)
        try:
            doc = read_yaml(read_text(path, MAX_LISTED_BYTES))
        except Exception:  # noqa: B902 - unreadable, too long, or not YAML: not a world
            continue
        if isinstance(doc, dict) and 'image' in doc and 'resolution' in doc:
            found.append((name[:-len('.yaml')], path))
    return found, cut
