"""
The demo's realism figure: a figure-eight with acceleration limits and drifting odometry.

The plant and the tracker of the nodes, stepped offline (``offline.closed_loop``) at 20 Hz:
max_linear_accel 0.5 m/s^2, max_angular_accel 2 rad/s^2, odom_noise (0.01, 0.01, 0.02), seed
1. Writes drift.png and returns the RMS position errors against odom and against the truth.
"""

import os

from mobile_robot_kinematics.core.offline import closed_loop
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory

S = 1_000_000_000
NOISE = (0.01, 0.01, 0.02)


def drift_run(accel=0.5, noise=NOISE, seed=1, dt=0.05):
    """Return (Run, tracker) of one figure-eight lap with the given limits and noise."""
    figure8 = AnalyticTrajectory('figure8', 1.0, 20.0)
    eta0, _ = figure8.sample(0.0)
    plant = Plant(PlantConfig(dt=dt, cmd_timeout=0.0, max_linear_accel=accel,
                              max_angular_accel=4 * accel, odom_noise=noise, noise_seed=seed),
                  tuple(eta0))
    tracker = Tracker(TrackerConfig(dt=dt, start_delay=0.0, goal_timeout=5.0), figure8)
    period = int(round(dt * S))
    return closed_loop(plant, tracker, period, 100 * S, 30.0), tracker


def drift_figure(output):
    """Write output/drift.png; print and return the RMS errors (m) against odom and truth."""
    from mobile_robot_kinematics.tools.plotting import plot_drift
    run, tracker = drift_run()
    odom, truth = run.rms('odom'), run.rms('truth')
    path = os.path.join(output, 'drift.png')
    plot_drift(run, path, f'figure8 at max_linear_accel 0.5 m/s^2, odom_noise {NOISE}: '
               f'RMS {1e3 * odom:.1f} mm against odom, {1e3 * truth:.1f} mm against the truth')
    print(f'drift: RMS position error {1e3 * odom:.1f} mm against odom, {1e3 * truth:.1f} mm '
          f'against ground truth; goal {tracker.summaries[-1]["goal"]}; wrote {path}')
    return odom, truth
