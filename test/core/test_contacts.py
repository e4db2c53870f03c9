"""Contacts in the core World: walls and robots stop a robot at the first touch, never through."""

import math

from mobile_robot_kinematics.core import contacts
from mobile_robot_kinematics.core.events import PlantEvent
from mobile_robot_kinematics.core.maps import grid_from_cells
from mobile_robot_kinematics.core.parameters import simulator_defaults as config
from mobile_robot_kinematics.core.resources import URI_PREFIX
from mobile_robot_kinematics.core.world import Code, SimState, World
import numpy as np
import pytest
import yaml


Q0 = (0.0, 0.0, 0.0, 1.0)
T0 = 100 * 10 ** 9
RES = 0.05


def wall_grid(col=40, rows=40, cols=80):
    """Return a one-cell wall: column ``col`` (x in [col, col + 1] * RES) across the grid."""
    cells = np.zeros((rows, cols), np.int8)
    cells[:, col] = 100
    return grid_from_cells(cells, RES, (0.0, -1.0, 0.0), name='wall')


def world_in(grid, **values):
    w = World(config(**values), yaml.safe_load, T0)
    reply = w.load_world(grid, clear=False)
    assert reply.ok, reply.message
    return w


def events(ticks, kind):
    """Return (row, what) of the contacts begun (CONTACT) or ended in ``ticks`` (core Ticks)."""
    if kind == PlantEvent.CONTACT:
        found = [(e.row, what) for tick in ticks for e, what in tick.contacts_began]
    else:
        found = [(e.row, '') for tick in ticks for e in tick.contacts_ended]
    logged = [(e.robot, e.value if kind == PlantEvent.CONTACT else '') for tick in ticks
              for _, evs in tick.events for e in evs if e.kind == kind]
    assert found == logged  # every contact is reported as an event too
    return found


@pytest.mark.parametrize('dt', [0.02, 0.5, 10.0])
def test_a_robot_at_speed_stops_at_a_one_cell_wall_and_never_tunnels(dt):
    w = world_in(wall_grid(), robot_radius=0.2, dt=dt, initial_pose=(0.5, 0.0, 0.0),
                 cmd_timeout=0.0, max_catchup=3600.0)
    plant, t = w.base.plant, T0
    w.tick(t)
    plant.command(0, (3.0, 0.0, 0.0), t)
    reports = []
    for _ in range(math.ceil(2.0 / (3.0 * dt)) + 2):
        t += int(dt * 1e9)
        reports.append(w.tick(t))
    x = plant.pose(0)[0]
    assert 2.0 - 0.2 - contacts.TOLERANCE <= x <= 2.0 - 0.2 + 1e-9  # the wall face: x = 2.0
    assert events(reports, PlantEvent.CONTACT) == [(0, 'map')]  # said once
    assert plant.twist(0) == (0.0, 0.0, 0.0)
    # a command away from the wall leads away: the contact ends, once
    plant.command(0, (-1.0, 0.0, 0.0), t)
    t += int(dt * 1e9)
    reports = [w.tick(t)]
    assert plant.pose(0)[0] < x and events(reports, PlantEvent.CONTACT_ENDED) == [(0, '')]


def test_a_diagonal_dash_is_cut_at_the_first_touch_over_the_whole_step():
    w = world_in(wall_grid(), robot_radius=0.1, dt=1.0, initial_pose=(0.2, -0.5, 0.0),
                 cmd_timeout=0.0, drive='body', holonomic=True)
    plant = w.base.plant
    w.tick(T0)
    plant.command(0, (3.0, 1.5, 0.0), T0)  # ends far beyond the wall: x = 3.2
    w.tick(T0 + 10 ** 9)
    x, y, _ = plant.pose(0)
    assert 1.9 - contacts.TOLERANCE <= x <= 1.9
    assert y == pytest.approx(-0.5 + (x - 0.2) / 2.0, abs=1e-9)  # on the straight step


def test_robots_stop_at_each_other():
    w = world_in(wall_grid(col=79), robot_radius=0.25, dt=0.1, cmd_timeout=0.0,
                 robot_count=2, initial_poses=(0.5, 0.0, 0.0, 2.5, 0.0, math.pi))
    plant, t = w.base.plant, T0
    w.tick(t)
    plant.command(0, (1.0, 0.0, 0.0), t)
    plant.command(1, (1.0, 0.0, 0.0), t)
    reports = []
    for _ in range(20):
        t += 10 ** 8
        reports.append(w.tick(t))
        a, b = plant.pose(0), plant.pose(1)
        assert math.hypot(a[0] - b[0], a[1] - b[1]) >= 0.5 - 1e-9
    assert math.hypot(a[0] - b[0], a[1] - b[1]) == pytest.approx(0.5, abs=0.11)
    touched = events(reports, PlantEvent.CONTACT)
    assert touched and {who for _, who in touched} <= {'robot_0', 'robot_1'}


MEET = 0.5 - 0.2 / math.sqrt(2.0)  # s: when two 0.1 m discs 0.5 m from a crossing touch


def long_steps(**values):
    """Return a world of discs of 0.1 m stepping 1 s at a time, far from its one wall."""
    return world_in(wall_grid(col=79), robot_radius=0.1, dt=1.0, cmd_timeout=0.0,
                    max_catchup=3600.0, **values)


def one_step(w, *commands):
    """Tick at T0, give each (plant, row) its forward speed, tick 1 s later; its reports."""
    w.tick(T0)
    for plant, row, u in commands:
        plant.command(row, (u, 0.0, 0.0), T0)
    return [w.tick(T0 + 10 ** 9)]


def test_a_fast_robot_never_passes_through_another_in_one_step():
    # at dt 1 s and 1 m/s the step (1 m) is longer than both discs (0.4 m): the end is clear
    w = long_steps(robot_count=2, initial_poses=(0.5, 0.0, 0.0, 1.0, 0.0, 0.0))
    plant = w.base.plant
    reports = one_step(w, (plant, 0, 1.0))
    x = plant.pose(0)[0]
    assert 0.8 - contacts.TOLERANCE - 1e-9 <= x <= 0.8  # touching robot_1's disc at x = 0.8
    assert plant.pose(1)[:2] == pytest.approx((1.0, 0.0), abs=1e-12)
    assert events(reports, PlantEvent.CONTACT) == [(0, 'robot_1')]


def test_crossing_robots_touch_where_they_meet_though_both_ends_are_clear():
    # A up the line x = 1, B along y = 0, both at 1 m/s for 1 s: they meet when
    # sqrt(2) (0.5 - t) = 0.2, though where each ends is 0.71 m from the other
    w = long_steps(robot_count=2, initial_poses=(1.0, -0.5, math.pi / 2, 0.5, 0.0, 0.0),
                   integration_method='exact')
    plant = w.base.plant
    reports = one_step(w, (plant, 0, 1.0), (plant, 1, 1.0))
    meet = MEET
    a, b = plant.pose(0), plant.pose(1)
    assert a[1] == pytest.approx(-0.5 + meet, abs=2 * contacts.TOLERANCE) and a[1] <= -0.5 + meet
    assert b[0] == pytest.approx(0.5 + meet, abs=2 * contacts.TOLERANCE) and b[0] <= 0.5 + meet
    assert math.hypot(a[0] - b[0], a[1] - b[1]) >= 0.2
    assert sorted(events(reports, PlantEvent.CONTACT)) == [(0, 'robot_1'), (1, 'robot_0')]


def test_robots_of_two_groups_touch_where_their_steps_meet():
    # as the crossing above, but the second robot is of another group (its own values)
    w = long_steps(initial_pose=(1.0, -0.5, math.pi / 2), integration_method='exact')
    reply = w.spawn('b', (0.5, 0.0, 0.0), Q0,
                    resource_string='robot_radius: 0.1\nmax_linear_speed: 2.0', t_ns=T0)
    assert reply.ok and len(w.groups) == 2
    a_plant, b_plant = w.groups[0].plant, w.groups[1].plant
    reports = one_step(w, (a_plant, 0, 1.0), (b_plant, 0, 1.0))
    meet = MEET
    a, b = a_plant.pose(0), b_plant.pose(0)
    assert math.hypot(a[0] - b[0], a[1] - b[1]) >= 0.2
    # neither went past where they meet (the later held by the earlier, standing there)
    assert a[1] + 0.5 == pytest.approx(meet, abs=2 * contacts.TOLERANCE)
    assert b[0] - 0.5 == pytest.approx(meet, abs=2 * contacts.TOLERANCE)
    assert events(reports, PlantEvent.CONTACT)


def test_a_robot_stopped_early_stands_in_the_way_of_the_others():
    # robot_0 runs up x = 1 into robot_2 (standing at y = 0.3) and stands at y = 0.1 from
    # t = 0.3 s; robot_1 dashes along y = 0.1 at 2 m/s and meets it standing: at x = 0.8
    w = long_steps(robot_count=3, max_linear_speed=3.0,
                   initial_poses=(1.0, -0.2, math.pi / 2, 0.0, 0.1, 0.0, 1.0, 0.3, 0.0))
    plant = w.base.plant
    reports = one_step(w, (plant, 0, 1.0), (plant, 1, 2.0))
    assert plant.pose(0)[1] == pytest.approx(0.1, abs=2 * contacts.TOLERANCE)
    assert plant.pose(1)[0] == pytest.approx(0.8, abs=2 * contacts.TOLERANCE)
    assert plant.pose(1)[0] <= 0.8
    assert sorted(events(reports, PlantEvent.CONTACT)) == [(0, 'robot_2'), (1, 'robot_0')]


def test_collisions_false_passes_through_as_before():
    w = world_in(wall_grid(), robot_radius=0.2, dt=0.5, initial_pose=(0.5, 0.0, 0.0),
                 cmd_timeout=0.0, collisions=False)
    plant = w.base.plant
    w.tick(T0)
    plant.command(0, (3.0, 0.0, 0.0), T0)
    assert not events([w.tick(T0 + 10 ** 9)], PlantEvent.CONTACT)
    assert plant.pose(0)[0] == pytest.approx(3.5)


def test_overlap_is_the_exact_distance_to_the_cells_square():
    grid = wall_grid()
    # the wall's face at x = 2.0; a disc of radius 0.2 touches at x = 1.8 and overlaps past it
    assert not contacts.grid_overlaps(grid, [1.8], [0.0], 0.2)[0]
    assert contacts.grid_overlaps(grid, [1.8 + 1e-6], [0.0], 0.2)[0]
    # off the end of a wall stub, a corner: exactly the Euclidean distance to it
    cells = np.zeros((40, 40), np.int8)
    cells[20, 20] = 100  # square [1.0, 1.05] x [0.0, 0.05] with origin (0, -1)
    stub = grid_from_cells(cells, RES, (0.0, -1.0, 0.0))
    d = 0.2 / math.sqrt(2)
    assert not contacts.grid_overlaps(stub, [1.05 + d + 1e-9], [0.05 + d + 1e-9], 0.2)[0]
    assert contacts.grid_overlaps(stub, [1.05 + d - 1e-6], [0.05 + d - 1e-6], 0.2)[0]


def test_spawning_into_a_wall_is_refused_and_changes_nothing():
    w = world_in(wall_grid(), robot_radius=0.2)
    before = len(w.entities)
    reply = w.spawn('r', (2.0, 0.0, 0.0), Q0, uri=URI_PREFIX + 'differential', t_ns=T0)
    assert reply.code is Code.INVALID_POSE and 'wall' in reply.message
    assert len(w.entities) == before
    assert w.spawn('r', (1.0, 0.0, 0.0), Q0, uri=URI_PREFIX + 'differential', t_ns=T0).ok


def test_load_and_unload_world_clear_the_scene():
    w = World(config(robot_count=3), yaml.safe_load, T0)
    assert w.spawn('extra', (0.0, 0.0, 0.0), Q0, uri=URI_PREFIX + 'omni', t_ns=T0).ok
    grid = wall_grid()
    reply = w.load_world(grid)
    assert reply.ok and w.grid is grid and not w.entities and w.state == SimState.STOPPED
    assert len(reply.removed) == 4 and len(w.groups) == 1
    assert w.reset(0, T0).ok and not w.entities  # launched robots are not brought back
    assert w.unload_world().ok and w.grid is None
    assert w.unload_world().code is Code.NO_WORLD_LOADED


def test_a_map_under_robots_in_its_walls_is_refused_by_name():
    w = World(config(robot_count=3, formation_spacing=1.0, formation_columns=3,
                     robot_radius=0.1), yaml.safe_load, T0)
    reply = w.load_world(wall_grid(), clear=False)
    assert reply.code is Code.INVALID_POSE and "robot 'robot_2'" in reply.message
    assert w.grid is None and len(w.entities) == 3 and w.state is SimState.PLAYING
    w.delete('robot_2')
    assert w.load_world(wall_grid(), clear=False).ok and len(w.entities) == 2


def test_footprints_follow_their_robots_and_discs_hold_them():
    w = World(config(robot_count=2, initial_poses=(1.0, 2.0, math.pi / 2, 5.0, 5.0, 0.0),
                     footprint='[[0.3, 0.2], [0.3, -0.2], [-0.3, -0.2], [-0.3, 0.2]]'),
              yaml.safe_load, T0)
    shapes = contacts.footprints(w.groups)
    assert shapes.shape == (2, 4, 2)
    assert np.allclose(shapes[0], [[0.8, 2.3], [1.2, 2.3], [1.2, 1.7], [0.8, 1.7]])
    _, x, y, radius = contacts.bodies(w.groups)
    assert radius.tolist() == pytest.approx([math.hypot(0.3, 0.2)] * 2)
    assert contacts.footprints(World(config(), yaml.safe_load, T0).groups) is None
    assert config(robot_radius=0.4).footprint_radius() == 0.4
    assert config().footprint_radius() == pytest.approx(0.5 * math.hypot(0.3, 0.2))  # the body


def test_a_bad_footprint_is_refused_by_its_spec():
    from mobile_robot_kinematics.core.parameters import footprint_reason
    assert footprint_reason('') is None
    assert 'points' in footprint_reason('[[0, 0], [1, 0]]')
    assert "'[[x0, y0]" in footprint_reason('[[0, 0], [1, 0], oops')
    assert 'finite' in footprint_reason('[[0, 0], [1, 0], [1, NaN]]')
