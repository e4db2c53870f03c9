"""package.xml declares every package that the code, the tests and the benchmarks import."""

import ast
import glob
import os
import sys
import xml.etree.ElementTree as ElementTree

from helpers import REPO


# rosdep keys of the Python packages that are not ROS packages (their import name differs).
ROSDEP = {'numpy': 'python3-numpy', 'matplotlib': 'python3-matplotlib', 'PIL': 'python3-pil',
          'yaml': 'python3-yaml', 'hypothesis': 'python3-hypothesis', 'pytest': 'python3-pytest',
          'rosbags': 'python3-rosbags-pip', 'websockets': 'python3-websockets',
          'sphinx': 'python3-sphinx', 'myst_parser': 'python3-myst-parser-pip',
          'docutils': 'python3-docutils'}
# Imported, but with no rosdep key known: from pip on both routes (requirements.txt, README).
PIP_ONLY = {'foxglove', 'mcap'}
SHIPPED = ['mobile_robot_kinematics/*.py', 'mobile_robot_kinematics/*/*.py', 'launch/*.py']
CHECKED = ['test/*.py', 'test/*/*.py', 'bench/*.py', 'bench/baseline/*.py',
           'examples/*.py', 'doc/*.py', 'doc/_ext/*.py']


def imported(patterns):
    """Return {top-level module: a file importing it} for the files matching ``patterns``."""
    found = {}
    for pattern in patterns:
        for path in sorted(glob.glob(os.path.join(REPO, pattern))):
            with open(path) as stream:
                tree = ast.parse(stream.read(), path)
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    found.setdefault(name.split('.')[0], os.path.relpath(path, REPO))
    return found


def local_modules():
    """Return the names that are this repository's own modules."""
    names = {'mobile_robot_kinematics'}
    for pattern in CHECKED:
        paths = glob.glob(os.path.join(REPO, pattern))
        names |= {os.path.splitext(os.path.basename(p))[0] for p in paths}
        names |= {os.path.basename(os.path.dirname(p)) for p in paths
                  if p.endswith('__init__.py')}  # a package of the tests or the benches
    return names


def third_party(modules):
    """Return {rosdep key: file} of the modules that are neither stdlib nor ours."""
    own = local_modules()
    return {ROSDEP.get(name, name): path for name, path in modules.items()
            if name not in sys.stdlib_module_names and name not in own | PIP_ONLY}


def declared(*tags):
    """Return the dependency names package.xml lists under the given tags."""
    root = ElementTree.parse(os.path.join(REPO, 'package.xml')).getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def test_shipped_code_imports_only_exec_dependencies():
    """Each package the installed code imports is an exec_depend (rosdep installs it)."""
    needed = third_party(imported(SHIPPED))
    missing = {key: path for key, path in needed.items()
               if key not in declared('exec_depend', 'depend')}
    assert not missing, f'package.xml lacks <exec_depend> for {missing}'
    assert 'rclpy' in needed and 'python3-numpy' in needed


def test_tests_and_benchmarks_import_only_declared_dependencies():
    """Each package the tests and benchmarks import is an exec_depend or a test_depend."""
    needed = third_party(imported(CHECKED))
    missing = {key: path for key, path in needed.items()
               if key not in declared('exec_depend', 'depend', 'test_depend')}
    assert not missing, f'package.xml lacks <test_depend> for {missing}'
    assert 'python3-pytest' in needed


def test_every_declared_dependency_is_used():
    """No dependency is declared that nothing imports or runs (launch-only ones excepted)."""
    used = set(third_party(imported(SHIPPED + CHECKED)))
    launched = {'robot_state_publisher', 'rviz2', 'launch', 'launch_ros'}
    unused = declared('exec_depend', 'test_depend') - used - launched
    assert not unused, f'package.xml declares {sorted(unused)} but nothing imports them'
