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


ROS_FIXTURES = {'ros_context', 'context', 'executor', 'make_node', 'probe', 'sim'}
PROCESS_CALLS = ('start(', 'subprocess', 'run_installed(', 'installed(', 'process_lap(')


def pytest_collection_modifyitems(items):
    """Mark each test core (no rclpy), node (in-process nodes) or process (subprocesses)."""
    import inspect
    for item in items:
        try:
            source = inspect.getsource(item.function)
        except (OSError, TypeError):
            source = ''
        if any(call in source for call in PROCESS_CALLS):
            item.add_marker(pytest.mark.process)
        elif ROS_FIXTURES & set(item.fixturenames) or 'rclpy' in source or 'Context(' in source:
            item.add_marker(pytest.mark.node)
        else:
            item.add_marker(pytest.mark.core)
