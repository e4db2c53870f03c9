"""
Make every image of the site from the current code: ``make figures`` writes doc/figures/*.png.

Each figure is drawn from data the code computes deterministically: the lecture's run, and
closed loops of the nodes' own plant and tracker stepped offline (what lock-step gives), for one
robot, for one robot with limits and noisy odometry, and for the demo's fleet; and the world
demo's fleet on the warehouse, stepped through the core World. Each PNG carries
the SHA-256 of its plotted data (rounded to 1e-9) in a text chunk, ``plotted-data``, so a test
tells a stale image by computing the data again, not by comparing pixels.
"""

import hashlib
import math
import os
import sys

from mobile_robot_kinematics.core.offline import closed_loop
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.simulation import simulate
from mobile_robot_kinematics.core.specs import grid_poses
from mobile_robot_kinematics.core.tracker import State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.tools import drift_demo, fleet_demo, world_demo
import numpy as np

S = 1_000_000_000
KEY = 'plotted-data'
FOLDER = os.path.join('doc', 'figures')


def digest(*arrays):
    """Return the SHA-256 of the arrays, rounded to 1e-9 (last-bit differences between CPUs)."""
    sha = hashlib.sha256()
    for array in arrays:
        array = np.round(np.asarray(array, dtype=float), 9) + 0.0  # no negative zeros
        sha.update(repr(array.shape).encode())
        sha.update(np.ascontiguousarray(array).tobytes())
    return sha.hexdigest()


def lecture_data():
    """Return the lecture's run: Euler, dt 0.1 s, 10 s, zeta = (0.1, 0.05, 0), psi0 = pi / 4."""
    result = simulate((0.1, 0.05, 0.0), (0.0, 0.0, math.pi / 4), 0.1, 10.0)
    return result, (result.t, result.eta)


def closed_loop_data(trajectory='figure8', period=20.0, dt=0.02):
    """Return the demo's closed loop, one robot, stepped offline: its Run."""
    curve = AnalyticTrajectory(trajectory, 1.0, period)
    plant = Plant(PlantConfig(dt=dt, cmd_timeout=0.0, integration_method='exact'),
                  tuple(curve.sample(0.0)[0]))
    tracker = Tracker(TrackerConfig(dt=dt, start_delay=0.0, loop=False), curve)
    run = closed_loop(plant, tracker, int(round(dt * S)), 100 * S, period + 30.0)
    return run, (run.t, run.odom, run.reference)


def drift_data():
    """Return the drift figure's run (limits and noisy odometry) and the tracker."""
    run, tracker = drift_demo.drift_run()
    return (run, tracker), (run.t, run.truth, run.odom, run.reference)


def fleet_data(count=fleet_demo.COUNT, period=fleet_demo.PERIOD, dt=fleet_demo.DT):
    """Return (every robot's odometry path (K, 2), the tracker) of the demo's fleet, offline."""
    curve = AnalyticTrajectory('figure8', 1.0, period)
    starts = grid_poses(count, fleet_demo.SPACING)
    plant = Plant(PlantConfig(dt=dt, cmd_timeout=0.0), starts)
    tracker = Tracker(TrackerConfig(dt=dt, start_delay=0.0, loop=False), curve, starts)
    t, paths = 100 * S, []
    while tracker.state is not State.FINISHED and t < 100 * S + int((period + 30.0) * S):
        plant.advance(t)
        eta, zeta = plant.odom_eta.tolist(), plant.odom_zeta.tolist()
        for i in range(count):
            tracker.odometry(tuple(eta[i]), tuple(zeta[i]), t, t, i)
        out = tracker.tick(t, 1)
        if out.command is not None:
            for i, command in enumerate(out.command.tolist()):
                plant.command(i, command, t)
        if tracker.start_time is not None:
            paths.append(plant.odom_eta[:, :2].copy())
        t += int(round(dt * S))
    track = np.stack(paths, axis=1)  # (robots, samples, 2)
    return (list(track), tracker), (track,)


def world_data():
    """Return the world demo stepped offline: (grid, paths, beam angles, one scan), its arrays."""
    grid, paths, angles, scan = world_demo.world_run()
    return (grid, paths, angles, scan), (paths, angles, np.where(np.isfinite(scan), scan, -1.0))


FIGURES = {'lecture': lecture_data, 'closed_loop': closed_loop_data, 'drift': drift_data,
           'fleet': fleet_data, 'world': world_data}


def data_digest(name):
    """Return the digest of figure ``name``'s data, as the current code computes it."""
    return digest(*FIGURES[name]()[1])


def draw(name, folder=FOLDER):
    """Compute figure ``name``'s data and write folder/NAME.png with its digest."""
    value, arrays = FIGURES[name]()
    path = os.path.join(folder, f'{name}.png')
    metadata = {KEY: digest(*arrays)}
    if name == 'lecture':
        from mobile_robot_kinematics.tools.plotting import plot_run
        plot_run(value, path, title="The lecture's run", metadata=metadata)
    elif name == 'closed_loop':
        from mobile_robot_kinematics.tools.demo import plot_closed_loop, tracking_errors
        odom = np.column_stack([value.t, value.odom[:, :2]])
        reference = np.column_stack([value.t, value.reference[:, :2]])
        t, error, odom = tracking_errors(odom, reference)
        plot_closed_loop(odom, reference, t, error, path, metadata=metadata)
    elif name == 'drift':
        from mobile_robot_kinematics.tools.plotting import plot_drift
        run, _ = value
        plot_drift(run, path, 'figure8 at max_linear_accel 0.5 m/s^2, odom_noise '
                   f'{drift_demo.NOISE}: odometry tracks, the truth drifts', metadata=metadata)
    elif name == 'world':
        grid, paths, angles, scan = value
        world_demo.plot_world(grid, paths, angles, scan, path, (
            f'{len(paths)} robots on the warehouse driving by their scans: ahead at '
            f'{world_demo.SPEED:g} m/s until a beam within {world_demo.CONE:g} rad of ahead '
            f'reads under {world_demo.STOP:g} m\n(the core World stepped offline, '
            f'{world_demo.SECONDS:g} s): stopped at each other, at the ends of racks and at a '
            f"pillar\nrays: {world_demo.NAMES[world_demo.SHOWN]}'s last scan"),
            metadata=metadata)
    else:
        from mobile_robot_kinematics.ros.controller_io import summary_line
        paths, tracker = value
        names = [f'robot_{i}' for i in range(len(paths))]
        summary = summary_line('finished', tracker.summaries[-1], names)
        fleet_demo.plot_fleet(paths, summary, path, metadata=metadata,
                              how="the nodes' plant and tracker stepped offline")
    return path


def main(argv=None):
    """Write every figure (or those named) into doc/figures under the repository given."""
    argv = sys.argv[1:] if argv is None else argv
    repo = argv[0] if argv else '.'
    for name in argv[1:] or FIGURES:
        print(draw(name, os.path.join(repo, FOLDER)))


if __name__ == '__main__':
    main()
