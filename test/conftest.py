"""Our suite uses the kit it ships (isolation, private contexts, ``sim``) plus a few fixtures."""

import os
import random

from helpers import overrides
import pytest

pytest_plugins = ['mobile_robot_kinematics.testing']


@pytest.fixture
def context(ros_context):
    """Return the test's private, initialised rclpy Context (the kit's ``ros_context``)."""
    return ros_context


@pytest.fixture
def executor(context, request):
    """Return the executor chosen by --mrk-executor on the private context, emptied after."""
    from mobile_robot_kinematics.ros.node_main import make_executor
    ex = make_executor(request.config.getoption('--mrk-executor'), context=context)
    yield ex
    for node in list(ex.get_nodes()):
        ex.remove_node(node)
        node.destroy_node()
    ex.shutdown()


@pytest.fixture
def make_node(context, executor):
    """Return a factory that makes a node of a class with parameters, spun by ``executor``."""
    def make(node_class, namespace=None, **params):
        kwargs = {'context': context, 'parameter_overrides': overrides(**params)}
        if namespace:
            kwargs['namespace'] = namespace
        node = node_class(**kwargs)
        executor.add_node(node)
        return node
    return make


@pytest.fixture
def probe(context, executor):
    """Return a plain test node on the executor, for publishing and subscribing."""
    import rclpy
    node = rclpy.create_node(f'probe_{random.randint(0, 1 << 30)}', context=context)
    executor.add_node(node)
    return node


KINDS = ('core', 'node', 'process')
# A test's kind is its folder's: core (no rclpy: the core, resources, the tools' logic, the
# linters), node (rclpy nodes in the test's process) or process (the installed executables).
FOLDERS = {'core': 'core', 'resources': 'core', 'lint': 'core', 'ros': 'node',
           'process': 'process', 'robustness': 'process'}
HERE = os.path.dirname(os.path.abspath(__file__))


def kind_of(path):
    """Return the kind of a test file by its folder under test/, or None outside them."""
    relative = os.path.relpath(os.path.abspath(str(path)), HERE).split(os.sep)
    return FOLDERS.get(relative[0]) if len(relative) > 1 else None


def _core_only(config):
    return (config.option.markexpr or '').strip() == 'core'


def pytest_ignore_collect(collection_path, config):
    """With -m core, do not even import a module of another folder (it may load rclpy)."""
    if _core_only(config) and collection_path.suffix == '.py' and \
            collection_path.name.startswith('test_'):
        return kind_of(collection_path) != 'core'
    return None


def pytest_collection_modifyitems(items):
    """Mark each test by its folder; refuse one outside them that declares no kind, or two."""
    for item in items:
        kind = kind_of(item.path)
        if kind is not None:
            item.add_marker(kind)
        kinds = {mark.name for mark in item.iter_markers()} & set(KINDS)
        if len(kinds) != 1:
            raise pytest.UsageError(f'{item.nodeid}: a test lives in a folder of test/ '
                                    f"({', '.join(FOLDERS)}) or its module declares one of "
                                    f"{', '.join(KINDS)} (pytestmark = pytest.mark.<kind>)")


def pytest_sessionfinish(session, exitstatus):
    """Fail a -m core session that loaded rclpy (so it made no node and no DDS participant)."""
    import sys
    if _core_only(session.config) and 'rclpy' in sys.modules:
        sys.stderr.write('pytest -m core loaded rclpy: a test of a core folder imports ROS\n')
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
