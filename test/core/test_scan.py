"""Laser scans exact to the grid: closed forms, corners, grazing beams, and other robots."""

import math

from mobile_robot_kinematics.core import scan
from mobile_robot_kinematics.core.maps import grid_from_cells
from mobile_robot_kinematics.core.scan import beam_angles, cast_bodies, cast_grid
import numpy as np
import pytest

KERNELS = pytest.mark.parametrize('kernel', ['c', 'numpy'])


def room(width=100, height=80, resolution=0.05, origin=(-2.0, -1.0, 0.0), wall=1):
    cells = np.zeros((height, width), np.int8)
    cells[:wall, :] = cells[-wall:, :] = cells[:, :wall] = cells[:, -wall:] = 100
    return grid_from_cells(cells, resolution, origin)


def box_range(x0, y0, angle, xmin, xmax, ymin, ymax):
    """Distance from inside the box to its boundary along angle: the closed form."""
    c, s = math.cos(angle), math.sin(angle)
    tx = (xmax - x0) / c if c > 0 else (xmin - x0) / c if c < 0 else math.inf
    ty = (ymax - y0) / s if s > 0 else (ymin - y0) / s if s < 0 else math.inf
    return min(tx, ty)


def reference(grid, x, y, angle, range_max):
    """Return where a beam meets its first occupied square: slab tests against all (slow)."""
    gx, gy = grid.to_grid(x, y)
    phi = angle - grid.origin[2]
    dx, dy = math.cos(phi), math.sin(phi)
    best = math.inf
    for row, col in zip(*np.nonzero(grid.occupied)):
        lo, hi = -math.inf, math.inf
        for o, d, a in ((gx, dx, col), (gy, dy, row)):
            if d == 0.0:
                if not a <= o <= a + 1:
                    lo = math.inf
                continue
            t0, t1 = sorted(((a - o) / d, (a + 1 - o) / d))
            lo, hi = max(lo, t0), min(hi, t1)
        if lo <= hi and hi >= 0.0:
            best = min(best, max(lo, 0.0))
    best *= grid.resolution
    return best if best <= range_max else math.inf


@KERNELS
def test_a_room_gives_the_closed_form_for_every_beam(kernel):
    grid = room()
    angles = beam_angles(-math.pi, math.pi, 0.0261)
    assert angles.size == 241 and angles[-1] <= math.pi
    for x0, y0 in ((0.3, 0.7), (-1.9, -0.9), (2.94, 2.94), (0.0, 0.0)):
        got = cast_grid(grid, [x0], [y0], angles[None, :], 30.0, kernel=kernel)[0]
        expected = [box_range(x0, y0, a, -1.95, 2.95, -0.95, 2.95) for a in angles]
        assert np.max(np.abs(got - expected)) < 1e-9


def test_a_rotated_and_shifted_map_is_cast_in_its_own_frame():
    yaw = 0.4
    grid = room(origin=(3.0, -5.0, yaw))
    c, s = math.cos(yaw), math.sin(yaw)
    # a point at (1.2, 0.8) in the map's own axes, and beams relative to those axes
    px, py = 3.0 + 1.2 * c - 0.8 * s, -5.0 + 1.2 * s + 0.8 * c
    angles = beam_angles(-math.pi, math.pi, 0.05)
    got = cast_grid(grid, [px], [py], (angles + yaw)[None, :], 30.0)[0]
    expected = [box_range(1.2, 0.8, a, 0.05, 4.95, 0.05, 3.95) for a in angles]
    assert np.max(np.abs(got - expected)) < 1e-9


@KERNELS
def test_beams_through_corners_and_along_walls(kernel):
    cells = np.zeros((20, 20), np.int8)
    cells[10, 10] = 100           # one cell: its square is [10, 11] x [10, 11] (resolution 1)
    cells[5, 14] = cells[6, 15] = 100  # two cells touching at their corner (15, 6)
    grid = grid_from_cells(cells, 1.0, (0.0, 0.0, 0.0))
    # aimed exactly at a corner of the single cell: the beam touches it there
    for (x, y), corner in (((5.5, 5.5), (10.0, 10.0)), ((15.5, 15.5), (11.0, 11.0)),
                           ((5.5, 15.5), (10.0, 11.0))):
        angle = math.atan2(corner[1] - y, corner[0] - x)
        got = cast_grid(grid, [x], [y], [[angle]], 100.0, kernel=kernel)[0, 0]
        assert got == pytest.approx(math.hypot(corner[0] - x, corner[1] - y), abs=1e-9)
    # between the two diagonal cells through their shared corner: stopped there
    x, y = 13.0, 8.0
    got = cast_grid(grid, [x], [y], [[-math.pi / 4]], 100.0, kernel=kernel)[0, 0]
    assert got == pytest.approx(math.hypot(15.0 - x, 6.0 - y), abs=1e-9)
    # grazing: a beam one part in a million off the wall's line still ends on the wall
    for tilt in (1e-6, -1e-6):
        got = cast_grid(grid, [2.5], [10.5], [[tilt]], 100.0, kernel=kernel)[0, 0]
        assert got == pytest.approx(7.5 / math.cos(tilt), abs=1e-9)
    # along the row just below the cell, parallel: never enters it
    assert math.isinf(cast_grid(grid, [2.5], [9.5], [[0.0]], 100.0, kernel=kernel)[0, 0])


@KERNELS
def test_unknown_cells_and_outside_let_beams_through_and_range_max_gives_inf(kernel):
    cells = np.full((10, 30), -1, np.int8)
    cells[:, 25] = 100
    grid = grid_from_cells(cells, 0.1, (0.0, 0.0, 0.0))
    got = cast_grid(grid, [0.55, 0.55, 0.55, -1.0], [0.5, 0.5, 0.5, 0.5],
                    [[0.0], [math.pi], [math.pi / 2], [0.0]], 10.0, kernel=kernel)[:, 0]
    assert got[0] == pytest.approx(1.95, abs=1e-12) and math.isinf(got[1])
    assert math.isinf(got[2])
    assert got[3] == pytest.approx(3.5, abs=1e-12)  # from outside the grid, entering it
    assert math.isinf(cast_grid(grid, [0.55], [0.5], [[0.0]], 1.9, kernel=kernel)[0, 0])
    inside = cast_grid(grid, [2.55], [0.5], [[0.3]], 10.0, kernel=kernel)[0, 0]
    assert inside == 0.0  # inside a wall: 0


@KERNELS
def test_random_maps_agree_with_the_slab_reference(kernel):
    rng = np.random.default_rng(7)
    for trial in range(6):
        cells = np.where(rng.random((24, 31)) < 0.08, 100, 0).astype(np.int8)
        cells[rng.random(cells.shape) < 0.05] = -1
        grid = grid_from_cells(cells, 0.07, (rng.uniform(-2, 2), rng.uniform(-2, 2),
                                             rng.uniform(-3, 3)))
        xs = grid.origin[0] + rng.uniform(-0.5, 2.5, 4)
        ys = grid.origin[1] + rng.uniform(-0.5, 2.0, 4)
        angles = rng.uniform(-math.pi, math.pi, (4, 40))
        got = cast_grid(grid, xs, ys, angles, 1.5, kernel=kernel)
        for r in range(4):
            for b in range(40):
                expected = reference(grid, xs[r], ys[r], angles[r, b], 1.5)
                if math.isinf(expected):
                    assert math.isinf(got[r, b])
                else:
                    assert got[r, b] == pytest.approx(expected, abs=1e-9)


@KERNELS
def test_long_open_spaces_jump_and_still_land_exactly(kernel):
    cells = np.zeros((400, 700), np.int8)
    cells[:, 650] = 100
    cells[350, :] = 100
    grid = grid_from_cells(cells, 0.05, (0.0, 0.0, 0.0))
    angles = np.linspace(0.0, 1.55, 50)  # every beam ends on one of the two walls
    got = cast_grid(grid, [1.02], [1.01], angles[None, :], 100.0, kernel=kernel)[0]
    expected = [box_range(1.02, 1.01, a, -math.inf, 32.5, -math.inf, 17.5) for a in angles]
    assert np.max(np.abs(got - expected)) < 1e-9


@KERNELS
def test_robots_see_each_other_by_their_discs(kernel):
    beams = beam_angles(-math.pi, math.pi, 0.01)
    ranges = np.full((2, beams.size), np.inf)
    # robot 0 at the origin heading +y; robot 1 at (3, 0) heading pi; discs 0.4 and 0.25
    cast_bodies([0.0, 3.0], [0.0, 0.0], [math.pi / 2, math.pi], beams, ranges, 30.0,
                [0.0, 3.0], [0.0, 0.0], [0.4, 0.25], np.array([0, 1]), kernel=kernel)
    for row, (x, y, heading, cx, r) in enumerate(((0.0, 0.0, math.pi / 2, 3.0, 0.25),
                                                  (3.0, 0.0, math.pi, 0.0, 0.4))):
        for k, beam in enumerate(beams):
            a = heading + beam
            along = math.cos(a) * (cx - x)
            half2 = r * r - ((cx - x) ** 2 - along * along)
            expected = along - math.sqrt(half2) if half2 >= 0 and along > 0 else math.inf
            assert ranges[row, k] == pytest.approx(expected, abs=1e-9) or (
                math.isinf(expected) and math.isinf(ranges[row, k]))
    assert np.isfinite(ranges).sum() > 20
    # a wall nearer than the other robot hides it
    near = np.full((1, beams.size), 1.0)
    cast_bodies([0.0], [0.0], [0.0], beams, near, 30.0, [3.0], [0.0], [0.25], np.array([-1]),
                kernel=kernel)
    assert (near == 1.0).all()


@KERNELS
def test_polygon_footprints_are_seen_by_their_edges(kernel):
    beams = beam_angles(-math.pi, math.pi, 0.005)
    ranges = np.full((1, beams.size), np.inf)
    # a 0.6 x 0.4 box centred at (2, 0), turned by 90 degrees: its near face at x = 1.8
    box = np.array([[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]])
    turned = np.stack([2.0 - box[:, 1], box[:, 0]], axis=1)[None]   # rotated by +90 degrees
    radius = math.hypot(0.3, 0.2)
    cast_bodies([0.0], [0.0], [0.0], beams, ranges, 30.0, [2.0], [0.0], [radius],
                np.array([-1]), turned, kernel=kernel)
    for k, beam in enumerate(beams):
        # the face x = 1.8, |y| <= 0.3 (the box's long side now along y)
        y = 1.8 * math.tan(beam) if abs(beam) < math.pi / 2 else math.inf
        expected = 1.8 / math.cos(beam) if abs(y) <= 0.3 else None
        if expected is not None and abs(abs(y) - 0.3) > 1e-6:
            assert ranges[0, k] == pytest.approx(expected, abs=1e-9)
        elif expected is None and abs(beam) < math.pi / 2 and abs(y) > 0.3 + 0.01:
            # past the face's end: the side faces (x from 1.8 to 2.2 at |y| = 0.3) or nothing
            assert math.isinf(ranges[0, k]) or ranges[0, k] >= 1.8 / math.cos(beam) - 1e-9
    assert np.isfinite(ranges).sum() > 30


@KERNELS
def test_bodies_agree_with_every_pair_tried(kernel):
    rng = np.random.default_rng(3)
    n = 30
    x, y, heading = rng.uniform(0, 10, n), rng.uniform(0, 10, n), rng.uniform(-3, 3, n)
    radius = rng.uniform(0.1, 0.4, n)
    beams = beam_angles(-math.pi, math.pi, 0.0261)
    walls = rng.uniform(1.0, 12.0, (n, beams.size))  # some beams end at a wall first
    walls[rng.random(walls.shape) < 0.3] = np.inf
    ranges = walls.copy()
    cast_bodies(x, y, heading, beams, ranges, 30.0, x, y, radius, np.arange(n), kernel=kernel)
    for i in range(n):
        for k in range(beams.size):  # every beam: the seam at +-pi too
            a = heading[i] + beams[k]
            best = walls[i, k]
            for j in range(n):
                if j == i:
                    continue
                px, py = x[j] - x[i], y[j] - y[i]
                if px * px + py * py <= radius[j] ** 2:
                    continue  # a scan from inside another body sees out of it
                along = math.cos(a) * px + math.sin(a) * py
                h2 = radius[j] ** 2 - (px * px + py * py - along * along)
                if h2 >= 0 and along > 0:
                    best = min(best, along - math.sqrt(h2))
            assert ranges[i, k] == pytest.approx(best, abs=1e-9) or (
                math.isinf(best) and math.isinf(ranges[i, k]))


def test_the_installed_package_casts_with_its_c_kernel():
    # make build compiles core/_cast.c; without it the numpy path casts, slower
    assert scan.KERNEL == 'c'


@pytest.mark.parametrize('first, last, increment', [(-math.pi, math.pi, 0.0261),
                                                    (-1.2, 2.0, 0.013), (0.5, 0.5, 0.1)])
def test_both_kernels_give_the_same_ranges_bit_for_bit(first, last, increment):
    rng = np.random.default_rng(11)
    cells = np.where(rng.random((90, 120)) < 0.03, 100, 0).astype(np.int8)
    cells[rng.random(cells.shape) < 0.02] = -1
    grid = grid_from_cells(cells, 0.05, (-1.0, -2.0, 0.4))
    n = 60
    x, y = rng.uniform(-1.5, 5.0, n), rng.uniform(-2.5, 3.0, n)
    heading = rng.uniform(-40.0, 40.0, n)  # unwrapped headings, as a plant's psi may be
    beams = beam_angles(first, last, increment)
    walls = {k: cast_grid(grid, x, y, (heading, beams), 6.0, kernel=k) for k in ('c', 'numpy')}
    assert np.array_equal(walls['c'], walls['numpy'])
    radius = rng.uniform(0.1, 0.5, n)
    box = np.array([[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]])
    polygons = np.full((n, 4, 2), np.nan)
    for j in range(0, n, 3):  # every third body a turned box in its disc
        c, s = math.cos(heading[j]), math.sin(heading[j])
        polygons[j] = np.stack([x[j] + c * box[:, 0] - s * box[:, 1],
                                y[j] + s * box[:, 0] + c * box[:, 1]], axis=1)
        radius[j] = math.hypot(0.3, 0.2)
    own = np.arange(n)
    own[::7] = -1  # some scans from no body of their own: they see the body they stand in too
    bodies = {}
    for k in ('c', 'numpy'):
        ranges = np.asfortranarray(walls[k])  # not C-contiguous: lowered in place all the same
        cast_bodies(x, y, heading, beams, ranges, 6.0, x, y, radius, own, polygons, kernel=k)
        bodies[k] = ranges
    assert np.array_equal(bodies['c'], bodies['numpy'])
    if beams.size > 1:
        assert (bodies['c'] < walls['c']).sum() > 20  # the bodies were seen, not only walls
