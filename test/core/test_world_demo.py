"""The world demo stepped offline: each robot stops at the first tick its scan reads STOP ahead."""

import math

from mobile_robot_kinematics.tools import world_demo
import numpy as np
import pytest


@pytest.fixture(scope='module')
def run():
    return world_demo.world_run()


def test_the_two_that_meet_stop_where_the_closed_form_says(run):
    _, paths, _, _ = run
    # 5 m apart, closing 0.1 m a tick; robot1 sees robot2's disc at 5 - 0.1 k - RADIUS and
    # stops from the first tick k where that is under STOP: k = 42, at x = 2.1 and 2.9.
    k = math.floor((5.0 - world_demo.RADIUS - world_demo.STOP) / 0.1) + 1
    assert k == 42
    assert paths[0, -1] == pytest.approx((0.05 * k, 3.0), abs=1e-9)
    assert paths[1, -1] == pytest.approx((5.0 - 0.05 * k, 3.0), abs=1e-9)


def test_every_robot_stops_and_each_by_its_scan(run):
    grid, paths, angles, scan = run
    moved = np.hypot(*(paths[:, -1] - paths[:, -2]).T)
    assert np.all(moved == 0.0)  # all six stopped before the end
    steps = np.hypot(*np.diff(paths, axis=1).transpose(2, 0, 1))
    assert np.all(np.isin(np.round(steps, 9), (0.0, 0.05)))  # 0.5 m/s x 0.1 s, or still
    # robot3 and robot4 at the ends of racks, robot5 at the pair, robot6 at a pillar
    assert paths[2, -1, 0] < -3.0 and paths[3, -1, 0] > 12.0
    assert 2.0 < paths[4, -1, 1] < 3.0 - world_demo.RADIUS
    assert 13.0 < paths[5, -1, 1] < 14.28
    ahead = np.abs(angles) <= world_demo.CONE
    assert scan[ahead].min() < world_demo.STOP  # robot5's last scan: what stopped it
    assert world_demo.speed(scan, angles) == 0.0


def test_the_run_is_the_same_every_time(run):
    _, paths, _, _ = run
    _, again, _, _ = world_demo.world_run(seconds=5.0)
    assert np.array_equal(again, paths[:, :again.shape[1]])  # bit for bit
