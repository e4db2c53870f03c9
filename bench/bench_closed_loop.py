"""
Benchmark 5 (tracking): the figure8 closed loop at dt = 0.1, 0.02, 0.01 for each integrator.

Two columns per case: the sampled-data loop computed by the core (the controller's law held
over each dt, the simulator's integrator; no transport), and the real nodes spun in one
executor for part of a lap (real time, DDS in between), so the cost of transport shows.
"""

import sys
import time

from common import table
from mobile_robot_kinematics.core.integrators import METHODS
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory

FIG8 = AnalyticTrajectory('figure8', size=1.0, period=20.0)


def core_loop(dt, method, seconds):
    """
    Return the RMS position error of the sampled-data loop over ``seconds``.

    The nodes' own model, without transport: the plant and the tracker stepped in integer time,
    the command held over each dt.
    """
    dt_ns = int(round(dt * 1e9))
    plant = Plant(PlantConfig(dt=dt, integration_method=method, cmd_timeout=0.0),
                  FIG8.sample(0.0)[0])
    tracker = Tracker(TrackerConfig(dt=dt, start_delay=0.0, loop=True), FIG8)
    for k in range(int(round(seconds / dt))):
        t = k * dt_ns
        plant.advance(t)
        tracker.odometry(plant.pose(), plant.twist(), t, t)
        command = tracker.tick(t, 1).command
        if command is not None:
            plant.command(0, command[0].tolist(), t)
    return tracker.summary()['rms']


def node_loop(dt, method, seconds):
    """Return the RMS error of the real nodes over ``seconds`` of the figure8 (in-process)."""
    import rclpy
    from mobile_robot_kinematics.ros.controller_node import ControllerNode
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    context = Context()
    rclpy.init(context=context)
    start = [float(c) for c in FIG8.sample(0.0)[0]]
    sim = SimulatorNode(context=context, parameter_overrides=[
        Parameter('dt', value=dt), Parameter('initial_pose', value=start),
        Parameter('integration_method', value=method)])
    ctl = ControllerNode(context=context, parameter_overrides=[Parameter('dt', value=dt)])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(sim)
    executor.add_node(ctl)
    end = time.monotonic() + seconds + 2.0
    while time.monotonic() < end and not (ctl.tracker.summary()['duration'] >= seconds):
        executor.spin_once(timeout_sec=0.05)
    rms = ctl.tracker.summary()['rms']
    executor.shutdown()
    sim.destroy_node()
    ctl.destroy_node()
    context.try_shutdown()
    return rms


def tracking_rows(seconds=4.0):
    """Tracking RMS for every dt and integrator, core loop and real nodes."""
    rows = []
    for dt in (0.1, 0.02, 0.01):
        for method in METHODS:
            lap = core_loop(dt, method, FIG8.duration)
            core = core_loop(dt, method, seconds)
            nodes = node_loop(dt, method, seconds)
            rows.append([f'{dt:g}', method, f'{1e3 * lap:.3f}', f'{1e3 * core:.3f}',
                         f'{1e3 * nodes:.3f}'])
            print(f'  closed loop dt={dt:g} {method}: core {1e3 * core:.3f} mm, nodes '
                  f'{1e3 * nodes:.3f} mm', file=sys.stderr)
    return table(['dt [s]', 'simulator integrator', 'core loop, 1 lap: RMS [mm]',
                  f'core loop, first {seconds:g} s [mm]',
                  f'real nodes (DDS), first {seconds:g} s [mm]'], rows)


if __name__ == '__main__':
    print(tracking_rows())
