"""
Benchmark 7: the simulator as the clock, one figure8 lap against the real-time lap and the floor.

One lap (20 s at dt 0.02, 1000 ticks) as two processes in lock-step, at speed_factor 10, and in
real time, measured in the same run; and both nodes in one process on one executor. A lock-step
tick is measured beside its floor (``bench_floor``: a bare Odometry-out, Twist-back round trip
on the same executor, two processes or one), alternately; 7b (``bench_kit``) does the same
for the pytest kit.
"""

import re
import statistics
import subprocess
import sys
import threading
import time

from bench_floor import round_trip
from common import ros_environment, table
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.node_common import executable_path

FIG8_START = [float(c) for c in AnalyticTrajectory('figure8', 1.0, 20.0).sample(0.0)[0]]
COMMON = ['-p', 'dt:=0.02']
SIMULATOR = COMMON + ['-p', 'integration_method:=exact', '-p',
                      'initial_pose:=[' + ', '.join(repr(c) for c in FIG8_START) + ']']
MODES = {
    'real time (timers)': ([], []),
    'speed_factor 10 (timers, /clock)': (['-p', 'publish_clock:=true', '-p', 'speed_factor:=10.0'],
                                         ['-p', 'use_sim_time:=true']),
    'lock-step (odometry trigger)': (['-p', 'publish_clock:=true', '-p', 'lockstep:=true'],
                                     ['-p', 'use_sim_time:=true', '-p', 'trigger:=odometry']),
}


def _lines(stream, out):
    for line in stream:
        out.append((time.monotonic(), line))


def process_lap(simulator_args, controller_args, namespace, timeout=90.0, executor=None):
    """Run the two installed nodes for one lap; return (wall s from start to finish, RMS m)."""
    env = ros_environment()
    env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'
    remap = (['--executor', executor] if executor else []) + ['--ros-args', '-r',
                                                              f'__ns:={namespace}']
    sim = subprocess.Popen([executable_path('simulator'), *remap, *SIMULATOR, *simulator_args],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctl = subprocess.Popen([executable_path('controller'), *remap, *COMMON, *controller_args],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []
    reader = threading.Thread(target=_lines, args=(ctl.stderr, lines), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not any('finished:' in text for _, text in lines):
            time.sleep(0.01)
    finally:
        for process in (ctl, sim):
            process.terminate()
            process.wait(timeout=20)
    started = next(t for t, text in lines if 'trajectory started' in text)
    finished, text = next((t, text) for t, text in lines if 'finished:' in text)
    rms = float(re.search(r'RMS ([0-9.]+) mm', text).group(1)) * 1e-3
    return finished - started, rms


def one_process_lap(executor_name, package='mobile_robot_kinematics', domain_id=None):
    """Both nodes in this process on one executor, in lock-step; return (wall s, RMS m)."""
    import importlib
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    ControllerNode = importlib.import_module(f'{package}.ros.controller_node').ControllerNode
    make_executor = importlib.import_module(f'{package}.ros.node_main').make_executor
    SimulatorNode = importlib.import_module(f'{package}.ros.simulator_node').SimulatorNode
    State = importlib.import_module(f'{package}.core.tracker').State
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    sim = SimulatorNode(context=context, parameter_overrides=[
        Parameter('dt', value=0.02), Parameter('publish_clock', value=True),
        Parameter('lockstep', value=True), Parameter('initial_pose', value=FIG8_START),
        Parameter('integration_method', value='exact')])
    ctl = ControllerNode(context=context, parameter_overrides=[
        Parameter('dt', value=0.02), Parameter('use_sim_time', value=True),
        Parameter('trigger', value='odometry')])
    executor = make_executor(executor_name, context=context)
    executor.add_node(sim)
    executor.add_node(ctl)
    deadline = time.monotonic() + 60.0
    while ctl.start_time is None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    start = time.monotonic()
    while ctl.tracker.state is not State.FINISHED and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    wall = time.monotonic() - start
    rms = ctl.tracker.summaries[-1]['rms']
    executor.shutdown()
    sim.destroy_node()
    ctl.destroy_node()
    context.try_shutdown()
    return wall, rms


def clock_rows():
    """One lap in each mode, the real-time run beside them."""
    results = {}
    for k, (mode, (sim_args, ctl_args)) in enumerate(MODES.items()):
        results[mode] = process_lap(sim_args, ctl_args, f'/bench_clock_{k}')
        print(f'  {mode}: {results[mode][0]:.2f} s wall, RMS {1e3 * results[mode][1]:.3f} mm',
              file=sys.stderr)
    for executor_name in ('single_threaded', 'events'):
        mode = f'lock-step, both nodes in one process ({executor_name})'
        results[mode] = one_process_lap(executor_name)
        print(f'  {mode}: {results[mode][0]:.2f} s wall', file=sys.stderr)
    real_time, real_rms = results['real time (timers)']
    rows = []
    for mode, (wall, rms) in results.items():
        rows.append([mode, f'{wall:.2f}', f'**{20.0 / wall:.1f}x**', f'{real_time / wall:.1f}x',
                     f'{1e3 * rms:.3f}', f'{rms / real_rms:.2f}'])
    return table(['mode (20 s lap, dt 0.02 s)', 'wall time [s]', 'speed vs simulated time',
                  'speed vs the real-time run', 'RMS [mm]', 'RMS / real-time RMS'], rows)


TICKS = 1000  # one lap of 20 s at dt 0.02


def _ratio_row(what, executor_name, tick, floor):
    return [what, executor_name, f'{1e3 * tick:.3f}', f'{1e3 * floor:.3f}',
            f'**{tick / floor:.2f}**']


FLOOR_HEADER = ['what', 'executor', 'per tick [ms]', 'floor: bare round trip [ms]',
                'tick / floor']


def floor_rows(repeats=3):
    """Measure a lock-step tick beside the bare round trip: two processes, one; both executors."""
    rows = []
    lockstep = MODES['lock-step (odometry trigger)']
    for executor_name in ('single_threaded', 'events'):
        ticks, floors = [], []
        for k in range(repeats):  # alternately, so both see the same moments of the machine
            floors.append(round_trip(executor_name, processes=True))
            wall, _ = process_lap(*lockstep, f'/bench_floor_lap_{executor_name}_{k}',
                                  executor=executor_name)
            ticks.append(wall / TICKS)
        rows.append(_ratio_row('lock-step lap, two processes', executor_name,
                               statistics.median(ticks), statistics.median(floors)))
        print(f'  {rows[-1]}', file=sys.stderr)
        ticks, floors = [], []
        for _ in range(repeats):
            floors.append(round_trip(executor_name, processes=False))
            ticks.append(one_process_lap(executor_name)[0] / TICKS)
        rows.append(_ratio_row('lock-step lap, one process', executor_name,
                               statistics.median(ticks), statistics.median(floors)))
        print(f'  {rows[-1]}', file=sys.stderr)
    return table(FLOOR_HEADER, rows)


if __name__ == '__main__':
    print(clock_rows())
    print(floor_rows())
