"""The ``main()`` of every node: spin, exit cleanly on Ctrl-C / SIGTERM, one line on bad input."""

import sys
import time

from mobile_robot_kinematics.parameters import ParameterError
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def make_executor(name, context=None):
    """Return the executor named by ``--executor`` (single_threaded or events)."""
    if name == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def _executor_choice(argv):
    """Take ``--executor NAME`` out of the non-ROS arguments; return (name, rest)."""
    rest, name = [], 'single_threaded'
    it = iter(argv)
    for arg in it:
        if arg == '--executor':
            name = next(it, '')
        elif arg.startswith('--executor='):
            name = arg.split('=', 1)[1]
        else:
            rest.append(arg)
    return name, rest


def _shut_down_soon(seconds=1.0):
    """Return True when rclpy's context is, or within ``seconds`` becomes, shut down."""
    deadline = time.monotonic() + seconds
    while rclpy.ok():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def run(node_class, executable, args=None):
    """Spin one node of ``node_class`` until shutdown; return the process exit code."""
    argv = sys.argv if args is None else args
    node = None
    code = 0
    try:
        rclpy.init(args=argv)
        user_args = rclpy.utilities.remove_ros_args(argv)[1:]
        executor_name, extra = _executor_choice(user_args)
        if executor_name not in ('single_threaded', 'events'):
            raise ParameterError(f'--executor: must be single_threaded or events '
                                 f'(got {executor_name!r})')
        if extra:
            raise ParameterError(f'unknown argument {extra[0]!r} (parameters go after '
                                 f'--ros-args -p NAME:=VALUE)')
        node = node_class()
        executor = make_executor(executor_name)
        executor.add_node(node)
        executor.spin()
    except ParameterError as error:
        print(f'{executable}: {error}', file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        code = 130 if node is None else 0
    except ExternalShutdownException:
        pass
    except RuntimeError:
        # A signal landing while the executor takes a message makes rclpy raise from inside
        # take_message, a moment before its handler shuts the context down. If the shutdown
        # follows, that was Ctrl-C / SIGTERM: a clean exit.
        if not _shut_down_soon():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
