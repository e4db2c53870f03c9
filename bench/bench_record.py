"""
Benchmark 10: recording and watching without a ROS install, beside what they watch.

10a: the CPU of the ``record`` process taking the simulator's odometry (and /clock) at 100 Hz,
beside the CPU of that simulator, both processes measured over the same window (repeated, the
two measured alternately is not possible: they run together). 10b: our bag writer's messages per
second beside the rosbags library's own raw writes, alternately. 10c: the CPU of the
``foxglove`` process serving one client subscribed to odom at 50 Hz, beside the simulator's.
"""

import os
import shutil
import statistics
import subprocess
import tempfile
import threading
import time

from common import alternate, ros_environment, table
from mobile_robot_kinematics.ros.node_common import executable_path

WINDOW = 4.0  # s of wall time measured, after a warm-up


def _cpu_seconds(pid):
    """Return the user + system CPU seconds of a process so far (from /proc)."""
    with open(f'/proc/{pid}/stat') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def _measure(processes, warmup, ready=lambda: True):
    """Return the CPU fraction of each process over WINDOW s, after warm-up and ready()."""
    deadline = time.monotonic() + 30.0
    while not ready() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(warmup)
    before = [_cpu_seconds(p.pid) for p in processes]
    start = time.monotonic()
    time.sleep(WINDOW)
    wall = time.monotonic() - start
    return [(_cpu_seconds(p.pid) - b) / wall for p, b in zip(processes, before)]


def _start(name, *args, env):
    return subprocess.Popen([executable_path(name), '--ros-args', *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _stop(processes):
    for process in processes:
        process.terminate()
    for process in processes:
        process.wait(timeout=20)


def record_rows(repeats=3):
    """CPU of the recorder at 100 Hz beside the simulator's."""
    env = ros_environment()
    env['ROS_DOMAIN_ID'] = str(int(env['ROS_DOMAIN_ID']) % 100 + 101)
    folder = tempfile.mkdtemp(prefix='bench_record_')
    ratios, shares = [], []
    try:
        for k in range(repeats):
            sim = _start('simulator', '-p', 'dt:=0.01', '-p', 'publish_clock:=true', env=env)
            rec = _start('record', '-p', f'output:={folder}/bag_{k}', '-p',
                         "topics:=['/odom', '/clock']", env=env)
            try:
                sim_cpu, rec_cpu = _measure([sim, rec], warmup=2.0)
            finally:
                _stop([rec, sim])
            ratios.append(rec_cpu / sim_cpu)
            shares.append((sim_cpu, rec_cpu))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    sim_cpu = statistics.median(s for s, _ in shares)
    rec_cpu = statistics.median(r for _, r in shares)
    return table(['process (simulator at dt 0.01: odom and /clock at 100 Hz)',
                  'CPU [% of a core]', 'beside the simulator'],
                 [['record (/odom, /clock into an MCAP bag)', f'{100 * rec_cpu:.1f}',
                   f'**{statistics.median(ratios):.2f}x**'],
                  ['simulator alone (baseline)', f'{100 * sim_cpu:.1f}', '1x']])


def write_rows(count=20000, repeats=5):
    """Our Bag.write beside rosbags' own Writer.write of the same Odometry bytes."""
    from mobile_robot_kinematics.ros.bags import Bag, typestore
    from mobile_robot_kinematics.ros.cdr import CdrWriter
    from rosbags.rosbag2 import StoragePlugin, Writer
    data = CdrWriter('odometry', 'odom', 'base_link').message((0.1, 0.0, 0.2),
                                                              (1.0, 2.0, 0.3), 10 ** 9)
    folder = tempfile.mkdtemp(prefix='bench_bag_')
    runs = iter(range(10 ** 6))

    def ours():
        with Bag(os.path.join(folder, f'ours_{next(runs)}')) as bag:
            for k in range(count):
                bag.write('/odom', 'nav_msgs/msg/Odometry', k, data)

    def library():
        writer = Writer(os.path.join(folder, f'lib_{next(runs)}'), version=9,
                        storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connection = writer.add_connection('/odom', 'nav_msgs/msg/Odometry',
                                           typestore=typestore())
        for k in range(count):
            writer.write(connection, k, data)
        writer.close()
    try:
        ours_s, lib_s = alternate(ours, library, repeats)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return table([f'{count} Odometry messages into an MCAP bag', 'messages per second',
                  'beside the library'],
                 [['bags.Bag.write', f'{count / ours_s:,.0f}', f'**{lib_s / ours_s:.2f}x**'],
                  ['rosbags Writer.write (baseline)', f'{count / lib_s:,.0f}', '1x']])


def _connect(port, timeout=20.0):
    """Connect to the live view, retrying while its process still starts (refused)."""
    from websockets.sync.client import connect
    deadline = time.monotonic() + timeout
    while True:
        try:
            return connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                           open_timeout=timeout)
        except ConnectionRefusedError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def _client(port, stop, counts):
    import json
    with _connect(port) as ws:
        subscribed = False
        while not stop.is_set():
            try:
                message = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(message, str):
                op = json.loads(message)
                for channel in op.get('channels', []):
                    if channel['topic'] == '/odom' and not subscribed:
                        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                            {'id': 1, 'channelId': channel['id']}]}))
                        subscribed = True
            elif message[0] == 1:
                counts[0] += 1


def live_view_rows(repeats=3, port=8799):
    """CPU of the foxglove process with one client at 50 Hz beside the simulator's."""
    env = ros_environment()
    env['ROS_DOMAIN_ID'] = str(int(env['ROS_DOMAIN_ID']) % 100 + 101)
    ratios, shares, rates = [], [], []
    for k in range(repeats):
        sim = _start('simulator', '-p', 'dt:=0.02', env=env)
        view = _start('foxglove', '-p', f'port:={port + k}', env=env)
        stop, counts = threading.Event(), [0]
        time.sleep(1.0)
        client = threading.Thread(target=_client, args=(port + k, stop, counts), daemon=True)
        client.start()
        try:
            before = counts[0]
            sim_cpu, view_cpu = _measure([sim, view], warmup=1.0, ready=lambda: counts[0] > 10)
            rates.append((counts[0] - before) / (WINDOW + 1.0))
        finally:
            stop.set()
            client.join(timeout=5)
            _stop([view, sim])
        ratios.append(view_cpu / sim_cpu)
        shares.append((sim_cpu, view_cpu))
    sim_cpu = statistics.median(s for s, _ in shares)
    view_cpu = statistics.median(v for _, v in shares)
    return table(['process (simulator at dt 0.02, one client on odom)', 'CPU [% of a core]',
                  'beside the simulator'],
                 [[f'foxglove (one client, ~{statistics.median(rates):.0f} messages/s)',
                   f'{100 * view_cpu:.1f}', f'**{statistics.median(ratios):.2f}x**'],
                  ['simulator alone (baseline)', f'{100 * sim_cpu:.1f}', '1x']])
