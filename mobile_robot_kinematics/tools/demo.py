"""
The demo: the lecture's simulation, then the closed loop as two real ROS 2 processes.

1. The lecture's run (simulate): x(t), y(t), psi(t) plots and the robot's animation.
2. The installed ``simulator`` and ``controller`` executables, started as two ``ros2 run``
   terminals would start them, track a figure8 over DDS on localhost while a recorder in this
   process subscribes to ``odom`` and ``controller/reference``. After one lap it prints the
   tracking summary and writes a plot (and, with --gif, an animation), then stops both.
3. A fleet in one simulator process tracking shifted figure-eights (``fleet_demo``).
4. A world (``world_demo``): six robots on the warehouse driving by their scans until they stop
   at each other, at racks or at a pillar; demo_output/world.png shows the map, the robots,
   their paths and one robot's scan as rays.
"""

import argparse
import math
import os
import signal
import subprocess
import sys
import time

from mobile_robot_kinematics.core.simulation import simulate
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.conversions import odometry_to_state
from mobile_robot_kinematics.ros.node_common import executable_path
from mobile_robot_kinematics.tools.drift_demo import drift_figure
from mobile_robot_kinematics.tools.fleet_demo import fleet_run
from mobile_robot_kinematics.tools.world_demo import nodes_run as world_run
import numpy as np

PACKAGE = 'mobile_robot_kinematics'
RETRY = 2.0  # s without an answer to ~/start before it is asked again


def lecture(output):
    """Run the lecture's simulation and write its CSV, plot and animation."""
    from mobile_robot_kinematics.tools.plotting import animate_run, plot_run
    from mobile_robot_kinematics.tools.simulate_cli import write_csv
    result = simulate((0.1, 0.05, 0.0), (0.0, 0.0, math.pi / 4), 0.1, 10.0)
    paths = [os.path.join(output, name) for name in
             ('lecture.csv', 'lecture.png', 'lecture.gif')]
    write_csv(result, paths[0])
    plot_run(result, paths[1], title="The lecture's run")
    animate_run(result, paths[2])
    x, y, psi = result.eta[-1]
    print(f"lecture's run (Euler, dt = 0.1 s, 10 s): x = {x:.8f} m, y = {y:.8f} m, "
          f'psi = {psi:.6f} rad')
    for path in paths:
        print(f'  wrote {path}')


class Recorder:
    """A node in this process recording odometry and the controller's reference."""

    def __init__(self, namespace=''):
        """Create the subscriptions in ``namespace``, on a private context and executor."""
        import rclpy
        from nav_msgs.msg import Odometry
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('demo_recorder', namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.odom, self.reference = [], []
        self.node.create_subscription(Odometry, 'odom', self._on_odom, 5000)
        self.reference_sub = self.node.create_subscription(
            Odometry, 'controller/reference', self._on_reference, 5000)

    @staticmethod
    def _sample(msg):
        eta, zeta = odometry_to_state(msg)
        stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        return (stamp, *eta, *zeta)

    def _on_odom(self, msg):
        self.odom.append(self._sample(msg))

    def _on_reference(self, msg):
        self.reference.append(self._sample(msg))

    def simulator_ready(self, timeout=30.0):
        """Spin until odometry arrives: the recorder must see the whole lap."""
        deadline = time.monotonic() + timeout
        while not self.odom and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return bool(self.odom)

    def close(self):
        """Destroy the node, the executor and the context."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


LOCKSTEP = (['-p', 'publish_clock:=true', '-p', 'lockstep:=true'],
            ['-p', 'use_sim_time:=true', '-p', 'trigger:=odometry', '-p', 'autostart:=false'])
REAL_TIME = ([], ['-p', 'autostart:=false'])


def start_nodes(dt, trajectory, period, holonomic, logs, simulator_ready, processes,
                mode=REAL_TIME, namespace='/'):
    """Start the simulator, then (once ``simulator_ready()``) the controller, into processes."""
    start = [float(c) for c in AnalyticTrajectory(trajectory, 1.0, period).sample(0.0)[0]]
    common = ['-r', f'__ns:={namespace}', '-p', f'dt:={dt!r}',
              '-p', f'holonomic:={str(holonomic).lower()}']
    sim_args = common + ['-p', f'initial_pose:=[{start[0]!r}, {start[1]!r}, {start[2]!r}]',
                         '-p', 'integration_method:=exact', *mode[0]]
    ctl_args = common + ['-p', f'trajectory:={trajectory}', '-p', f'period:={period!r}',
                         '-p', 'size:=1.0', *mode[1]]
    for name, args in (('simulator', sim_args), ('controller', ctl_args)):
        if name == 'controller' and not simulator_ready():
            raise RuntimeError('no odometry from the simulator in 30 s: is DDS discovery '
                               'blocked?')
        log = open(os.path.join(logs, f'{name}{namespace.replace("/", "_").rstrip("_")}.log'),
                   'w')
        processes.append(subprocess.Popen([executable_path(name), '--ros-args', *args],
                                          stdout=log, stderr=subprocess.STDOUT))
        print(f'  started {name} (pid {processes[-1].pid})', flush=True)


def start_bag(output):
    """Start the ``record`` executable on the simulator's topics into closed_loop_bag/."""
    import shutil
    bag = os.path.join(output, 'closed_loop_bag')
    shutil.rmtree(bag, ignore_errors=True)  # the demo's own output of an earlier run
    log = open(os.path.join(output, 'record.log'), 'w')
    # The topics by name: found by the simulator's node name, a simulator of an earlier run
    # lingering on the graph could hide the live one's for a while.
    process = subprocess.Popen([executable_path('record'), '--ros-args', '-p', f'output:={bag}',
                                '-p', 'topics:=[odom, cmd_vel, initialpose]'],
                               stdout=log, stderr=subprocess.STDOUT)
    print(f'  started record (pid {process.pid}): the lap as a rosbag2 bag in {bag}', flush=True)
    return process


def start_lap(recorder, executor, timeout=30.0):
    """Call the controller's ~/start once the recorder is subscribed to its reference."""
    from std_srvs.srv import Trigger
    client = recorder.node.create_client(Trigger, 'controller/start')
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not (
            recorder.reference_sub.get_publisher_count() and client.service_is_ready()):
        executor.spin_once(timeout_sec=0.05)
    if not client.service_is_ready():
        raise RuntimeError('the controller did not come up in 30 s: see controller.log')
    # The graph can show the service before the client's request writer has matched the
    # server's reader, and a request sent then is lost: ask again after a silence. (Were only
    # the answer lost, the second start restarts a lap that has just begun.)
    future, asked = None, 0.0
    while time.monotonic() < deadline and not (future and future.done()):
        if future is None or time.monotonic() > asked + RETRY:
            future, asked = client.call_async(Trigger.Request()), time.monotonic()
        executor.spin_once(timeout_sec=0.05)
    if not future.done():
        raise RuntimeError('the controller did not answer ~/start')


def stop_nodes(processes, timeout=10.0):
    """SIGINT each process, wait, and kill any that does not exit; return the exit codes."""
    for process in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    codes = []
    for process in processes:
        try:
            codes.append(process.wait(timeout=timeout))
        except subprocess.TimeoutExpired:
            process.kill()
            codes.append(process.wait())
    return codes


def tracking_errors(odom, reference):
    """Return (t, position error) of each odometry sample against the interpolated reference."""
    odom, reference = np.asarray(odom), np.asarray(reference)
    inside = (odom[:, 0] >= reference[0, 0]) & (odom[:, 0] <= reference[-1, 0])
    odom = odom[inside]
    x_d = np.interp(odom[:, 0], reference[:, 0], reference[:, 1])
    y_d = np.interp(odom[:, 0], reference[:, 0], reference[:, 2])
    return odom[:, 0] - reference[0, 0], np.hypot(odom[:, 1] - x_d, odom[:, 2] - y_d), odom


def plot_closed_loop(odom, reference, t, error, path, metadata=None):
    """Write the desired and actual paths and the position error over time."""
    from mobile_robot_kinematics.tools.plotting import plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    left.plot(reference[:, 1], reference[:, 2], 'k--', lw=1.5, label='desired')
    left.plot(odom[:, 1], odom[:, 2], 'C0', lw=1.0, label='actual (odom)')
    left.plot(odom[0, 1], odom[0, 2], 'go', label='start')
    left.set_aspect('equal', adjustable='datalim')
    left.set_xlabel('x [m]')
    left.set_ylabel('y [m]')
    left.grid(True)
    left.legend(loc='best')
    left.set_title('Desired vs actual path')
    right.plot(t, 1000.0 * error, 'C3')
    right.set_xlabel('t [s]')
    right.set_ylabel('position error [mm]')
    right.grid(True)
    right.set_title('Tracking error')
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata=metadata)
    plt.close(fig)


def closed_loop(output, gif, dt, trajectory, period, holonomic):
    """Run the two processes for one lap; print the summary, write the figures."""
    recorder = Recorder()
    executor = recorder.executor
    processes = []
    try:
        start_nodes(dt, trajectory, period, holonomic, output, recorder.simulator_ready,
                    processes)
        processes.append(start_bag(output))
        start_lap(recorder, executor)
        print(f'closed loop: simulator and controller started as two processes '
              f'(pids {processes[0].pid}, {processes[1].pid}), {trajectory}, period '
              f'{period:g} s, dt {dt:g} s, ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID", "0")}',
              flush=True)
        deadline = time.monotonic() + period + 60.0
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
            if any(p.poll() is not None for p in processes):
                raise RuntimeError('a node exited early: see the logs in ' + output)
            ref = recorder.reference
            if ref and recorder.odom and recorder.odom[-1][0] - ref[0][0] >= period + 0.2:
                break
        else:
            raise RuntimeError('no lap completed in time: is DDS discovery blocked?')
    finally:
        codes = stop_nodes(processes)
        recorder.close()
    reference = np.asarray(recorder.reference)
    reference = reference[reference[:, 0] - reference[0, 0] <= period]
    t, error, odom = tracking_errors(recorder.odom, reference)
    print(f'one lap tracked: {t[-1]:.2f} s, {len(t)} odometry samples; position error '
          f'RMS {1000 * math.sqrt(np.mean(error ** 2)):.3f} mm, max {1000 * error.max():.3f} '
          f'mm, final {1000 * error[-1]:.3f} mm, in {period:g} s of wall time (real time)')
    with open(os.path.join(output, 'controller.log')) as log:
        for line in log:
            if 'position error' in line:
                print('  controller says:', line.split(']: ', 1)[-1].strip())
    plot = os.path.join(output, 'closed_loop.png')
    plot_closed_loop(odom, reference, t, error, plot)
    print(f'  wrote {plot}')
    if gif:
        from mobile_robot_kinematics.tools.plotting import animate_run
        from mobile_robot_kinematics.core.simulation import SimulationResult
        run = SimulationResult(t, odom[:, 1:4], odom[:, 4:7], odom[:, 4:7], 'closed loop')
        path = os.path.join(output, 'closed_loop.gif')
        animate_run(run, path, reference=reference[:, 1:3])
        print(f'  wrote {path}')
    with open(os.path.join(output, 'record.log')) as log:
        print('  ' + ''.join(line for line in log if 'wrote' in line).strip())
    print(f'nodes stopped with exit codes {codes}')
    return 0 if all(code == 0 for code in codes) else 1


def lockstep_lap(output, dt, trajectory, period, holonomic):
    """Run the same lap in lock-step (the simulator owns the clock); print its wall time."""
    recorder = Recorder(namespace='/lockstep')
    executor = recorder.executor
    processes = []
    try:
        start_nodes(dt, trajectory, period, holonomic, output, recorder.simulator_ready,
                    processes, LOCKSTEP, '/lockstep')
        start_lap(recorder, executor)  # the clock stands until the controller answers
        deadline = time.monotonic() + 60.0
        first = end = None
        while time.monotonic() < deadline and end is None:
            executor.spin_once(timeout_sec=0.01)
            if recorder.reference and first is None:
                first = (time.monotonic(), recorder.reference[0][0])
            if first and recorder.odom[-1][0] >= first[1] + period:
                end = time.monotonic()
        if end is None:
            raise RuntimeError('no lock-step lap completed in 60 s: see the logs in ' + output)
    finally:
        codes = stop_nodes(processes)
        recorder.close()
    wall = end - first[0]
    reference = np.asarray(recorder.reference)
    t, error, _ = tracking_errors(recorder.odom, reference[reference[:, 0] - first[1] <= period])
    print(f'lock-step lap: {period:g} s simulated in {wall:.2f} s of wall time '
          f'({period / wall:.0f}x real time), {len(t)} odometry samples; position error RMS '
          f'{1000 * math.sqrt(np.mean(error ** 2)):.3f} mm, max {1000 * error.max():.3f} mm; '
          f'exit codes {codes}')
    return 0 if all(code == 0 for code in codes) else 1


class Terminated(Exception):
    """SIGTERM arrived: unwind, so the node processes are stopped on the way out."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None):
    """Run the demo; exit 0 when everything worked and no process is left behind."""
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.split('\n\n')[0])
    parser.add_argument('--output', default='demo_output', help='folder for the figures')
    parser.add_argument('--gif', action='store_true', help='also animate the closed loop')
    parser.add_argument('--trajectory', default='figure8',
                        choices=('line', 'circle', 'figure8', 'square'))
    parser.add_argument('--period', type=float, default=20.0, help='lap time in seconds')
    parser.add_argument('--dt', type=float, default=0.02, help='node period in seconds')
    parser.add_argument('--differential', action='store_true',
                        help='a differential drive (holonomic: false, lookahead law)')
    parser.add_argument('--skip-lecture', action='store_true',
                        help='no lecture run or drift figure')
    parser.add_argument('--skip-fleet', action='store_true', help='no fleet run')
    parser.add_argument('--skip-world', action='store_true', help='no world run')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.makedirs(args.output, exist_ok=True)
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        if not args.skip_lecture:
            lecture(args.output)
            drift_figure(args.output)
        code = closed_loop(args.output, args.gif, args.dt, args.trajectory, args.period,
                           not args.differential)
        code = code or lockstep_lap(args.output, args.dt, args.trajectory, args.period,
                                    not args.differential)
        if not args.skip_fleet:
            code = code or fleet_run(args.output, args.gif, executable_path, stop_nodes)
        if not args.skip_world:
            code = code or world_run(args.output, executable_path, stop_nodes)
    except (RuntimeError, FileNotFoundError) as error:
        print(f'demo: error: {error}', file=sys.stderr)
        code = 1
    except KeyboardInterrupt:
        code = 130
    except Terminated:
        code = 143
    sys.exit(code)


if __name__ == '__main__':
    main()
