"""
Resources: what the simulator and the tools read from files and the ament index, in one place.

URIs are resolved once (``uris``: a path, ``file://`` or ``package://``); files are read within
stated bounds whatever a path names (``files``); map files as map_server reads them and
map_saver writes them (``maps``); the worlds there are (``worlds``); trajectory and command CSV
files (``trajectories``). The core parses the text and arrays these return and never opens a
file; the nodes and the test kit import this layer, never ``tools``.
"""

from mobile_robot_kinematics.resources.files import (
    FileRefused, open_regular, read_file, read_text, read_yaml)
from mobile_robot_kinematics.resources.maps import load, read_image, write_map
from mobile_robot_kinematics.resources.trajectories import (
    load_trajectory_csv, read_time_series, TrajectoryFiles)
from mobile_robot_kinematics.resources.uris import resolve
from mobile_robot_kinematics.resources.worlds import load_prepared, package_worlds, world_files

__all__ = ['FileRefused', 'load', 'load_prepared', 'load_trajectory_csv', 'open_regular',
           'package_worlds', 'read_file', 'read_image', 'read_text', 'read_time_series',
           'read_yaml', 'resolve', 'TrajectoryFiles', 'world_files', 'write_map']
