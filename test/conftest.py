"""Test isolation: loopback-only discovery, a DDS domain per run, private Contexts."""

import fcntl
import os
import random

from helpers import overrides
import pytest

_LOCKS = []


def _reserve_domain():
    """Hold a lock on one of the domains 1..100 so that concurrent runs never share one."""
    domains = list(range(1, 101))
    random.shuffle(domains)
    for domain in domains:
        stream = open(f'/tmp/mobile_robot_kinematics-ros-domain-{domain}.lock', 'w')
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            stream.close()
            continue
        _LOCKS.append(stream)
        return domain
    raise RuntimeError('all ROS domains 1..100 are taken by other test runs')


# Set before any test imports rclpy, and inherited by every subprocess a test starts.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(_reserve_domain())
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')


@pytest.fixture(autouse=True)
def _no_default_context():
    """Fail a test that initialised rclpy's default (global) context instead of its own."""
    yield
    import sys
    if 'rclpy' in sys.modules:
        import rclpy.utilities
        default = rclpy.utilities.get_default_context()
        if default.ok():
            default.try_shutdown()
            pytest.fail('a test used the default rclpy context; give nodes a private Context')


@pytest.fixture
def context():
    """Return a private, initialised rclpy Context, shut down after the test."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    yield ctx
    ctx.try_shutdown()


@pytest.fixture
def executor(context):
    """
    Return an executor on the private context; its nodes are destroyed after.

    SingleThreadedExecutor, or rclpy's EventsExecutor with MRK_TEST_EXECUTOR=events.
    """
    from mobile_robot_kinematics.node_main import make_executor
    ex = make_executor(os.environ.get('MRK_TEST_EXECUTOR', 'single_threaded'), context=context)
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
