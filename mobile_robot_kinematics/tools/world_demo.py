"""
The world demo: a fleet on the warehouse driving by its scans, stopping at each other and racks.

Six robots, each driven by the same rule a user's node would apply to its own scan: ahead at
``SPEED`` until a beam within +-``CONE`` rad of ahead reads under ``STOP`` metres, then stopped.
Two drive at each other, two into the ends of racks, one up to the pair that stopped and one to
a pillar. ``world_run`` steps it offline through the core World (as lock-step steps it: each
robot's command from the scan of the tick before), for ``make figures``; ``nodes_run`` runs the
installed simulator as a process with this module's driver as a node, for ``make demo``. Both
plot with ``plot_world``: the map, the robots, their paths and one robot's scan as rays.
"""

import functools
import math
import os
import subprocess
import time

import numpy as np

WORLD = 'package://mobile_robot_kinematics/worlds/warehouse.yaml'
NAMES = ['robot1', 'robot2', 'robot3', 'robot4', 'robot5', 'robot6']
STARTS = [(0.0, 3.0, 0.0), (5.0, 3.0, math.pi), (-1.0, 1.4, math.pi), (9.0, 4.4, 0.0),
          (2.5, -4.0, math.pi / 2), (4.5, 9.0, math.pi / 2)]
RADIUS = 0.25     # m, each robot's footprint
SPEED = 0.5       # m/s ahead
STOP = 0.6        # m: a beam ahead nearer than this stops the robot
CONE = 0.35       # rad either side of ahead
DT = 0.1          # s, the tick and the scan period
SECONDS = 20.0
SHOWN = 4         # the robot whose last scan is drawn as rays (robot5)
T0 = 100 * 10 ** 9
PARAMETERS = {'robot_names': NAMES, 'initial_poses': [c for pose in STARTS for c in pose],
              'robot_radius': RADIUS, 'dt': DT, 'scan_publish_dur': DT, 'cmd_timeout': 1.0}


def speed(ranges, angles):
    """Return the forward speed the rule gives for one scan: SPEED, or 0 with anything near."""
    ahead = np.abs(angles) <= CONE
    return 0.0 if float(np.min(ranges[ahead])) < STOP else SPEED


@functools.lru_cache(maxsize=2)
def world_run(seconds=SECONDS):
    """
    Step the fleet offline in the core World; return (grid, paths (N, K, 2), angles, scan).

    Deterministic, so computed once a process for each ``seconds`` (the arrays are shared).
    """
    from mobile_robot_kinematics.core.parameters import simulator_defaults
    from mobile_robot_kinematics.core.world import World
    from mobile_robot_kinematics.resources import load_prepared
    grid = load_prepared(WORLD)
    config = simulator_defaults(**{k: tuple(v) if isinstance(v, list) else v
                                   for k, v in PARAMETERS.items()})
    world = World(config, None, T0)
    reply = world.load_world(grid, clear=False)
    if not reply.ok:
        raise RuntimeError(reply.message)
    plant, step = world.base.plant, int(round(DT * 1e9))
    paths, scan, angles = [], None, None
    for k in range(int(round(seconds / DT)) + 1):
        t = T0 + k * step
        tick = world.tick(t)
        paths.append(plant.eta[:, :2].copy())
        for group, ranges in tick.scans:
            angles = group.scanner.beams
            for row in range(len(group.entities)):
                plant.command(row, (speed(ranges[row], angles), 0.0, 0.0), t)
            scan = ranges[SHOWN].copy()
    return grid, np.stack(paths, axis=1), np.asarray(angles), scan


def plot_world(grid, paths, angles, scan, path, title, metadata=None):
    """Write the map, each robot (disc, heading) and its path, and one robot's scan as rays."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    x0, y0, _ = grid.origin
    extent = (x0, x0 + grid.width * grid.resolution, y0, y0 + grid.height * grid.resolution)
    fig, ax = plt.subplots(figsize=(10, 7.5))
    ax.imshow(np.where(grid.data >= 65, 0.0, 1.0), cmap='gray', origin='lower', extent=extent,
              vmin=0.0, vmax=1.0, interpolation='nearest')
    for i, track in enumerate(paths):
        ax.plot(track[:, 0], track[:, 1], color=f'C{i}', lw=1.5, label=NAMES[i])
        ax.add_patch(plt.Circle(track[-1], RADIUS, color=f'C{i}', alpha=0.8))
    end = paths[SHOWN][-1]
    heading = STARTS[SHOWN][2]
    finite = np.isfinite(scan)
    reach = np.where(finite, scan, 30.0)
    for a, r, hit in zip(angles[::4], reach[::4], finite[::4]):
        ax.plot([end[0], end[0] + r * math.cos(heading + a)],
                [end[1], end[1] + r * math.sin(heading + a)], color='C3' if hit else 'C7',
                lw=0.4, alpha=0.6)
    ax.set_xlim(-6.0, 15.0)
    ax.set_ylim(-6.0, 17.0)
    ax.set_aspect('equal')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.legend(loc='lower left', fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata=metadata)
    plt.close(fig)


class Driver:
    """The rule as a node: each robot's scan in, its cmd_vel out (what a user would write)."""

    def __init__(self, context):
        """Subscribe every robot's scan and odometry; publish its cmd_vel."""
        import rclpy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import LaserScan
        self.node = rclpy.create_node('world_demo_driver', context=context)
        self.twist = Twist
        self.paths = {name: [] for name in NAMES}
        self.scans = {}
        self._pubs = {name: self.node.create_publisher(Twist, f'/{name}/cmd_vel', 10)
                      for name in NAMES}
        for name in NAMES:
            self.node.create_subscription(LaserScan, f'/{name}/scan', lambda msg, name=name:
                                          self._on_scan(name, msg), qos_profile_sensor_data)
            self.node.create_subscription(Odometry, f'/{name}/odom', lambda msg, name=name:
                                          self.paths[name].append(
                                              (msg.pose.pose.position.x,
                                               msg.pose.pose.position.y)), 10)

    def _on_scan(self, name, msg):
        ranges = np.asarray(msg.ranges, dtype=float)
        angles = msg.angle_min + msg.angle_increment * np.arange(len(ranges))
        self.scans[name] = (angles, ranges)
        command = self.twist()
        command.linear.x = speed(ranges, angles)
        self._pubs[name].publish(command)


def nodes_run(output, executable_path, stop_nodes, seconds=SECONDS):
    """Run the simulator process on the warehouse with the driver; write world.png; 0 if clean."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    params = ['-p', f'world:={WORLD}', '-p', 'tf_layout:=namespaced',
              '-p', 'robot_names:=[' + ','.join(NAMES) + ']',
              '-p', 'initial_poses:=[' + ','.join(repr(float(c)) for c in
                                                  PARAMETERS['initial_poses']) + ']']
    params += [a for key in ('robot_radius', 'dt', 'scan_publish_dur', 'cmd_timeout')
               for a in ('-p', f'{key}:={PARAMETERS[key]!r}')]
    log = os.path.join(output, 'world_simulator.log')
    context = rclpy.Context()
    context.init()
    driver, processes = Driver(context), []
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(driver.node)
    try:
        with open(log, 'w') as stream:
            processes.append(subprocess.Popen(
                [executable_path('simulator'), '--ros-args', '-r', '__ns:=/', *params],
                stdout=stream, stderr=subprocess.STDOUT))
        deadline = time.monotonic() + 30.0
        while len(driver.scans) < len(NAMES):
            if time.monotonic() > deadline:
                raise RuntimeError('the world demo: no scans from every robot in 30 s: see '
                                   + log)
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        codes = stop_nodes(processes)
        executor.shutdown()
        driver.node.destroy_node()
        context.try_shutdown()
    from mobile_robot_kinematics.resources import load
    paths = [np.array(driver.paths[name]) for name in NAMES]
    angles, scan = driver.scans[NAMES[SHOWN]]
    figure = os.path.join(output, 'world.png')
    stopped = sum(1 for p in paths if len(p) > 1 and np.hypot(*(p[-1] - p[-2])) < 1e-9)
    plot_world(load(WORLD), paths, angles, scan, figure,
               f'{len(NAMES)} robots on the warehouse, one simulator process, driven by their '
               f'scans for {seconds:g} s of wall time: {stopped} stopped at a rack, a pillar or '
               f"each other; rays: {NAMES[SHOWN]}'s last scan")
    print(f'world: {len(NAMES)} robots driving by their scans on the warehouse, {stopped} '
          f'stopped; wrote {figure}', flush=True)
    return 0 if all(code == 0 for code in codes) else 1
