"""The package's layers: each module imports only from its own layer and those below it."""

import ast
import glob
import os

from helpers import REPO


PACKAGE = 'mobile_robot_kinematics'
# core <- resources <- ros <- testing, tools on top: what each layer may import of the package
BELOW = {'core': {'core'}, 'resources': {'core', 'resources'},
         'ros': {'core', 'resources', 'ros'}, 'testing': {'core', 'resources', 'ros', 'testing'},
         'tools': {'core', 'resources', 'ros', 'testing', 'tools'}}
# the core imports nothing outside the standard library but numpy; resources nothing of ROS
FOREIGN = {'core': ('rclpy', 'yaml', 'PIL', 'ament_index_python'),
           'resources': ('rclpy',)}


def layer(path):
    """Return the layer of a module of the package ('' for the package's own __init__)."""
    parts = os.path.relpath(path, os.path.join(REPO, PACKAGE)).split(os.sep)
    return parts[0][:-3] if len(parts) == 1 and parts[0] != '__init__.py' else (
        parts[0] if len(parts) > 1 else '')


def imports(path):
    """Return every module name ``path`` imports, at its top and inside functions."""
    with open(path) as stream:
        tree = ast.parse(stream.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.module
            if node.module == PACKAGE:  # from mobile_robot_kinematics import resources
                yield from (f'{PACKAGE}.{alias.name}' for alias in node.names)


def test_no_module_imports_against_the_layers():
    wrong = []
    paths = glob.glob(os.path.join(REPO, PACKAGE, '**', '*.py'), recursive=True)
    assert len(paths) > 40
    for path in sorted(paths):
        own = layer(path)
        if not own:
            continue
        for name in imports(path):
            parts = name.split('.')
            if parts[0] == PACKAGE and len(parts) > 1 and parts[1] not in BELOW[own]:
                wrong.append(f'{os.path.relpath(path, REPO)} ({own}) imports {name}')
            if parts[0] in FOREIGN.get(own, ()):
                wrong.append(f'{os.path.relpath(path, REPO)} ({own}) imports {name}')
    assert not wrong, '\n'.join(wrong)


def test_the_core_opens_no_file():
    opened = []
    for path in glob.glob(os.path.join(REPO, PACKAGE, 'core', '*.py')):
        with open(path) as stream:
            tree = ast.parse(stream.read(), path)
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'open':
                opened.append(f'{os.path.relpath(path, REPO)}:{node.lineno}')
            if isinstance(node, ast.Attribute) and node.attr in ('isfile', 'exists', 'listdir',
                                                                 'scandir', 'stat'):
                opened.append(f'{os.path.relpath(path, REPO)}:{node.lineno} {node.attr}')
    assert not opened, opened
