"""Helpers that the tests import: paths, bounded spins, parameter overrides, a /clock driver."""

import os
import shlex
import signal
import subprocess
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
INSTALL = os.path.join(REPO, 'install', 'mobile_robot_kinematics')
LIB = os.path.join(INSTALL, 'lib', 'mobile_robot_kinematics')


def installed(name):
    """Return the path of an installed executable (what ``ros2 run`` would run)."""
    path = os.path.join(LIB, name)
    assert os.access(path, os.X_OK), f'{path} is not installed: run make build'
    return path


def start(executable, *ros_args):
    """Start an installed executable after sourcing the workspace, as a ros2 run terminal."""
    command = (f'source install/setup.bash && exec {installed(executable)} '
               + ' '.join(shlex.quote(arg) for arg in ros_args))
    return subprocess.Popen(['bash', '-c', command], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop(process, sig=signal.SIGINT, timeout=20.0):
    """Send ``sig``, wait, and return (exit code, stderr)."""
    process.send_signal(sig)
    try:
        _, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
        raise AssertionError(f'process did not exit on {sig!r}: {err}')
    return process.returncode, err


def spin_until(executor, predicate, timeout=10.0, step=0.01):
    """Spin ``executor`` until ``predicate()`` is true; return whether it became true in time."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=step)
    return bool(predicate())


def spin_for(executor, seconds, step=0.01):
    """Spin ``executor`` for ``seconds`` of wall time."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=min(step, max(0.0, deadline - time.monotonic())))


def publish_until(executor, pub, msg, predicate, timeout=5.0):
    """Publish ``msg`` until ``predicate()`` holds (discovery takes a moment)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pub.publish(msg)
        if spin_until(executor, predicate, timeout=0.05):
            return
    raise AssertionError(f'never happened: {predicate}')


def overrides(**params):
    """Return rclpy Parameter overrides from keyword arguments."""
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in params.items()]


class SimClock:
    """Publishes /clock from a test node, driving every sim-time node on the executor."""

    def __init__(self, node, executor, nodes):
        """Create the /clock publisher; ``nodes`` are the ones whose clocks must follow."""
        from rosgraph_msgs.msg import Clock
        self._clock_type = Clock
        self.pub = node.create_publisher(Clock, '/clock', 10)
        self.executor, self.nodes = executor, nodes

    def advance(self, seconds, timeout=5.0):
        """Publish ``seconds`` until every node's clock reads it, then run the due timers."""
        from rclpy.time import Time
        ns = int(round(seconds * 1e9))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.pub.publish(self._clock_type(clock=Time(nanoseconds=ns).to_msg()))
            if spin_until(self.executor, lambda: all(
                    n.get_clock().now().nanoseconds == ns for n in self.nodes), timeout=0.05):
                for _ in range(5):
                    self.executor.spin_once(timeout_sec=0.0)
                return
        raise AssertionError(f'clock never reached {seconds} s')


def kinds(events):
    """Return the kinds of a list of events, or of an Output's events."""
    return [event.kind for event in getattr(events, 'events', events)]


def call(probe, executor, name, srv_type=None, request=None, timeout=10.0, resend=None):
    """
    Call service ``name`` (std_srvs/Trigger unless given) from ``probe``; return the reply.

    ``resend``: for a request that may be repeated (a read), the seconds after which it is sent
    again: a reply can be lost while the server's side of a new client is still matching (a
    DDS race seen under load).
    """
    if srv_type is None:
        from std_srvs.srv import Trigger as srv_type
    client = probe.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=20.0), f'{name} never appeared'
    request = srv_type.Request() if request is None else request
    deadline = time.monotonic() + timeout
    futures = [client.call_async(request)]
    while not spin_until(executor, lambda: any(f.done() for f in futures),
                         timeout=min(resend or timeout, max(deadline - time.monotonic(), 0.0))):
        assert resend and time.monotonic() < deadline, f'{name} never answered'
        futures.append(client.call_async(request))
    return next(f for f in futures if f.done()).result()


def run_main(main, *args):
    """Run a tool's main(args) in-process; return its exit code."""
    import pytest
    with pytest.raises(SystemExit) as done:
        main(list(args))
    return done.value.code


def run_installed(executable, *args, timeout=60):
    """Run an installed executable after sourcing the workspace; return (code, out, err)."""
    command = f'source install/setup.bash && {installed(executable)} ' + ' '.join(args)
    done = subprocess.run(['bash', '-c', command], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout)
    return done.returncode, done.stdout, done.stderr


def occupancy_grid(cells, resolution, origin):
    """Return a nav_msgs/OccupancyGrid in frame map of int8 cells (row 0 at the bottom)."""
    from nav_msgs.msg import OccupancyGrid
    msg = OccupancyGrid()
    msg.header.frame_id = 'map'
    msg.info.resolution = resolution
    msg.info.height, msg.info.width = cells.shape
    msg.info.origin.position.x, msg.info.origin.position.y = origin
    msg.info.origin.orientation.w = 1.0
    msg.data = cells.ravel().tolist()
    return msg
