"""World and resource URIs: a path, ``file://PATH`` or ``package://PKG/PATH``, resolved once."""

import os

from mobile_robot_kinematics.core import maps


def resolve(uri):
    """Return the file of a world URI: a path, file://PATH or package://PKG/PATH."""
    if uri.startswith('file://'):
        return uri[len('file://'):]
    if uri.startswith('package://'):
        package, _, rest = uri[len('package://'):].partition('/')
        from ament_index_python.packages import (get_package_share_directory,
                                                 PackageNotFoundError)
        try:
            return os.path.join(get_package_share_directory(package), rest)
        except (PackageNotFoundError, ValueError):
            raise maps.MapError('RESOURCE_PARSE_ERROR', f'{uri}: no package {package!r} in '
                                'the ament index') from None
    return os.path.expanduser(uri)
