"""
Benchmark 13: a Nav2 fleet from one simulator process (nav2_bringup's multi-robot layout).

13a: ten namespaced robots (robot_names robot1..robot10, tf_layout namespaced) on the warehouse,
each with 241-beam scans at 10 Hz and odometry at update_duration 0.02 (nav2_bringup's loopback
rate), in one simulator process, beside one nav2_loopback_sim simulating one robot the same way
(alternated, as 12c runs it; only where the peer is built: LOOPBACK_SIM_ENV names the env.sh of
../shared/realclients' peers), with the start-up time of the ten. 13b: a hundred namespaced
robots at dt 0.1 with scans at 10 Hz, in real time.
"""

import os
import statistics
import sys
import time

from bench_scan import _peer_run, _proc_cpu, _start_simulator
from common import ros_environment, table

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
WAREHOUSE = os.path.join(REPO, 'worlds', 'warehouse.yaml')
SCAN = {'scan_publish_dur': 0.1, 'scan_angle_increment': 0.0261, 'scan_range_max': 30.0,
        'scan_angle_min': -3.141592653589793, 'scan_angle_max': 3.141592653589793}


def grid(count, columns, spacing, x0, y0):
    """Return flat initial poses of ``count`` robots on a grid of the warehouse's free middle."""
    return [c for k in range(count) for c in (x0 + spacing * (k % columns),
                                              y0 + spacing * (k // columns), 0.0)]


def fleet_run(count, dt, seconds, poses):
    """Run ``count`` namespaced robots; return start-up, ticks, scans on time and CPU."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import LaserScan
    env = ros_environment()
    env['ROS_DOMAIN_ID'] = str(os.getpid() % 80 + 12)
    names = [f'robot{k + 1}' for k in range(count)]
    params = dict(SCAN, robot_names='[' + ','.join(names) + ']', tf_layout='namespaced',
                  world=WAREHOUSE, dt=dt, publish_clock='true', base_frame_id='base_footprint',
                  simulation_services='false',
                  initial_poses='[' + ','.join(f'{c:.1f}' for c in poses) + ']')
    env_sh = os.environ.get('LOOPBACK_SIM_ENV', '')
    # With the peer's environment (tf2_msgs there) each robot's TF is on, as Nav2 needs it.
    setup = (f'set +u; . {env_sh}; . install/local_setup.bash; set -u; '
             f'export ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}; ' if env_sh and os.path.isfile(env_sh)
             else 'source install/setup.bash && ')
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('bench_nav2_fleet', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    ticks, scans, off, first = [], [0], [0], {}

    def on_scan(msg, name):
        scans[0] += 1
        first.setdefault(name, time.monotonic())
        if (msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec) % 100_000_000:
            off[0] += 1
    node.create_subscription(Clock, '/clock', lambda m: ticks.append(
        m.clock.sec * 10 ** 9 + m.clock.nanosec), 100)
    for name in names:
        node.create_subscription(LaserScan, f'/{name}/scan',
                                 lambda m, name=name: on_scan(m, name), qos_profile_sensor_data)
    started = time.monotonic()
    process = _start_simulator(env, params, setup)
    try:
        while len(first) < count and time.monotonic() < started + 60.0:
            executor.spin_once(timeout_sec=0.05)
        if len(first) < count:
            raise RuntimeError(f'only {len(first)} of {count} robots scanned within 60 s')
        startup = max(first.values()) - started
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        del ticks[:]
        scans[0] = off[0] = 0
        cpu0, wall0 = _proc_cpu(process.pid), time.monotonic()
        while time.monotonic() < wall0 + seconds:
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - wall0
        cpu = (_proc_cpu(process.pid) - cpu0) / wall
    finally:
        process.terminate()
        _, err = process.communicate(timeout=30)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return {'startup': startup, 'ticks': len(ticks), 'expected_ticks': int(round(wall / dt)),
            'sim_s': (ticks[-1] - ticks[0]) / 1e9 if len(ticks) > 1 else 0.0, 'wall': wall,
            'scans': scans[0], 'expected_scans': int(round(wall / 0.1)) * count,
            'off_tick': off[0], 'cpu': cpu, 'tf': 'tf2_msgs is not installed' not in err}


def ten_rows(repeats=2, seconds=20.0):
    """13a: ten namespaced robots at update 0.02 beside one nav2_loopback_sim, alternately."""
    env_sh = os.environ.get('LOOPBACK_SIM_ENV', '')
    peer = env_sh and os.path.isfile(env_sh)
    ours, theirs = [], []
    for _ in range(repeats):
        ours.append(fleet_run(10, 0.02, seconds, grid(10, 5, 2.0, 0.0, 0.0)))
        print(f'  ten robots: {ours[-1]}', file=sys.stderr)
        if peer:
            theirs.append(_peer_run(env_sh, False, seconds))
            print(f"  the peer: cpu {theirs[-1]['cpu']:.3f}", file=sys.stderr)
    r = ours[-1]
    cpu = statistics.median(o['cpu'] for o in ours)
    rows = [[f"ten namespaced robots (one simulator process; each robot's TF "
             f"{'on' if r['tf'] else 'off: no tf2_msgs here'})", f"{r['scans']} / "
             f"{r['expected_scans']}", str(r['off_tick']), f"{r['sim_s']:.2f} / {r['wall']:.2f}",
             f"{statistics.median(o['startup'] for o in ours):.2f}", f'{100 * cpu:.1f}']]
    if peer:
        peer_cpu = statistics.median(t['cpu'] for t in theirs)
        rows.append(['nav2_loopback_sim 1.3.13, one robot (the peer)',
                     f"{statistics.median(t['scans'] for t in theirs)} / {int(seconds * 10)}",
                     '-', '-', '-', f'{100 * peer_cpu:.1f}'])
        rows.append(["CPU ratio, our ten robots / the peer's one", '', '', '', '',
                     f'**{cpu / peer_cpu:.2f}**'])
    text = table(['warehouse, update 0.02 s, 241-beam scans at 10 Hz per robot, a subscriber '
                  'to every scan', 'scans received / expected', 'scans not stamped on a '
                  '0.1 s tick', 'simulated / wall s', 'start-up until every robot scanned [s]',
                  'simulator CPU [% of a core]'], rows)
    if not peer:
        text += ('\n\nThe peer not measured in this run: nav2_loopback_sim is not installed '
                 'here. Build it with ../shared/realclients/build.sh and set LOOPBACK_SIM_ENV '
                 'to its peers/env.sh.')
    return text


def hundred_rows(repeats=2, seconds=20.0):
    """13b: a hundred namespaced robots at dt 0.1 with scans at 10 Hz, in real time."""
    runs = [fleet_run(100, 0.1, seconds, grid(100, 10, 1.2, -2.0, -8.0))
            for _ in range(repeats)]
    for r in runs:
        print(f'  a hundred robots: {r}', file=sys.stderr)
    r = runs[-1]
    return table(['warehouse, dt 0.1 s, 241-beam scans at 10 Hz, a subscriber to every scan',
                  '/clock ticks seen / expected', 'simulated / wall s',
                  'scans received / expected', 'scans not stamped on a tick',
                  'start-up until every robot scanned [s]', 'simulator CPU [% of a core]'],
                 [[f"a hundred namespaced robots (TF {'on' if r['tf'] else 'off: no tf2_msgs'})",
                   f"{r['ticks']} / {r['expected_ticks']}",
                   f"{r['sim_s']:.2f} / {r['wall']:.2f}",
                   f"{r['scans']} / {r['expected_scans']}", str(r['off_tick']),
                   f"{statistics.median(x['startup'] for x in runs):.2f}",
                   f"{100 * statistics.median(x['cpu'] for x in runs):.1f}"]])


if __name__ == '__main__':
    print(ten_rows())
    print(hundred_rows())
