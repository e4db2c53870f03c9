"""
The demo's fleet run: 100 robots on a grid tracking figure-eights, in two processes.

One simulator process (robot_count 100, formation_spacing 3 m) and one controller process for
all of them; a recorder in this process hears every robot's odometry. Writes fleet.png (every
path over its reference, the fleet summary) and, with --gif, fleet.gif.
"""

import os
import subprocess
import time

from mobile_robot_kinematics.core.specs import grid_poses
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
import numpy as np

COUNT, SPACING, DT, PERIOD = 100, 3.0, 0.05, 10.0


def _record(count, deadline, controller_log):
    """Hear robot_i/odom for every robot until the controller's summary; return paths, line."""
    import rclpy
    from mobile_robot_kinematics.ros.cdr import odometry_from_cdr
    from mobile_robot_kinematics.ros.node_main import make_executor
    from nav_msgs.msg import Odometry
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node('fleet_recorder', context=context)
    executor = make_executor('events', context)
    executor.add_node(node)
    paths = [[] for _ in range(count)]
    for i in range(count):  # raw: a hundred Odometry objects a tick would load the lap it watches
        node.create_subscription(Odometry, f'/robot_{i}/odom', lambda data, i=i: paths[i].append(
            odometry_from_cdr(data)[0][:2]), 100, raw=True)
    summary = ''
    try:
        while time.monotonic() < deadline and not summary:
            executor.spin_once(timeout_sec=0.1)
            with open(controller_log) as log:
                summary = next((line for line in log if 'finished:' in line), '')
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return [np.array(p).reshape(-1, 2) for p in paths], summary.split(']: ', 1)[-1].strip()


def fleet_run(output, gif, executable_path, stop_nodes, count=COUNT, period=PERIOD):
    """Run the fleet for one lap; print the summary and write the figures; return 0 if clean."""
    common = ['--ros-args', '-r', '__ns:=/', '-p', f'robot_count:={count}', '-p',
              f'formation_spacing:={SPACING!r}', '-p', f'dt:={DT!r}']
    logs = [os.path.join(output, f'fleet_{name}.log') for name in ('simulator', 'controller')]
    processes = []
    try:
        for name, extra, log in (('simulator', ['-p', 'publish_tf:=false', '-p',
                                                'integration_method:=exact'], logs[0]),
                                 # The start waits until every robot acknowledged a command.
                                 ('controller', ['-p', f'period:={period!r}'], logs[1])):
            with open(log, 'w') as stream:
                processes.append(subprocess.Popen([executable_path(name), *common, *extra],
                                                  stdout=stream, stderr=subprocess.STDOUT))
        paths, summary = _record(count, time.monotonic() + period + 60.0, logs[1])
    finally:
        codes = stop_nodes(processes)
    if not summary:
        raise RuntimeError('the fleet did not finish its lap in time: see ' + logs[1])
    print(f'fleet: {count} robots in one simulator process, one controller process: '
          f'{summary}', flush=True)
    figure = os.path.join(output, 'fleet.png')
    plot_fleet(paths, summary, figure, period)
    print(f'  wrote {figure}')
    if gif:
        path = os.path.join(output, 'fleet.gif')
        animate_fleet(paths, path)
        print(f'  wrote {path}')
    return 0 if all(code == 0 for code in codes) else 1


def _references(count, period):
    curve, _ = AnalyticTrajectory('figure8', 1.0, period).sample(np.linspace(0, period, 400))
    return [curve[:, :2] - curve[0, :2] + start[:2] for start in grid_poses(count, SPACING)]


def plot_fleet(paths, summary, path, period=PERIOD, metadata=None, how='two processes'):
    """Write every robot's path over its shifted figure-eight, and the summary as the title."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 9))
    for reference, odom in zip(_references(len(paths), period), paths):
        ax.plot(reference[:, 0], reference[:, 1], 'k--', lw=0.6)
        ax.plot(odom[:, 0], odom[:, 1], 'C0', lw=1.0)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.grid(True, lw=0.3)
    ax.set_title(f'{len(paths)} robots, {how} (dashed: reference)\n'
                 + summary.replace('; ', ';\n', 1), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata=metadata)
    plt.close(fig)


def animate_fleet(paths, path, frames=60):
    """Write a GIF of the fleet: every robot a dot with its trail."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.animation import FuncAnimation, PillowWriter
    import matplotlib.pyplot as plt
    length = min(len(p) for p in paths)
    fig, ax = plt.subplots(figsize=(7, 7))
    every = np.concatenate(paths)
    ax.set_xlim(every[:, 0].min() - 1, every[:, 0].max() + 1)
    ax.set_ylim(every[:, 1].min() - 1, every[:, 1].max() + 1)
    ax.set_aspect('equal')
    trails = [ax.plot([], [], 'C0', lw=0.8)[0] for _ in paths]
    dots = ax.plot([], [], 'C3o', ms=3)[0]

    def draw(frame):
        k = max(1, int(frame / (frames - 1) * (length - 1)))
        for trail, odom in zip(trails, paths):
            trail.set_data(odom[:k, 0], odom[:k, 1])
        dots.set_data([p[k - 1, 0] for p in paths], [p[k - 1, 1] for p in paths])
        return trails + [dots]
    FuncAnimation(fig, draw, frames=frames).save(path, writer=PillowWriter(fps=10))
    plt.close(fig)
