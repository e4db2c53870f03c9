"""The simulation standard's services and action on the simulator, through real rclpy clients."""

import math

from helpers import spin_until
from mobile_robot_kinematics.core.resources import URI_PREFIX
from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.ros.simulation_services import SERVICES
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import pytest
from sim_client import Client, spawn_msg
from simulation_interfaces import action as sim_action, msg as sim_msg, srv as sim_srv


R = sim_msg.Result
SPAWN = sim_srv.SpawnEntity.Response
STATE = sim_msg.SimulationState


def asked(**fields):
    """Return the fields of a request (the table's rows)."""
    return fields


def yaw(q):
    """Return the yaw of a geometry_msgs Quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@pytest.fixture
def client(probe, executor):
    """Return a Client of /simulator/ services."""
    return Client(probe, executor)


def odometry(probe, executor, topic):
    """Return the list that fills with the Odometry on ``topic``."""
    messages = []
    probe.create_subscription(Odometry, topic, messages.append, 100)
    return messages


def test_features_list_what_works(make_node, client):
    """GetSimulatorFeatures: exactly the supported features and both spawn formats."""
    F = sim_msg.SimulatorFeatures
    expected = {F.SPAWNING, F.DELETING, F.ENTITY_CATEGORIES, F.SPAWNING_RESOURCE_STRING,
                F.ENTITY_STATE_GETTING, F.ENTITY_STATE_SETTING, F.ENTITY_INFO_GETTING,
                F.SPAWNABLES, F.SIMULATION_RESET, F.SIMULATION_RESET_STATE,
                F.SIMULATION_RESET_SPAWNED, F.SIMULATION_STATE_GETTING,
                F.SIMULATION_STATE_SETTING, F.SIMULATION_STATE_PAUSE, F.STEP_SIMULATION_SINGLE,
                F.STEP_SIMULATION_MULTIPLE, F.STEP_SIMULATION_ACTION, F.SPAWNING_ENTITIES,
                F.WORLD_LOADING, F.WORLD_RESOURCE_STRING, F.WORLD_UNLOADING,
                F.WORLD_INFO_GETTING, F.AVAILABLE_WORLDS}
    node = make_node(SimulatorNode)
    features = client('get_simulator_features', sim_srv.GetSimulatorFeatures).features
    assert set(features.features) == expected  # the node clock: no reset of time
    assert list(features.spawn_formats) == ['yaml', 'urdf']
    node.destroy_node()
    make_node(SimulatorNode, publish_clock=True)
    features = client('get_simulator_features', sim_srv.GetSimulatorFeatures).features
    assert set(features.features) == expected | {F.SIMULATION_RESET_TIME}


def test_services_can_be_switched_off(make_node, probe, executor):
    """simulation_services false: none of the standard's services is offered."""
    make_node(SimulatorNode, simulation_services=False, namespace='bare')
    make_node(SimulatorNode, namespace='full')
    assert spin_until(executor, lambda: '/full/simulator/step_simulation' in dict(
        probe.get_service_names_and_types()))
    names = dict(probe.get_service_names_and_types())
    assert '/bare/simulator/reset' in names
    assert not any(n.startswith('/bare/simulator/') and n.rsplit('/', 1)[1] in SERVICES
                   for n in names)


def test_entities_are_named_and_filtered(make_node, client):
    """The single robot is entity_name; a fleet's robots their names; a POSIX ERE filters."""
    node = make_node(SimulatorNode, robot_count=12)
    assert client.entities() == [f'robot_{i}' for i in range(12)]
    assert client.entities('^robot_1[01]$') == ['robot_10', 'robot_11']
    assert client.entities('_(3|5)$') == ['robot_3', 'robot_5']
    bad = client('get_entities', sim_srv.GetEntities,
                 filters=sim_msg.EntityFilters(filter='robot_('))
    assert bad.result.result == R.RESULT_OPERATION_FAILED and 'robot_(' in bad.result.error_message
    tags = client('get_entities', sim_srv.GetEntities,
                  filters=sim_msg.EntityFilters(tags=sim_msg.TagsFilter(tags=['red'])))
    assert tags.result.result == R.RESULT_FEATURE_UNSUPPORTED
    bounds = client('get_entities', sim_srv.GetEntities, filters=sim_msg.EntityFilters(
        bounds=sim_msg.Bounds(type=sim_msg.Bounds.TYPE_SPHERE)))
    assert bounds.result.result == R.RESULT_FEATURE_UNSUPPORTED
    C = sim_msg.EntityCategory
    objects = client('get_entities', sim_srv.GetEntities, filters=sim_msg.EntityFilters(
        categories=[C(category=C.CATEGORY_OBJECT)]))
    assert objects.result.result == R.RESULT_OK and list(objects.entities) == []
    robots = client('get_entities', sim_srv.GetEntities, filters=sim_msg.EntityFilters(
        categories=[C(category=C.CATEGORY_OBJECT), C(category=C.CATEGORY_ROBOT)]))
    assert len(robots.entities) == 12
    states = client('get_entities_states', sim_srv.GetEntitiesStates,
                    filters=sim_msg.EntityFilters(filter='robot_1$'))
    assert list(states.entities) == ['robot_1']
    assert states.states[0].pose.position.x == node.plant.pose(1)[0]
    node.destroy_node()
    make_node(SimulatorNode, entity_name='rover')
    assert client.entities() == ['rover']
    info = client('get_entity_info', sim_srv.GetEntityInfo, entity='rover')
    assert info.info.category.category == C.CATEGORY_ROBOT
    assert 'drive body' in info.info.description


def test_spawnables_are_the_drives(make_node, client):
    """The spawnables: a uri per built-in drive; unknown sources are named, not fatal."""
    make_node(SimulatorNode)
    response = client('get_spawnables', sim_srv.GetSpawnables, sources=['/opt/models'])
    assert [s.uri for s in response.spawnables] == [
        URI_PREFIX + d for d in ('body', 'differential', 'skid_steer', 'mecanum', 'omni')]
    assert response.result.result == R.RESULT_OK
    assert '/opt/models' in response.result.error_message
    assert 'wheel_radius 0.05' in response.spawnables[1].description


def test_spawned_robot_lives_under_its_namespace(make_node, probe, executor, client):
    """A spawned robot: <ns>/odom from <ns>/odom to <ns>/base_link, at its initial pose."""
    node = make_node(SimulatorNode, dt=0.02)
    first = odometry(probe, executor, '/scout/odom')
    response = client.spawn('scout', pose=(1.5, -2.0, 0.5))
    assert response.result.result == R.RESULT_OK, response.result.error_message
    assert response.entity_name == 'scout'
    assert spin_until(executor, lambda: first)
    msg = first[-1]
    assert (msg.header.frame_id, msg.child_frame_id) == ('scout/odom', 'scout/base_link')
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (1.5, -2.0)
    assert yaw(msg.pose.pose.orientation) == pytest.approx(0.5, abs=1e-12)
    assert client.entities() == ['robot', 'scout']
    names = dict(probe.get_topic_names_and_types())
    assert '/scout/wheel_cmd' in names and '/scout/joint_states' in names  # differential
    assert '/scout/cmd_vel' in names and '/scout/initialpose' in names
    other = client.spawn('other', namespace='team/b', uri=URI_PREFIX + 'body')
    assert other.result.result == R.RESULT_OK
    assert spin_until(executor, lambda: ('/team/b/odom', ['nav_msgs/msg/Odometry'])
                      in probe.get_topic_names_and_types())
    assert [g.config.drive for g in node.groups] == ['body', 'differential']  # body: base
    assert node.plant.count == 2  # 'other' joined the base robot's plant: same config


def test_spawned_robots_of_every_format_and_drive(make_node, probe, executor, client):
    """YAML parameters and a robot_description URDF give the drive and geometry they name."""
    node = make_node(SimulatorNode)
    yaml_robot = client.spawn('mec', uri='', resource='drive: mecanum\nwheel_radius: 0.07\n'
                              'max_linear_speed: 0.5\n')
    assert yaml_robot.result.result == R.RESULT_OK, yaml_robot.result.error_message
    text = urdf('omni', wheel_radius=0.09, base_radius=0.3, omni_angles=(0.0, 90.0, 180.0,
                                                                         270.0), name='tri')
    from_urdf = client.spawn('', uri='', resource=text)
    assert from_urdf.result.result == R.RESULT_OK, from_urdf.result.error_message
    assert from_urdf.entity_name == 'tri'  # the URDF's robot name, the request's being empty
    mec, tri = node.entities['mec'].group, node.entities['tri'].group
    assert (mec.config.drive, mec.config.wheel_radius, mec.config.max_linear_speed) == (
        'mecanum', 0.07, 0.5)
    assert (tri.config.drive, tri.config.wheel_radius, tri.config.base_radius) == (
        'omni', 0.09, 0.3)
    assert tri.plant.drive.wheel_count == 4
    assert tri.joint_names == [f'wheel_{i}_joint' for i in range(4)]
    # Driven through its own cmd_vel: the omni robot strafes (v) as a body twist says.
    from geometry_msgs.msg import Twist
    pub = probe.create_publisher(Twist, '/tri/cmd_vel', 10)
    twist = Twist()
    twist.linear.y = 0.2
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    pub.publish(twist)
    assert spin_until(executor, lambda: tri.plant.twist(0) == pytest.approx((0.0, 0.2, 0.0)))
    assert mec.plant.twist(0) == (0.0, 0.0, 0.0) and node.zeta == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('fields, code, words', [
    (asked(name='robot'), SPAWN.NAME_NOT_UNIQUE, 'already'),
    (asked(name=''), SPAWN.NAME_INVALID, 'empty'),
    (asked(name='9lives'), SPAWN.NAME_INVALID, 'letter'),
    (asked(name='a b'), SPAWN.NAME_INVALID, 'letter'),
    (asked(name='x', namespace='bad ns'), SPAWN.NAMESPACE_INVALID, 'bad ns'),
    (asked(name='x', namespace='/'), SPAWN.NAMESPACE_INVALID, 'root'),
    (asked(name='x', uri='file:///robot.sdf'), SPAWN.UNSUPPORTED_FORMAT, 'robot.sdf'),
    (asked(name='x', uri='', resource='[1, 2]'), SPAWN.UNSUPPORTED_FORMAT, 'YAML map'),
    (asked(name='x', uri=''), SPAWN.NO_RESOURCE, 'empty'),
    (asked(name='x', uri=URI_PREFIX + 'hovercraft'), SPAWN.RESOURCE_PARSE_ERROR, 'hovercraft'),
    (asked(name='x', uri='', resource='drive: [unclosed'), SPAWN.RESOURCE_PARSE_ERROR, 'YAML'),
    (asked(name='x', uri='', resource='colour: red'), SPAWN.RESOURCE_PARSE_ERROR, 'colour'),
    (asked(name='x', uri='', resource='wheel_radius: -1'), SPAWN.RESOURCE_PARSE_ERROR,
     'wheel_radius'),
    (asked(name='x', uri='', resource='drive: omni\nomni_angles: [0, 0, 0]'),
     SPAWN.RESOURCE_PARSE_ERROR, 'omni'),
    (asked(name='x', uri='', resource='<robot name="r"/>'), SPAWN.RESOURCE_PARSE_ERROR,
     'mobile_robot_kinematics'),
    (asked(name='x', uri='', resource='<robot'), SPAWN.RESOURCE_PARSE_ERROR, 'XML'),
    (asked(name='x', uri='', resource='#' * (10 << 20)), SPAWN.RESOURCE_PARSE_ERROR, 'limit'),
    (asked(name='x', pose=(math.nan, 0.0, 0.0)), SPAWN.INVALID_POSE, 'position'),
    (asked(name='x', quaternion=(0.0, 0.0, 0.0, 2.0)), SPAWN.INVALID_POSE, 'quaternion'),
    (asked(name='x', quaternion=(0.0, 0.0, math.nan, 1.0)), SPAWN.INVALID_POSE, 'quaternion'),
    (asked(name='x', frame='map'), SPAWN.INVALID_POSE, 'map'),
])
def test_bad_spawn_requests_are_refused(make_node, client, fields, code, words):
    """Each bad request gets the standard's code and a message; no robot changes."""
    node = make_node(SimulatorNode)
    response = client.spawn(**fields)
    assert response.result.result == code, response.result.error_message
    assert words in response.result.error_message
    assert list(node.entities) == ['robot'] and len(node.groups) == 1
    assert node.plant.count == 1 and node.plant.pose(0) == (0.0, 0.0, 0.0)


def test_renaming_and_namespace_collisions(make_node, client):
    """allow_renaming gives a unique name; a namespace in use is NAMESPACE_INVALID."""
    make_node(SimulatorNode)
    assert client.spawn('robot', renaming=True).entity_name == 'robot_0'
    assert client.spawn('robot', renaming=True).entity_name == 'robot_1'
    assert client.spawn('', renaming=True).entity_name == 'robot_2'
    taken = client.spawn('new', namespace='robot_0')
    assert taken.result.result == SPAWN.NAMESPACE_INVALID
    assert 'robot_0' in taken.result.error_message
    assert client.entities() == ['robot', 'robot_0', 'robot_1', 'robot_2']


def test_spawn_entities_reports_each_request(make_node, client):
    """SpawnEntities: every good request spawns; a bad one fails alone (ENTITIES_SPAWN_FAILED)."""
    make_node(SimulatorNode)
    requests = [spawn_msg('a'), spawn_msg('a'), spawn_msg('b', uri=URI_PREFIX + 'omni')]
    response = client('spawn_entities', sim_srv.SpawnEntities, spawn_requests=requests)
    assert response.result.result == sim_srv.SpawnEntities.Response.ENTITIES_SPAWN_FAILED
    assert [r.result.result for r in response.results] == [
        R.RESULT_OK, SPAWN.NAME_NOT_UNIQUE, R.RESULT_OK]
    assert [r.entity_name for r in response.results] == ['a', '', 'b']
    good = client('spawn_entities', sim_srv.SpawnEntities,
                  spawn_requests=[spawn_msg('c')])
    assert good.result.result == R.RESULT_OK
    assert client.entities() == ['robot', 'a', 'b', 'c']


def test_delete_removes_topics_and_lists(make_node, probe, executor, client):
    """A deleted robot's topics go and it leaves every list; the others keep their rows."""
    node = make_node(SimulatorNode, robot_count=3)
    for name in ('x', 'y'):
        assert client.spawn(name).result.result == R.RESULT_OK
    x_pose = node.entities['y'].group.plant.pose(node.entities['y'].row)
    response = client('delete_entity', sim_srv.DeleteEntity, entity='x')
    assert response.result.result == R.RESULT_OK
    assert client.entities() == ['robot_0', 'robot_1', 'robot_2', 'y']
    assert node.entities['y'].row == 0 and node.entities['y'].group.plant.count == 1
    assert node.entities['y'].group.plant.pose(0) == x_pose

    def gone():
        topics = dict(probe.get_topic_names_and_types())
        return not any(t.startswith('/x/') for t in topics) and '/y/odom' in topics
    assert spin_until(executor, gone)
    assert client('delete_entity', sim_srv.DeleteEntity, entity='robot_1').result.result == \
        R.RESULT_OK
    assert [r.row for r in node.world.base.entities] == [0, 1] and node.plant.count == 2
    missing = client('delete_entity', sim_srv.DeleteEntity, entity='x')
    assert missing.result.result == R.RESULT_NOT_FOUND and "'x'" in missing.result.error_message


def test_entity_state_is_the_ground_truth_in_the_world(make_node, client):
    """GetEntityState: the true pose and the twist in the world frame, with noise on."""
    node = make_node(SimulatorNode, odom_noise=[0.05, 0.0, 0.05], publish_clock=True,
                     speed_factor=100.0)
    client.set_state(STATE.STATE_PAUSED)
    request = sim_msg.EntityState()
    request.pose.orientation.z, request.pose.orientation.w = math.sin(0.3), math.cos(0.3)
    request.pose.position.x = 2.0
    request.twist.linear.x, request.twist.linear.y, request.twist.angular.z = 0.0, 0.4, 0.1
    request.acceleration.linear.x = 5.0
    response = client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=request)
    assert response.result.result == R.RESULT_OK
    assert 'acceleration is ignored' in response.result.error_message
    psi = 0.6
    # The world twist (0, 0.4) in the body frame: u = 0.4 sin psi, v = 0.4 cos psi.
    assert node.zeta == pytest.approx((0.4 * math.sin(psi), 0.4 * math.cos(psi), 0.1), abs=1e-15)
    assert client.step(10).result == R.RESULT_OK
    state = client.entity_state('robot').state
    truth = node.plant.pose(0)
    assert (state.pose.position.x, state.pose.position.y) == truth[:2]
    assert yaw(state.pose.orientation) == pytest.approx(truth[2], abs=1e-12)
    assert state.header.frame_id == 'world'
    assert state.header.stamp.sec * 10 ** 9 + state.header.stamp.nanosec == node.plant.time_ns
    c, s = math.cos(truth[2]), math.sin(truth[2])
    u, v, r = node.zeta
    assert (state.twist.linear.x, state.twist.linear.y) == pytest.approx(
        (c * u - s * v, s * u + c * v), abs=1e-15)
    assert node.plant.odom_eta[0].tolist() != list(truth)  # the odometry drifted: not it
    assert node.plant.odom_covariance(0)[0].any()


def test_set_entity_state_restarts_odometry_there(make_node, client):
    """Set: odometry restarts at the pose with its covariance cleared; bad poses refused."""
    node = make_node(SimulatorNode, odom_noise=[0.05, 0.0, 0.05], publish_clock=True)
    client.set_state(STATE.STATE_PAUSED)
    node.plant.command(0, (0.5, 0.0, 0.2), node.plant.time_ns)
    assert client.step(20).result == R.RESULT_OK
    assert node.plant.odom_covariance(0)[0].any()
    request = sim_msg.EntityState()
    request.pose.position.x, request.pose.position.y = -1.0, 3.0
    response = client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=request)
    assert response.result.result == R.RESULT_OK
    assert node.plant.pose(0) == (-1.0, 3.0, 0.0)
    assert node.plant.odom_eta[0].tolist() == [-1.0, 3.0, 0.0]
    assert not node.plant.odom_covariance(0)[0].any()
    assert node.zeta == (0.0, 0.0, 0.0)  # the request's zero twist is the new command
    for pose, frame, words in (((math.nan, 0.0), '', 'position'), ((0.0, 0.0), 'map', 'map')):
        bad = sim_msg.EntityState()
        bad.header.frame_id = frame
        bad.pose.position.x, bad.pose.position.y = pose
        response = client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=bad)
        assert response.result.result == sim_srv.SetEntityState.Response.INVALID_POSE
        assert words in response.result.error_message
    bad = sim_msg.EntityState()
    bad.pose.orientation.w = 0.5
    response = client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=bad)
    assert response.result.result == sim_srv.SetEntityState.Response.INVALID_POSE
    bad = sim_msg.EntityState()
    bad.twist.angular.z = math.inf
    response = client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=bad)
    assert response.result.result == R.RESULT_OPERATION_FAILED
    assert node.plant.pose(0) == (-1.0, 3.0, 0.0)
    assert client.entity_state('nobody').result.result == R.RESULT_NOT_FOUND


def test_held_twist_times_out_as_a_command(make_node, client):
    """A twist set through SetEntityState is the robot's command until cmd_timeout."""
    node = make_node(SimulatorNode, publish_clock=True, dt=0.1, cmd_timeout=0.5)
    client.set_state(STATE.STATE_PAUSED)
    request = sim_msg.EntityState()
    request.twist.linear.x = 1.0
    client('set_entity_state', sim_srv.SetEntityState, entity='robot', state=request)
    assert client.step(10).result == R.RESULT_OK
    assert node.plant.pose(0)[0] == pytest.approx(0.5, abs=1e-12)  # 0.5 s at 1 m/s, then stop
    assert node.zeta == (0.0, 0.0, 0.0) and node.timeouts == 1


def stamps(messages):
    """Return the stamp in ns of each Odometry message."""
    return [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in messages]


def test_pause_and_step_on_the_simulated_clock(make_node, probe, executor, client):
    """PLAYING at start; paused, the clock stands; a step of n is exactly n ticks of dt."""
    node = make_node(SimulatorNode, publish_clock=True, dt=0.05, speed_factor=20.0)
    messages = odometry(probe, executor, '/odom')
    assert client.state() == STATE.STATE_PLAYING
    assert spin_until(executor, lambda: len(messages) >= 3)
    assert client.set_state(STATE.STATE_PAUSED).result == R.RESULT_OK
    assert client.set_state(STATE.STATE_PAUSED).result == \
        sim_srv.SetSimulationState.Response.ALREADY_IN_TARGET_STATE
    stood = node.time_base.now()
    spin_until(executor, lambda: node.time_base.now() != stood, timeout=0.5)  # a silence
    assert node.time_base.now() == stood
    count = len(messages)
    assert client.step(7).result == R.RESULT_OK
    assert spin_until(executor, lambda: len(messages) == count + 7)
    assert stamps(messages)[count:] == [stood + k * 50_000_000 for k in range(1, 8)]
    assert node.time_base.now() == stood + 7 * 50_000_000 and client.state() == STATE.STATE_PAUSED
    assert client.set_state(STATE.STATE_PLAYING).result == R.RESULT_OK
    playing = client.step(1)
    assert playing.result == R.RESULT_OPERATION_FAILED and 'PLAYING' in playing.error_message
    assert spin_until(executor, lambda: len(messages) > count + 9)
    assert stamps(messages)[count + 7] == stood + 8 * 50_000_000  # the time base continued


def test_pause_on_the_node_clock_stops_the_time_base(make_node, probe, executor, client):
    """Without /clock the paused wall time is never integrated; steps are dt each."""
    node = make_node(SimulatorNode, dt=0.02)
    messages = odometry(probe, executor, '/odom')
    assert spin_until(executor, lambda: len(messages) >= 2)
    node.plant.command(0, (1.0, 0.0, 0.0), node.now())  # held for cmd_timeout (0.5 s)
    client.set_state(STATE.STATE_PAUSED)
    x = node.plant.pose(0)[0]
    frozen = node.time_base.now()
    count = len(messages)
    spin_until(executor, lambda: len(messages) > count, timeout=0.3)  # a silence
    assert len(messages) == count and node.plant.pose(0)[0] == x
    assert client.step(3).result == R.RESULT_OK
    assert node.plant.pose(0)[0] == pytest.approx(x + 0.06, abs=1e-12)
    assert stamps(messages)[-3:] == [frozen + k * 20_000_000 for k in (1, 2, 3)]
    client.set_state(STATE.STATE_PLAYING)
    count = len(messages)
    assert spin_until(executor, lambda: len(messages) > count)
    gap = stamps(messages)[count] - (frozen + 3 * 20_000_000)
    assert 0 < gap < 300_000_000  # the 0.3 s paused were not integrated
    assert node.plant.pose(0)[0] < x + 0.06 + 0.3


def test_simulation_states_and_their_codes(make_node, client):
    """STOPPED resets everything and stays paused; unknown states get a code; QUITTING exits."""
    node = make_node(SimulatorNode, publish_clock=True, initial_pose=[1.0, 0.0, 0.0])
    assert client.spawn('extra').result.result == R.RESULT_OK
    node.plant.command(0, (0.3, 0.0, 0.0), node.time_base.now())
    response = client.set_state(9)
    assert response.result == R.RESULT_OPERATION_FAILED and 'unknown state 9' in \
        response.error_message
    assert client.set_state(STATE.STATE_NO_WORLD).result == R.RESULT_FEATURE_UNSUPPORTED
    assert client.set_state(STATE.STATE_STOPPED).result == R.RESULT_OK
    assert client.state() == STATE.STATE_STOPPED and client.entities() == ['robot']
    assert node.plant.pose(0) == (1.0, 0.0, 0.0) and node.zeta == (0.0, 0.0, 0.0)
    assert node.time_base.now() == int(100.0 * 1e9)
    assert client.set_state(STATE.STATE_PAUSED).result == R.RESULT_OK
    assert client.set_state(STATE.STATE_QUITTING).result == R.RESULT_OK
    assert node.quit_requested and client.state() == STATE.STATE_QUITTING


def test_simulate_steps_action_feedback_and_cancel(make_node, probe, executor, client):
    """The action steps with feedback (completed, remaining); a cancel stops it early."""
    from rclpy.action import ActionClient
    node = make_node(SimulatorNode, publish_clock=True, lockstep=True, dt=0.01)
    action = ActionClient(probe, sim_action.SimulateSteps, '/simulator/simulate_steps')
    assert action.wait_for_server(timeout_sec=20.0)

    def send(steps, feedback):
        future = action.send_goal_async(sim_action.SimulateSteps.Goal(steps=steps),
                                        feedback_callback=lambda f: feedback.append(f.feedback))
        goal = client.wait(future)
        assert goal.accepted
        return goal
    refused = client.wait(send(3, []).get_result_async())
    assert refused.result.result.result == R.RESULT_OPERATION_FAILED  # playing
    client.set_state(STATE.STATE_PAUSED)
    start, feedback = node.time_base.now(), []
    done = client.wait(send(5, feedback).get_result_async())
    assert done.result.result.result == R.RESULT_OK
    assert [(f.completed_steps, f.remaining_steps) for f in feedback] == [
        (1, 4), (2, 3), (3, 2), (4, 1), (5, 0)]
    assert node.time_base.now() == start + 5 * 10_000_000
    # A long run is cancelled after some feedback: it stops after the tick in progress.
    feedback = []
    goal = send(1_000_000, feedback)
    assert spin_until(executor, lambda: len(feedback) >= 3)
    client.wait(goal.cancel_goal_async())
    result = client.wait(goal.get_result_async())
    from action_msgs.msg import GoalStatus
    assert result.status == GoalStatus.STATUS_CANCELED
    ran = (node.time_base.now() - start) // 10_000_000 - 5
    assert feedback[-1].completed_steps == ran and ran < 1_000_000
    assert node.world.stepping is None and client.state() == STATE.STATE_PAUSED


def test_step_while_stepping_and_bad_steps(make_node, client):
    """One step request at a time; 0 steps refused; the first still finishes."""
    make_node(SimulatorNode, publish_clock=True, dt=0.01)
    client.set_state(STATE.STATE_PAUSED)
    first = client.future('step_simulation', sim_srv.StepSimulation, steps=200)
    second = client.step(5)
    zero = client.step(0)
    assert client.wait(first).result.result == R.RESULT_OK
    assert second.result in (R.RESULT_OK, R.RESULT_OPERATION_FAILED)
    if second.result == R.RESULT_OPERATION_FAILED:
        assert 'already stepping' in second.error_message
    assert zero.result == R.RESULT_OPERATION_FAILED and 'at least 1' in zero.error_message


def test_reset_scopes(make_node, probe, executor, client):
    """TIME puts the clock back to clock_start; STATE the robots; SPAWNED removes spawned ones."""
    node = make_node(SimulatorNode, publish_clock=True, dt=0.1, initial_pose=[0.5, 0.0, 0.0])
    client.set_state(STATE.STATE_PAUSED)
    assert client.spawn('s', pose=(3.0, 0.0, 0.0)).result.result == R.RESULT_OK
    spawned = node.entities['s']
    node.plant.command(0, (1.0, 0.0, 0.0), node.time_base.now())
    spawned.group.plant.command(0, (0.0, 0.0, 1.0), node.time_base.now())
    client.step(4)
    start = int(100.0 * 1e9)
    assert node.time_base.now() == start + 4 * 10 ** 8
    moved = node.plant.pose(0)

    def reset(scope):
        return client('reset_simulation', sim_srv.ResetSimulation, scope=scope).result
    Reset = sim_srv.ResetSimulation.Request
    assert reset(Reset.SCOPE_TIME).result == R.RESULT_OK
    assert node.time_base.now() == start and node.plant.pose(0) == moved
    assert reset(Reset.SCOPE_STATE).result == R.RESULT_OK
    assert node.plant.pose(0) == (0.5, 0.0, 0.0) and spawned.group.plant.pose(0) == (3.0, 0, 0)
    assert node.zeta == (0.0, 0.0, 0.0) and 's' in node.entities
    assert reset(Reset.SCOPE_SPAWNED).result == R.RESULT_OK
    assert list(node.entities) == ['robot'] and len(node.groups) == 1
    client.spawn('t')
    client.step(2)
    assert client('delete_entity', sim_srv.DeleteEntity, entity='robot').result.result == \
        R.RESULT_OK
    assert reset(Reset.SCOPE_SPAWNED).result == R.RESULT_OK and list(node.entities) == []
    client.spawn('t')
    assert reset(Reset.SCOPE_DEFAULT).result == R.RESULT_OK  # as if launched again
    assert list(node.entities) == ['robot'] and node.time_base.now() == start
    assert node.plant.pose(0) == (0.5, 0.0, 0.0) and node.entities['robot'].row == 0
    wall = make_node(SimulatorNode, namespace='wall')
    wall_client = Client(probe, executor, '/wall/simulator/')
    only_time = wall_client('reset_simulation', sim_srv.ResetSimulation,
                            scope=Reset.SCOPE_TIME).result
    assert only_time.result == R.RESULT_FEATURE_UNSUPPORTED
    assert 'publish_clock' in only_time.error_message
    del wall


def lockstep_loop(make_node, client, executor, namespace, ticks, stepped):
    """Run a lock-step closed loop for ``ticks`` ticks, played or stepped one by one."""
    from mobile_robot_kinematics.ros.controller_node import ControllerNode
    sim = make_node(SimulatorNode, namespace=namespace, publish_clock=True, lockstep=True,
                    dt=0.05, lockstep_timeout=30.0)
    if stepped:
        assert client.set_state(STATE.STATE_PAUSED).result == R.RESULT_OK
    messages = []
    sim.create_subscription(Odometry, 'odom', messages.append, 1000)
    controller = make_node(ControllerNode, namespace=namespace, use_sim_time=True,
                           trigger='odometry', trajectory='circle', period=2.0, dt=0.05,
                           start_delay=0.0, loop=True)
    if stepped:
        for k in range(ticks):
            assert client.step(1).result == R.RESULT_OK
        sim_ticks = sim.ticks
    else:
        assert spin_until(executor, lambda: sim.ticks >= ticks, timeout=60.0)
        client.set_state(STATE.STATE_PAUSED)
        sim_ticks = sim.ticks
    assert spin_until(executor, lambda: len({*stamps(messages)}) > sim_ticks)
    by_stamp = {}  # the start is published again until the controller answers it
    for stamp, m in zip(stamps(messages), messages):
        by_stamp[stamp] = (m.pose.pose.position.x, m.pose.pose.position.y,
                           m.pose.pose.orientation.z, m.twist.twist.linear.x,
                           m.twist.twist.angular.z)
    for node in (sim, controller):
        executor.remove_node(node)
        node.destroy_node()  # both publish or take /clock: one loop at a time
    return sorted(by_stamp.items())[:ticks]


def test_paused_and_stepped_lockstep_loop_is_bit_identical(make_node, probe, executor):
    """A lock-step closed loop stepped tick by tick gives the odometry of the loop played."""
    played = lockstep_loop(make_node, Client(probe, executor, '/a/simulator/'), executor, 'a',
                           60, stepped=False)
    stepped = lockstep_loop(make_node, Client(probe, executor, '/b/simulator/'), executor, 'b',
                            60, stepped=True)
    assert len(played) == len(stepped) == 60
    assert stepped == played
    assert played[-1][1] != played[0][1]  # it moved


def test_hundred_spawned_and_deleted_leave_nothing(make_node, probe, executor, client):
    """A fleet of 100 with 100 robots spawned and deleted: topics, endpoints, rows as before."""
    import gc
    from mobile_robot_kinematics.core.world import Entity as Robot
    node = make_node(SimulatorNode, robot_count=100, dt=0.05)
    assert spin_until(executor, lambda: node.ticks > 0)

    def endpoints():
        return (len(list(node.publishers)), len(list(node.subscriptions)), len(node.entities),
                len(node.groups), node.plant.count,
                len(node.command_subscriptions()))
    before = endpoints()
    topics_before = {t for t, _ in probe.get_topic_names_and_types()}
    gc.collect()
    robots_before = sum(isinstance(o, Robot) for o in gc.get_objects())
    drives = ('body', 'differential', 'mecanum', 'omni')
    requests = [spawn_msg(f'extra_{i}', URI_PREFIX + drives[i % 4], pose=(i * 0.1, -1.0, 0.0))
                for i in range(100)]
    response = client('spawn_entities', sim_srv.SpawnEntities, spawn_requests=requests)
    assert response.result.result == R.RESULT_OK
    assert len(node.entities) == 200 and len(node.groups) == 4
    assert spin_until(executor, lambda: '/extra_99/odom' in dict(
        probe.get_topic_names_and_types()))
    for i in range(100):
        future = client.future('delete_entity', sim_srv.DeleteEntity, entity=f'extra_{i}')
        assert client.wait(future).result.result == R.RESULT_OK
    assert endpoints() == before

    def extra():
        return [t for t, _ in probe.get_topic_names_and_types() if t.startswith('/extra_')]
    assert spin_until(executor, lambda: not extra()), extra()
    fleet = {t for t in topics_before if t.startswith('/robot_')}
    assert len(fleet) == 300 and fleet <= {t for t, _ in probe.get_topic_names_and_types()}
    gc.collect()
    assert sum(isinstance(o, Robot) for o in gc.get_objects()) == robots_before
    ticks = node.ticks
    assert spin_until(executor, lambda: node.ticks > ticks + 2)  # and it still ticks
