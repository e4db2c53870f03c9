"""The ``main()`` of every node: spin, exit cleanly on Ctrl-C / SIGTERM, one line on bad input."""

import os
import signal
import sys
import threading
import time

from mobile_robot_kinematics.ros.parameters import ParameterError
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
    rest, name = [], None
    it = iter(argv)
    for arg in it:
        if arg == '--executor':
            name = next(it, '')
        elif arg.startswith('--executor='):
            name = arg.split('=', 1)[1]
        else:
            rest.append(arg)
    return name, rest


_stopping = []
_initialised = []


def _on_signal(signum, frame):
    """
    Stop on the first SIGINT / SIGTERM and ignore the rest.

    ``ros2 launch`` forwards a SIGINT on top of the terminal's own: a second KeyboardInterrupt
    raised inside ``destroy_node`` would end the process with a traceback. Once rclpy is
    initialised its own handler (which runs first) shuts the context down and the spin returns
    at a safe point; an exception raised here then could land inside rclpy's locks.
    """
    if _stopping:
        return
    _stopping.append(signum)
    _ignore_signals()
    if not _initialised:  # still starting up: no rclpy handler, so unwind from here
        raise KeyboardInterrupt


def _ignore(signum, frame):
    """Take a signal and do nothing (a Python handler, so a pending one finds a handler)."""


def _ignore_signals(handler=_ignore):
    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


def spin(executor, context, done=lambda: False):
    """
    Spin until the context shuts down, a signal came or ``done()`` (a node asked to quit).

    ``EventsExecutor.spin()`` in the Jazzy wheels never runs timers; ``spin_once`` with a
    timeout, in a loop, does, for either executor.
    """
    while context.ok() and not _stopping and not done():
        executor.spin_once(timeout_sec=0.1)


def _exit_if_stuck(code, seconds=5.0):
    """Make sure the process ends even if the clean-up below hangs (one line, then exit)."""
    def expire():
        print(f'shutdown took over {seconds:g} s: exiting', file=sys.stderr, flush=True)
        os._exit(code)
    timer = threading.Timer(seconds, expire)
    timer.daemon = True
    timer.start()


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
    node = executor = None
    code = 0
    # Ours first: rclpy's handlers, installed by init, chain to it.
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    try:
        try:
            rclpy.init(args=argv)
        except RuntimeError as error:  # rcl could not parse the ROS arguments (-p x:=)
            raise ParameterError('bad ROS arguments after --ros-args: '
                                 + str(error).splitlines()[0]) from None
        _initialised.append(True)
        user_args = rclpy.utilities.remove_ros_args(argv)[1:]
        executor_name, extra = _executor_choice(user_args)
        if executor_name not in (None, 'single_threaded', 'events'):
            raise ParameterError(f'--executor: must be single_threaded or events '
                                 f'(got {executor_name!r})')
        if extra:
            raise ParameterError(f'unknown argument {extra[0]!r} (parameters go after '
                                 f'--ros-args -p NAME:=VALUE)')
        allowed = getattr(node_class, 'executors', ('single_threaded', 'events'))
        if executor_name not in (None,) + allowed:
            raise ParameterError(f'--executor {executor_name}: this node runs on '
                                 + ' or '.join(allowed))
        node = node_class()
        # Each node names its default executor (measured: bench/RESULTS.md, sections 3, 7).
        executor = make_executor(executor_name or getattr(node, 'executor_name',
                                                          'single_threaded'))
        executor.add_node(node)
        spin(executor, node.context, lambda: getattr(node, 'quit_requested', False))
        code = getattr(node, 'exit_code', 0)  # a node that stopped itself on bad input
    except ParameterError as error:
        print(f'{executable}: {error}', file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RuntimeError, ValueError):
        # A signal landing while the executor takes a message makes rclpy raise from inside
        # take_message, a moment before its handler shuts the context down; one landing while
        # the node is made makes rclpy's ActionServer raise ValueError (context invalid). If
        # the shutdown follows, that was Ctrl-C / SIGTERM: a clean exit.
        if not _shut_down_soon():
            raise
    finally:
        _ignore_signals()
        _exit_if_stuck(code)
        if executor is not None:  # now, not when collected after rclpy's shutdown
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        # While the interpreter exits it resets Python's handlers to SIG_DFL, and a signal
        # then (to any thread) would kill the process; ignored ones it leaves alone.
        _ignore_signals(signal.SIG_IGN)
    return code
