"""
Benchmark 2c: one tick of the tracker, one robot and a fleet of 1000, beside the code before.

The baseline is the code before the one-tracker rework (the single-robot Tracker and the
FleetTracker), taken from git (``baseline.previous``, TRACKER_COMMIT) under another package name
and loaded in this process. Each tick gives every robot one odometry sample and asks for the
commands, in the tracking state, alternately with the baseline over rounds.
"""

import importlib
import statistics
import sys
import tempfile
import time

from baseline.previous import extract, TRACKER_COMMIT
from common import table
from mobile_robot_kinematics.core.tracker import Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
import numpy as np

S = 1_000_000_000
DT_NS = 20_000_000
FIG8 = AnalyticTrajectory('figure8', 1.0, 20.0)


def _one(tracker, fleet, count, ticks, t0):
    """Run ``ticks`` ticks on a tracking tracker; return seconds per tick."""
    eta = np.tile(FIG8.sample(0.0)[0], (count, 1)).tolist()
    zeta = (0.3, 0.0, 0.1)
    start = time.perf_counter()
    for k in range(ticks):
        t = t0 + k * DT_NS
        for i in range(count):
            if fleet == 'baseline':
                tracker.odometry(i, eta[i], zeta, t, t)
            elif fleet == 'new':
                tracker.odometry(eta[i], zeta, t, t, i)
            else:
                tracker.odometry(eta[i], zeta, t, t)
        tracker.tick(t, (lambda: True) if fleet == 'baseline' else 1)
    return (time.perf_counter() - start) / ticks


def _started(make, fleet, count):
    tracker = make()
    _one(tracker, fleet, count, 3, S)  # odometry, listener, start (start_delay 0)
    return tracker


def _before():
    """Return (Tracker, TrackerConfig, FleetTracker, the figure 8) of the code before."""
    name = 'mrk_before_tracker'
    if name not in sys.modules:
        sys.path.insert(0, extract(tempfile.mkdtemp(prefix='mrk-bench-'), name, TRACKER_COMMIT))
    tracker = importlib.import_module(f'{name}.core.tracker')
    fleet = importlib.import_module(f'{name}.core.fleet_tracker')
    trajectories = importlib.import_module(f'{name}.core.trajectories')
    return (tracker.Tracker, tracker.TrackerConfig, fleet.FleetTracker,
            trajectories.AnalyticTrajectory('figure8', 1.0, 20.0))


def tracker_rows(rounds=7, ticks=400):
    """Return the table: per-tick cost now beside the baseline, one robot and 1000."""
    BaselineTracker, BaselineConfig, BaselineFleet, before_fig8 = _before()
    rows = []
    cases = [
        ('one robot', 1, lambda: Tracker(TrackerConfig(dt=0.02, start_delay=0.0, loop=True),
                                         FIG8), 'one',
         lambda: BaselineTracker(BaselineConfig(dt=0.02, start_delay=0.0, loop=True),
                                 before_fig8),
         'single'),
        ('1000 robots', 1000, lambda: Tracker(TrackerConfig(dt=0.02, start_delay=0.0, loop=True),
                                              FIG8, np.zeros((1000, 3))), 'new',
         lambda: BaselineFleet(BaselineConfig(dt=0.02, start_delay=0.0, loop=True), before_fig8,
                               np.zeros((1000, 3))), 'baseline'),
    ]
    for what, count, make, kind, make_base, base_kind in cases:
        n = ticks if count == 1 else max(10, ticks // 40)
        now, before = [], []
        tracker, baseline = _started(make, kind, count), _started(make_base, base_kind, count)
        for r in range(rounds):
            t0 = S + (3 + r * n) * DT_NS
            now.append(_one(tracker, kind, count, n, t0))
            before.append(_one(baseline, base_kind, count, n, t0))
        a, b = statistics.median(now), statistics.median(before)
        rows.append([what, f'{1e6 * a:.1f}', f'{1e6 * b:.1f}', f'**{a / b:.2f}**'])
    return table(['tracker tick (odometry for every robot + tick)', 'now [us]',
                  'before the rework [us]', 'now / before'], rows)


if __name__ == '__main__':
    print(tracker_rows())
