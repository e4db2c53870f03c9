"""Our suite uses the kit it ships (isolation, private contexts, ``sim``) plus a few fixtures."""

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


KINDS = ('core', 'node', 'process')  # each test module declares one: pytestmark


def _declared(path):
    """Return the marker names a test module's ``pytestmark`` declares, read from its syntax."""
    import ast
    try:
        tree = ast.parse(path.read_text())
    except (OSError, SyntaxError):
        return set()
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, 'id', '') == 'pytestmark'
                                                for t in node.targets):
            names |= {n.attr for n in ast.walk(node.value) if isinstance(n, ast.Attribute)}
    return names


def _core_only(config):
    return (config.option.markexpr or '').strip() == 'core'


def pytest_ignore_collect(collection_path, config):
    """With -m core, do not even import a module of another kind (it may load rclpy)."""
    if _core_only(config) and collection_path.suffix == '.py' and \
            collection_path.name.startswith('test_'):
        return 'core' not in _declared(collection_path)
    return None


def pytest_collection_modifyitems(items):
    """Refuse a test whose module declares no kind, or more than one."""
    for item in items:
        kinds = {mark.name for mark in item.iter_markers()} & set(KINDS)
        if len(kinds) != 1:
            raise pytest.UsageError(f'{item.nodeid}: its module must declare one of '
                                    f"{', '.join(KINDS)} (pytestmark = pytest.mark.<kind>)")


def pytest_sessionfinish(session, exitstatus):
    """Fail a -m core session that loaded rclpy (so it made no node and no DDS participant)."""
    import sys
    if _core_only(session.config) and 'rclpy' in sys.modules:
        sys.stderr.write('pytest -m core loaded rclpy: a module declared core imports ROS\n')
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
