"""No object reaches into another's underscore members: the nodes, their adapters and the kit."""

import ast
import os

from helpers import REPO


PACKAGE = os.path.join(REPO, 'mobile_robot_kinematics')
MODULES = sorted([os.path.join(PACKAGE, 'ros', name) for name in
                  os.listdir(os.path.join(PACKAGE, 'ros')) if name.endswith('.py')]
                 + [os.path.join(PACKAGE, 'testing.py')])
ALLOWED = {('os', '_exit')}  # the standard library's documented exit without clean-up


def foreign_underscores(path):
    """Return 'file:line obj._member' for each underscore member read or written off self/cls."""
    with open(path) as stream:
        tree = ast.parse(stream.read(), path)
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute) or not node.attr.startswith('_') or \
                node.attr.startswith('__'):
            continue
        owner = node.value.id if isinstance(node.value, ast.Name) else None
        if owner in ('self', 'cls') or (owner, node.attr) in ALLOWED:
            continue
        found.append(f'{os.path.relpath(path, REPO)}:{node.lineno} '
                     f'{ast.unparse(node.value)}.{node.attr}')
    return found


def test_no_module_reads_another_objects_underscore_members():
    """Walk the syntax of ros/ and testing.py: every obj._member is on self or cls."""
    assert len(MODULES) >= 15
    found = [hit for path in MODULES for hit in foreign_underscores(path)]
    assert not found, 'underscore members of other objects:\n' + '\n'.join(found)


def test_the_walk_finds_what_it_forbids(tmp_path):
    """The check names a foreign access and passes self's own."""
    sample = tmp_path / 'sample.py'
    sample.write_text('class A:\n    def f(self, other):\n        self._x = other._y\n')
    assert foreign_underscores(str(sample)) == [f'{os.path.relpath(sample, REPO)}:3 other._y']
