"""
Benchmark 2c: one tick of the tracker, one robot and a fleet of 1000, beside the code before.

The baseline is the code before the one-tracker rework, kept in ``baseline/`` as it was (the
single-robot Tracker and the FleetTracker). Each tick gives every robot one odometry sample and
asks for the commands, in the tracking state, alternately with the baseline over rounds.
"""

import statistics
import time

from baseline.fleet_tracker import FleetTracker as BaselineFleet
from baseline.tracker import Tracker as BaselineTracker, TrackerConfig as BaselineConfig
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


def tracker_rows(rounds=7, ticks=400):
    """Return the table: per-tick cost now beside the baseline, one robot and 1000."""
    rows = []
    cases = [
        ('one robot', 1, lambda: Tracker(TrackerConfig(dt=0.02, start_delay=0.0, loop=True),
                                         FIG8), 'one',
         lambda: BaselineTracker(BaselineConfig(dt=0.02, start_delay=0.0, loop=True), FIG8),
         'single'),
        ('1000 robots', 1000, lambda: Tracker(TrackerConfig(dt=0.02, start_delay=0.0, loop=True),
                                              FIG8, np.zeros((1000, 3))), 'new',
         lambda: BaselineFleet(BaselineConfig(dt=0.02, start_delay=0.0, loop=True), FIG8,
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
