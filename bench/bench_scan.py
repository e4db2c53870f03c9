"""
Benchmark 12: worlds with walls (maps, scans, contacts).

12a: the cast alone (rays per second for 1000 robots x 241 beams on the warehouse), by the C
kernel beside the numpy path, and the contact check of a 1000-robot tick.
12b: 100 robots scanning at 10 Hz on the warehouse in real time, beside the same fleet without
scans. 12c: one robot on the room beside nav2_loopback_sim 1.3.x doing the same (only where the
peer is built: LOOPBACK_SIM_ENV names the env.sh of ../shared/realclients' peers).
"""

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

from common import ros_environment, table

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
WORLDS = os.path.join(REPO, 'worlds')


def _grid(name):
    from mobile_robot_kinematics.resources import load
    return load(os.path.join(WORLDS, name + '.yaml'))


def free_poses(grid, count, radius=0.3, seed=1):
    """Return ``count`` seeded random poses (N, 3), discs clear of the walls and each other."""
    import numpy as np
    from mobile_robot_kinematics.core.contacts import grid_overlaps
    rng = np.random.default_rng(seed)
    x0, y0, _ = grid.origin
    width, height = grid.width * grid.resolution, grid.height * grid.resolution
    poses = np.zeros((0, 3))
    while len(poses) < count:
        x, y = x0 + rng.uniform(0, width, 4 * count), y0 + rng.uniform(0, height, 4 * count)
        ok = ~grid_overlaps(grid, x, y, np.full(x.size, radius))
        for a, b in zip(x[ok], y[ok]):
            if len(poses) == count:
                break
            if not len(poses) or np.min(np.hypot(poses[:, 0] - a, poses[:, 1] - b)) > 2 * radius:
                poses = np.vstack([poses, (a, b, rng.uniform(-math.pi, math.pi))])
    return poses


def cast_rows(robots=1000, repeats=5):
    """12a: rays per second of the whole scan path by either kernel, and the contact check."""
    import numpy as np
    from mobile_robot_kinematics.core import contacts
    from mobile_robot_kinematics.core.scan import beam_angles, cast_bodies, cast_grid, KERNEL
    assert KERNEL == 'c', 'the C kernel of the scan cast is not built'
    grid = _grid('warehouse')
    grid.clearance()  # once per map, at load
    poses = free_poses(grid, robots)
    beams = beam_angles(-math.pi, math.pi, 0.0261)
    radius = np.full(robots, 0.22)
    walls = {'c': [], 'numpy': []}
    both = {'c': [], 'numpy': []}
    for _ in range(repeats):
        for kernel in ('c', 'numpy'):  # alternated
            start = time.process_time()
            ranges = cast_grid(grid, poses[:, 0], poses[:, 1], (poses[:, 2], beams), 30.0,
                               kernel=kernel)
            walls[kernel].append(time.process_time() - start)
            start = time.process_time()
            ranges = cast_grid(grid, poses[:, 0], poses[:, 1], (poses[:, 2], beams), 30.0,
                               kernel=kernel)
            cast_bodies(poses[:, 0], poses[:, 1], poses[:, 2], beams, ranges, 30.0, poses[:, 0],
                        poses[:, 1], radius, np.arange(robots), kernel=kernel)
            both[kernel].append(time.process_time() - start)
    rays = robots * beams.size
    step = poses.copy()
    step[:, 0] += 0.05 * np.cos(poses[:, 2])  # one tick at 0.5 m/s, dt 0.1
    step[:, 1] += 0.05 * np.sin(poses[:, 2])
    checks = []
    for _ in range(repeats):
        start = time.process_time()
        contacts.cut(grid, poses, step, radius, (step[:, 0], step[:, 1], radius))
        checks.append(time.process_time() - start)

    def row(what, times, baseline=None):
        median = statistics.median(times)
        ratio = '' if baseline is None else f'**{statistics.median(baseline) / median:.1f}x**'
        return [what, f'{1e3 * median:.1f}', f'{rays / median / 1e6:.2f}',
                f'{rays / min(times) / 1e6:.2f}', ratio]
    what = f'{robots} robots x {beams.size} beams'
    rows = [row(f'{what}, walls only (cast_grid), C kernel', walls['c'], walls['numpy']),
            row(f'{what}, walls only, numpy path (the baseline)', walls['numpy']),
            row(f'{what}, walls and the other robots (the scan path), C kernel', both['c'],
                both['numpy']),
            row(f'{what}, walls and the other robots, numpy path (the baseline)',
                both['numpy']),
            [f'contact check of one tick, {robots} robots (walls and robots)',
             f'{1e3 * statistics.median(checks):.1f}', '', '', '']]
    return table(['what (warehouse, range_max 30 m, one core, CPU time; kernels alternated)',
                  'median [ms]', 'M rays/s (median)', 'M rays/s (best)', 'C / numpy speed'],
                 rows)


def _proc_cpu(pid):
    with open(f'/proc/{pid}/stat') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _start_simulator(env, params, setup='source install/setup.bash && '):
    """Start the installed simulator with ``params`` after ``setup``; its stderr piped."""
    args = ['--ros-args'] + [a for key, value in params.items()
                             for a in ('-p', f'{key}:={value}')]
    command = setup + 'exec install/mobile_robot_kinematics/lib/' \
        f'mobile_robot_kinematics/simulator {" ".join(args)}'
    return subprocess.Popen(['bash', '-c', command], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def fleet_scan_run(scan, seconds=20.0, robots=100):
    """Run 100 robots on the warehouse for ``seconds``; return what a subscriber saw."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    env = ros_environment()
    env['ROS_DOMAIN_ID'] = str(os.getpid() % 90 + 5)
    process = _start_simulator(env, {
        'robot_count': robots, 'world': os.path.join(WORLDS, 'warehouse.yaml'),
        'publish_clock': 'true', 'dt': 0.1, 'scan': 'true' if scan else 'false',
        'scan_publish_dur': 0.1, 'simulation_services': 'false'})
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('bench_scans', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    ticks, scans, late = [], [0], [0]
    last_clock = [None]

    def on_clock(msg):
        last_clock[0] = msg.clock.sec * 10 ** 9 + msg.clock.nanosec
        ticks.append(last_clock[0])

    def on_scan(msg):
        scans[0] += 1
        stamp = msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec
        if stamp % 100_000_000:
            late[0] += 1
    node.create_subscription(Clock, '/clock', on_clock, 100)
    for i in range(robots):
        node.create_subscription(LaserScan, f'robot_{i}/scan', on_scan, qos_profile_sensor_data)
    try:
        deadline = time.monotonic() + 60.0
        while not ticks and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        del ticks[:]
        scans[0] = late[0] = 0
        cpu0, wall0 = _proc_cpu(process.pid), time.monotonic()
        end = wall0 + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        cpu = (_proc_cpu(process.pid) - cpu0) / (time.monotonic() - wall0)
    finally:
        process.terminate()
        process.wait(timeout=30)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    span = (ticks[-1] - ticks[0]) / 1e9 if len(ticks) > 1 else 0.0
    return {'ticks': len(ticks), 'expected': int(round(seconds / 0.1)), 'sim_s': span,
            'scans': scans[0], 'off_tick': late[0], 'cpu': cpu}


def fleet_rows(repeats=2, seconds=20.0):
    """12b: 100 robots scanning at 10 Hz beside the same fleet without scans, alternately."""
    runs = {True: [], False: []}
    for _ in range(repeats):
        for scan in (True, False):
            runs[scan].append(fleet_scan_run(scan, seconds))
            print(f'  scan {scan}: {runs[scan][-1]}', file=sys.stderr)
    rows = []
    for scan in (True, False):
        best = runs[scan]
        cpu = statistics.median(r['cpu'] for r in best)
        r = best[-1]
        rows.append(['100 robots, 241-beam scans at 10 Hz' if scan else 'the same fleet, scan '
                     'false (baseline)', f"{r['ticks']} / {r['expected']}",
                     f"{r['scans']} / {100 * r['expected'] if scan else 0}" if scan else '-',
                     str(r['off_tick']) if scan else '-', f'{100 * cpu:.1f}'])
    ratio = (statistics.median(r['cpu'] for r in runs[True])
             / statistics.median(r['cpu'] for r in runs[False]))
    rows.append(['CPU ratio, with scans / without', '', '', '', f'**{ratio:.2f}**'])
    return table(['warehouse, dt 0.1 s, /clock at real time, a subscriber to every scan',
                  '/clock ticks seen / expected (20 s)', 'scans received / expected',
                  'scans not stamped on a tick', 'simulator CPU [% of a core]'], rows)


def main():
    """Print the tables."""
    print(cast_rows())
    print(fleet_rows())
    print(peer_rows())


if __name__ == '__main__':
    if sys.argv[1:2] == ['fleet']:
        print(json.dumps(fleet_scan_run(sys.argv[2] == 'true')))
    else:
        main()


PEER = 'peers/ws/install/nav2_loopback_sim/lib/nav2_loopback_sim/loopback_simulator'


def _peer_run(env_sh, ours, seconds):
    """Run one simulator (ours or the peer) on the room with the helper; return its figures."""
    world = os.path.join(WORLDS, 'room.yaml')
    domain = str(os.getpid() % 80 + 11)
    setup = f'set +u; . {env_sh}; . install/local_setup.bash; set -u; ' \
        f'export ROS_DOMAIN_ID={domain} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; '
    scan = ('-p scan_publish_dur:=0.1 -p scan_angle_increment:=0.0261 -p scan_range_max:=30.0 '
            '-p scan_angle_min:=-3.141592653589793 -p scan_angle_max:=3.141592653589793')
    if ours:
        command = (setup + 'exec install/mobile_robot_kinematics/lib/mobile_robot_kinematics/'
                   f'simulator --ros-args -p world:={world} -p dt:=0.02 -p publish_clock:=true '
                   f'-p base_frame_id:=base_footprint -p simulation_services:=false {scan}')
    else:
        peer = os.path.join(os.path.dirname(os.path.dirname(env_sh)), PEER)
        command = setup + f'exec {peer} --ros-args -p update_duration:=0.02 {scan}'
    simulator = subprocess.Popen(['bash', '-c', command], cwd=REPO, stdout=subprocess.DEVNULL,
                                 stderr=open('/tmp/peer_sim.err', 'w'))
    grid = _grid('room')
    served = os.path.join(tempfile.mkdtemp(), 'room.json')
    with open(served, 'w') as stream:
        json.dump({'resolution': grid.resolution, 'width': grid.width, 'height': grid.height,
                   'origin': list(grid.origin), 'data': grid.data.ravel().tolist()}, stream)
    helper = subprocess.Popen(['bash', '-c', setup + f'exec python3 bench/peer_helper.py '
                               f'{served} {seconds}'], cwd=REPO, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True)
    try:
        ready = helper.stdout.readline()
        if not ready.strip():
            raise RuntimeError('the helper never saw a scan')
        cpu0, wall0 = _proc_cpu(simulator.pid), time.monotonic()
        result = json.loads(helper.stdout.readline())
        result['cpu'] = (_proc_cpu(simulator.pid) - cpu0) / (time.monotonic() - wall0)
    finally:
        helper.kill()
        simulator.terminate()
        simulator.wait(timeout=30)
    return result


def peer_rows(repeats=2, seconds=20.0):
    """12c: one robot on the room beside nav2_loopback_sim, alternately (where it is built)."""
    env_sh = os.environ.get('LOOPBACK_SIM_ENV', '')
    if not env_sh or not os.path.isfile(env_sh):
        return ('Not measured in this run: nav2_loopback_sim is not installed here. Build it '
                'with ../shared/realclients/build.sh and set LOOPBACK_SIM_ENV to its '
                'peers/env.sh.')
    runs = {True: [], False: []}
    for _ in range(repeats):
        for ours in (True, False):
            runs[ours].append(_peer_run(env_sh, ours, seconds))
            print(f"  ours {ours}: cpu {runs[ours][-1]['cpu']:.3f} scans "
                  f"{runs[ours][-1]['scans']}", file=sys.stderr)
    rows = []
    for ours, name in ((True, 'mobile_robot_kinematics simulator'),
                       (False, 'nav2_loopback_sim 1.3.13 (the peer)')):
        cpu = statistics.median(r['cpu'] for r in runs[ours])
        rate = statistics.median(r['scans'] / seconds for r in runs[ours])
        rows.append([name, f'{rate:.1f}', str(len(runs[ours][-1]['ranges'])), f'{100 * cpu:.1f}'])
    ratio = (statistics.median(r['cpu'] for r in runs[True])
             / statistics.median(r['cpu'] for r in runs[False]))
    rows.append(['CPU ratio, ours / the peer', '', '', f'**{ratio:.2f}**'])
    first = table(['room, update 0.02 s, scans asked at 10 Hz, one subscriber, 20 s',
                   'scans/s received', 'beams', 'simulator CPU [% of a core]'], rows)
    import numpy as np
    ours, theirs = runs[True][-1], runs[False][-1]
    a = np.array(ours['ranges'][:len(theirs['ranges'])])
    b = np.array(theirs['ranges'])
    angles = ours['angle_min'] + ours['angle_increment'] * np.arange(a.size)
    both = np.isfinite(a) & np.isfinite(b)
    picks = [int(np.argmin(np.abs(angles - t))) for t in (-2.5, -1.5, -0.5, 0.0, 0.7, 1.6,
                                                          2.4)]
    side = table(['beam angle [rad]', 'ours [m] (exact to the grid)', 'the peer [m] (marched)',
                  'difference [m]'],
                 [[f'{angles[k]:.4f}', f'{a[k]:.4f}', f'{b[k]:.4f}', f'{b[k] - a[k]:+.4f}']
                  for k in picks])
    summary = (f'All {int(both.sum())} beams both read, at the pose (0, 0, 0): |difference| '
               f'median {np.median(np.abs(b - a)[both]):.4f} m, max '
               f'{np.max(np.abs(b - a)[both]):.4f} m (the peer marches half a cell, 0.025 m, '
               'and reads a hit at the centre of the cell it lands in).')
    return first + '\n\n' + side + '\n\n' + summary
