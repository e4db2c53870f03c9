"""The core World without ROS: entities, groups, spawn, delete, state, pause, step and reset."""

import math

from mobile_robot_kinematics.core.parameters import simulator_defaults as config
from mobile_robot_kinematics.core.resources import URI_PREFIX
from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.core.world import Code, Entity, Scope, SimState, Time, World
import pytest
import yaml


Q0 = (0.0, 0.0, 0.0, 1.0)
DT = 100_000_000
T0 = 100 * 10 ** 9


def world(**values):
    """Return a World of config(values) that reads YAML and can reset its time to T0."""
    return World(config(**values), yaml.safe_load, T0)


def spawn(w, name='', uri=URI_PREFIX + 'differential', resource='', namespace='',
          position=(0.0, 0.0, 0.0), orientation=Q0, frame='', renaming=False, t_ns=T0):
    """Spawn through the World's one request, with defaults."""
    return w.spawn(name, position, orientation, frame=frame, allow_renaming=renaming, uri=uri,
                   resource_string=resource, namespace=namespace, t_ns=t_ns)


def snapshot(w):
    """Return everything a refused request must leave as it was."""
    return ([(e.name, e.scope, e.row, e.start, e.spawned, id(e.group)) for e in
             w.entities.values()],
            [(id(g), g.plant.count, g.plant.eta.tolist(), g.plant.zeta.tolist(),
              [e.name for e in g.entities]) for g in w.groups],
            w.state, w.stepping, w.time_ns)


def test_launched_robots_are_entities_of_one_group():
    """A fleet of three: one group, rows in order, names scoped; the single robot is 'robot'."""
    w = world(robot_count=3, formation_spacing=2.0)
    assert list(w.entities) == ['robot_0', 'robot_1', 'robot_2'] and len(w.groups) == 1
    assert [e.row for e in w.base.entities] == [0, 1, 2]
    assert w.entities['robot_2'].pose == (0.0, 2.0, 0.0)  # 2 columns: ceil(sqrt(3))
    assert w.entities['robot_1'].frames == ('robot_1/odom', 'robot_1/base_link')
    single = world()
    robot = single.entities['robot']
    assert (robot.scope, robot.label, robot.frames) == ('', '', ('odom', 'base_link'))
    assert single.state == SimState.PLAYING and single.may_tick


def test_hundred_robots_of_four_drives_spawned_and_deleted_leave_nothing():
    """100 spawned into groups by drive, then deleted: the world is as launched."""
    w = world(robot_count=10)
    before = snapshot(w)
    drives = ('body', 'differential', 'mecanum', 'omni')
    for i in range(100):
        reply = spawn(w, f'extra_{i}', URI_PREFIX + drives[i % 4], position=(0.1 * i, -1, 0))
        assert reply.ok and reply.added == [reply.entity] and reply.publish == [reply.entity]
    assert len(w.entities) == 110 and len(w.groups) == 4
    assert sorted(g.plant.count for g in w.groups) == [25, 25, 25, 35]
    for group in w.groups:
        assert [e.row for e in group.entities] == list(range(group.plant.count))
        assert {e.group.config.drive for e in group.entities} == {group.config.drive}
        for entity in group.entities:
            assert group.plant.pose(entity.row) == pytest.approx(tuple(entity.start))
    dropped = []
    for i in (7, 3, *range(100)):  # 3 and 7 twice: the second time NOT_FOUND
        reply = w.delete(f'extra_{i}')
        assert reply.ok or (i in (3, 7) and reply.code is Code.NOT_FOUND)
        dropped += reply.dropped
    assert len(dropped) == 3 and snapshot(w) == before


def test_rows_follow_a_deleted_robot():
    """Deleting a row moves the rows after it up; each robot keeps its own pose."""
    w = world(robot_count=4, formation_spacing=1.0)
    poses = {name: e.pose for name, e in w.entities.items()}
    assert w.delete('robot_1').ok
    assert [e.name for e in w.base.entities] == ['robot_0', 'robot_2', 'robot_3']
    assert [e.row for e in w.base.entities] == [0, 1, 2] and w.base.plant.count == 3
    assert all(w.entities[n].pose == poses[n] for n in w.entities)


BAD_SPAWNS = [
    ({'uri': '', 'resource': ''}, Code.NO_RESOURCE, 'both uri and resource_string are empty'),
    ({'uri': 'file:///x.urdf'}, Code.UNSUPPORTED_FORMAT, 'spawnable uris'),
    ({'uri': URI_PREFIX + 'tank'}, Code.RESOURCE_PARSE_ERROR, "no drive 'tank'"),
    ({'uri': '', 'resource': '[1, 2]'}, Code.UNSUPPORTED_FORMAT, 'YAML map'),
    ({'uri': '', 'resource': '{a: [1'}, Code.RESOURCE_PARSE_ERROR, 'not YAML'),
    ({'uri': '', 'resource': 'track: 1.0'}, Code.RESOURCE_PARSE_ERROR, "'track' is not"),
    ({'uri': '', 'resource': 'wheel_radius: -1.0'}, Code.RESOURCE_PARSE_ERROR, 'wheel_radius'),
    ({'uri': '', 'resource': 'drive: differential\nholonomic: 3'}, Code.RESOURCE_PARSE_ERROR,
     'wrong type'),
    ({'uri': '', 'resource': '<robot><bad'}, Code.RESOURCE_PARSE_ERROR, 'URDF'),
    ({'uri': '', 'resource': 'x' * (1 << 21)}, Code.RESOURCE_PARSE_ERROR, 'over the limit'),
    ({'name': '1x'}, Code.NAME_INVALID, 'start with a letter'),
    ({'name': ''}, Code.NAME_INVALID, 'allow_renaming is false'),
    ({'name': 'robot_0'}, Code.NAME_NOT_UNIQUE, "'robot_0'"),
    ({'name': 'x', 'namespace': 'bad ns'}, Code.NAMESPACE_INVALID, 'bad ns'),
    ({'name': 'x', 'namespace': '/'}, Code.NAMESPACE_INVALID, 'root'),
    ({'name': 'x', 'namespace': 'a//b'}, Code.NAMESPACE_INVALID, "repeated '/'"),
    ({'name': 'x', 'namespace': 'team/1b'}, Code.NAMESPACE_INVALID, 'starts with a number'),
    ({'name': 'x', 'namespace': 'robot_1'}, Code.NAMESPACE_INVALID, "of 'robot_1'"),
    ({'name': 'x', 'frame': 'map'}, Code.INVALID_POSE, "unknown frame 'map'"),
    ({'name': 'x', 'orientation': (0.0, 0.0, 0.0, 2.0)}, Code.INVALID_POSE, 'unit quaternion'),
    ({'name': 'x', 'position': (math.nan, 0.0, 0.0)}, Code.INVALID_POSE, 'not finite'),
    ({'name': 'x', 'uri': '', 'resource': 'drive: omni\nomni_angles: [0.0, 0.0, 0.0]'},
     Code.RESOURCE_PARSE_ERROR, 'omni'),
]


@pytest.mark.parametrize('fields, code, words', BAD_SPAWNS)
def test_every_refused_spawn_has_its_code_and_changes_nothing(fields, code, words):
    """Each bad request: its code, a message naming what was wrong, the world untouched."""
    w = world(robot_count=2)
    assert spawn(w, 'first').ok
    before = snapshot(w)
    reply = spawn(w, **{'name': 'x', **fields})
    assert reply.code is code and words in reply.message, reply.message
    assert reply.entity is None and not reply.added and snapshot(w) == before


def test_other_refused_requests_change_nothing():
    """delete, state, set_state, step and reset refusals: their codes, the world untouched."""
    w = world()
    before = snapshot(w)
    checks = [
        (w.delete('nobody'), Code.NOT_FOUND, "'nobody'"),
        (w.entity_state('nobody'), Code.NOT_FOUND, "'nobody'"),
        (w.set_entity_state('nobody', (0, 0, 0), Q0, t_ns=T0), Code.NOT_FOUND, ''),
        (w.set_entity_state('robot', (0, 0, 0), Q0, frame='map', t_ns=T0), Code.INVALID_POSE,
         'map'),
        (w.set_entity_state('robot', (0, 0, 0), Q0, twist=(math.inf, 0, 0), t_ns=T0),
         Code.OPERATION_FAILED, 'not finite'),
        (w.set_state(9, T0), Code.OPERATION_FAILED, 'unknown state 9'),
        (w.set_state(SimState.NO_WORLD, T0), Code.FEATURE_UNSUPPORTED, 'NO_WORLD'),
        (w.set_state(SimState.PLAYING, T0), Code.ALREADY_IN_TARGET_STATE, 'PLAYING'),
        (w.step(3), Code.OPERATION_FAILED, 'PLAYING'),
        (w.reset(8, T0), Code.FEATURE_UNSUPPORTED, 'unknown scope bits'),
    ]
    for reply, code, words in checks:
        assert reply.code is code and words in reply.message, (code, reply.message)
    assert snapshot(w) == before
    w.set_state(SimState.PAUSED, T0)
    assert w.step(0).code is Code.OPERATION_FAILED and w.stepping is None
    node_clock = World(config(), yaml.safe_load, None)
    only_time = node_clock.reset(Scope.TIME, T0)
    assert only_time.code is Code.FEATURE_UNSUPPORTED and 'publish_clock' in only_time.message
    node_clock.time_source(None, pausable=False)  # a caller gives each tick's time
    assert node_clock.set_state(SimState.PAUSED, T0).code is Code.STATE_TRANSITION_ERROR
    assert node_clock.step(1).code is Code.OPERATION_FAILED


def test_pause_and_step_counts():
    """Paused, the time stands at the latest tick; a step of n is n ticks, told one by one."""
    w = world()
    for k in range(3):
        w.tick(T0 + k * DT)
    reply = w.set_state(SimState.PAUSED, T0 + 2 * DT + 5)
    assert reply.ok and reply.time == (Time.PAUSE,) and w.time_ns == T0 + 2 * DT
    assert not w.may_tick
    progress, done = [], []
    reply = w.step(4, lambda c, r: progress.append((c, r)), done.append)
    assert reply.ok and reply.time == (Time.STEP,) and w.may_tick
    assert w.step(1).code is Code.OPERATION_FAILED  # one at a time
    for k in range(4):
        w.tick(w.time_ns + DT)
        w.count_step()
    assert progress == [(1, 3), (2, 2), (3, 1), (4, 0)] and done == [False]
    assert w.stepping is None and w.state == SimState.PAUSED and w.time_ns == T0 + 6 * DT
    w.step(100, on_done=done.append)
    assert w.set_state(SimState.PLAYING, T0).time == (Time.RESUME,) and done == [False, True]


def test_set_state_stopped_and_quitting():
    """STOPPED resets all (time too) and stays paused; QUITTING asks to quit."""
    w = world(initial_pose=(1.0, 0.0, 0.0))
    assert spawn(w, 'extra').ok
    w.tick(T0)
    w.base.plant.command(0, (0.3, 0.0, 0.0), T0)
    w.tick(T0 + 5 * DT)
    reply = w.set_state(SimState.STOPPED, T0 + 5 * DT)
    assert reply.ok and reply.time == (Time.PAUSE, Time.RESTART)
    assert [e.name for e in reply.removed] == ['extra'] and list(w.entities) == ['robot']
    assert w.entities['robot'].pose == (1.0, 0.0, 0.0) and w.time_ns == T0
    assert w.set_state(SimState.QUITTING, T0).ok and w.quit_requested


def test_reset_scopes():
    """TIME rebases, STATE puts robots back, SPAWNED removes spawned robots, ALL relaunches."""
    w = world(initial_pose=(0.5, 0.0, 0.0))
    w.tick(T0)
    assert spawn(w, 's', position=(3.0, 0.0, 0.0)).ok
    w.base.plant.command(0, (1.0, 0.0, 0.0), T0)
    w.tick(T0 + 4 * DT)
    moved = w.entities['robot'].pose
    reply = w.reset(Scope.TIME, T0 + 4 * DT)
    assert reply.time == (Time.RESTART,) and w.time_ns == T0
    assert w.entities['robot'].pose == moved and w.base.plant.time_ns == T0
    reply = w.reset(Scope.STATE, T0)
    assert reply.publish_all and w.entities['robot'].pose == (0.5, 0.0, 0.0)
    assert w.entities['robot'].twist == (0.0, 0.0, 0.0) and 's' in w.entities
    reply = w.reset(Scope.SPAWNED, T0)
    assert [e.name for e in reply.removed] == ['s'] and len(reply.dropped) == 1
    assert list(w.entities) == ['robot'] and len(w.groups) == 1
    assert w.delete('robot').ok and list(w.entities) == []
    reply = w.reset(Scope.DEFAULT, T0)  # as if launched again
    assert [e.name for e in reply.added] == ['robot'] and w.entities['robot'].row == 0
    node_clock = World(config(), yaml.safe_load, None)
    both = node_clock.reset(Scope.TIME | Scope.STATE, T0)
    assert both.ok and 'time not reset' in both.message and not both.time


def test_entity_state_and_teleport():
    """The ground truth in the world frame; set_entity_state teleports and holds the twist."""
    w = world()
    w.tick(T0)
    half = (0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
    reply = w.set_entity_state('robot', (1.0, 2.0, 0.0), half, frame='odom',
                               twist=(0.0, 0.5, 0.1), t_ns=T0)
    assert reply.ok and 'acceleration is ignored' in reply.message
    stamp, eta, twist = w.entity_state('robot').state
    assert stamp == T0 and eta == pytest.approx((1.0, 2.0, math.pi / 2), abs=1e-15)
    assert twist == pytest.approx((0.0, 0.5, 0.1), abs=1e-15)
    assert w.entities['robot'].twist == pytest.approx((0.5, 0.0, 0.1), abs=1e-15)  # J^T twist


def test_spawn_formats_and_groups():
    """A YAML map and a URDF give their drives and values; equal values share a group."""
    w = world()
    yaml_robot = spawn(w, 'mec', uri='', resource='drive: mecanum\nwheel_radius: 0.07\n')
    urdf_robot = spawn(w, '', uri='', resource=urdf('omni', wheel_radius=0.09, name='tri'))
    twin = spawn(w, 'twin', uri='', resource='{drive: mecanum, wheel_radius: 0.07}')
    assert yaml_robot.ok and urdf_robot.ok and twin.ok and urdf_robot.entity.name == 'tri'
    assert twin.entity.group is yaml_robot.entity.group and twin.entity.row == 1
    assert urdf_robot.entity.group.config.wheel_radius == 0.09
    assert yaml_robot.entity.group.joint_names[0] == 'front_left_wheel_joint'
    renamed = spawn(w, 'mec', renaming=True)
    assert renamed.entity.name == 'mec_0'
    no_yaml = World(config(), None, T0)
    assert spawn(no_yaml, 'x', uri='', resource='drive: omni').code is Code.UNSUPPORTED_FORMAT


def circle_command(eta):
    """Return a feedback law of the pose alone: what a controller answering odometry sends."""
    x, y, psi = eta
    return (0.5, 0.0, 0.5 + 0.1 * math.sin(psi - math.atan2(y, x)))


def closed_loop(stepped, ticks=60):
    """Run a closed loop of four robots of two drives for ``ticks`` ticks; their poses."""
    w = world(robot_count=2, dt=0.05)
    spawn(w, 'a', URI_PREFIX + 'mecanum', position=(1.0, 0.0, 0.0))
    spawn(w, 'b', URI_PREFIX + 'omni', position=(0.0, 1.0, 0.5))
    if stepped:
        w.set_state(SimState.PAUSED, T0)
    t = T0
    for k in range(ticks):
        if stepped:
            assert w.step(1).ok
        w.tick(t)
        w.count_step()
        for robot in w.entities.values():
            robot.group.plant.command(robot.row, circle_command(robot.pose), t)
        t += DT // 2
    return [(name, robot.pose, robot.twist) for name, robot in w.entities.items()]


def test_stepped_loop_equals_the_played_loop_bit_for_bit():
    """Stepping one tick at a time gives the played loop's poses exactly; it moved."""
    played, stepped = closed_loop(False), closed_loop(True)
    assert stepped == played
    assert played[0][1] != (0.0, 0.0, 0.0)


def test_entity_record_is_the_one_place():
    """An Entity knows its group and row; a removed one knows neither."""
    w = world(robot_count=2)
    robot = w.entities['robot_1']
    assert isinstance(robot, Entity) and robot.group is w.base and robot.row == 1
    w.delete('robot_1')
    assert robot.group is None and robot.row is None
