"""The pytest kit (mobile_robot_kinematics.testing): every method, determinism, bad use."""

import math
import sys

from geometry_msgs.msg import Twist, Vector3
from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.testing import CLOCK_START, SimWorld
from nav_msgs.msg import Odometry
import pytest
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

sys.path.insert(0, __file__.rsplit('/test/', 1)[0] + '/examples')
from go_to_goal import GoToGoal  # noqa: E402, I100  the example, as its test imports it


class TimerDriver(Node):
    """A user node commanding from its own timer (0.2 s: two ticks), from the last odometry."""

    def __init__(self, **kwargs):
        """Subscribe odom, publish cmd_vel every 0.2 s of the node clock."""
        super().__init__('timer_driver', **kwargs)
        self.odom = None
        self.create_subscription(Odometry, 'odom', self.on_odom, 10)
        self.pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.create_timer(0.2, self.on_timer)

    def on_odom(self, msg):
        """Keep the latest odometry."""
        self.odom = msg

    def on_timer(self):
        """Turn toward +y while driving, faster the further along x the robot is."""
        x = self.odom.pose.pose.position.x if self.odom else 0.0
        self.pub.publish(Twist(linear=Vector3(x=0.3), angular=Vector3(z=0.5 * x)))


class Raising(Node):
    """A user node whose odometry callback raises."""

    def __init__(self, **kwargs):
        """Subscribe odom."""
        super().__init__('raising', **kwargs)
        self.create_subscription(Odometry, 'odom', self.on_odom, 10)

    def on_odom(self, msg):
        """Fail."""
        raise ZeroDivisionError('a bug in the user node')


def scenario(world, node_class, seconds=10.0):
    """Run one robot with one user node; return the history arrays."""
    robot = world.add_robot(cmd_timeout=0.5)
    world.add_node(node_class)
    world.advance(seconds)
    return robot.history


@pytest.mark.parametrize('node_class', [GoToGoal, TimerDriver])
@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_two_runs_are_bit_identical(ros_context, node_class, executor_name):
    """An odometry-driven node and a timer-driven one: the same poses, bit for bit, twice."""
    runs = []
    for _ in range(2):
        world = SimWorld(ros_context, executor_name)
        try:
            runs.append(scenario(world, node_class))
        finally:
            world.close()
    assert runs[0].t.size == 101 and runs[0].t[0] == CLOCK_START
    assert (runs[0].t == runs[1].t).all() and (runs[0].eta == runs[1].eta).all()
    assert abs(runs[0].eta[-1, :2]).max() > 0.5  # it did move


def test_add_robot_pose_twist_history_and_node(sim):
    """A robot handle: pose, twist, history of every tick, the SimulatorNode."""
    robot = sim.add_robot('r1', initial_pose=[1.0, 2.0, 0.0], cmd_timeout=0.0)
    assert robot.node.get_namespace() == '/r1' and robot.pose == (1.0, 2.0, 0.0)
    assert robot.node.get_parameter('use_sim_time').value is True
    sim.publish('/r1/cmd_vel', Twist(linear=Vector3(x=0.5)))
    sim.advance(1.0)
    assert robot.twist == (0.5, 0.0, 0.0)
    assert robot.pose[0] == pytest.approx(1.5, abs=1e-9)
    history = robot.history
    assert history.t.shape == (11,) and history.eta.shape == (11, 3)
    assert history.t[-1] - history.t[0] == pytest.approx(1.0)
    assert history.eta[-1, 0] == robot.pose[0]


def test_time_advances_by_whole_ticks_and_clock_reaches_every_node(sim):
    """advance() rounds to whole ticks; sim.time is the simulated time; /clock is recorded."""
    sim.add_robot(dt=0.05)
    clocks = sim.record('/clock', Clock)
    user = sim.add_node(TimerDriver)
    sim.advance(0.5)
    assert sim.time == pytest.approx(CLOCK_START + 0.5)
    sim.advance(0.07)  # 1.4 ticks: one
    assert sim.time == pytest.approx(CLOCK_START + 0.55)
    assert len(clocks) == 1 + 10 + 1
    assert user.get_clock().now().nanoseconds == int(round(sim.time * 1e9))


def test_a_command_at_the_first_tick_applies_and_times_out(sim):
    """Whatever the start, a command sent at the first tick moves the robot for cmd_timeout."""
    robot = sim.add_robot(cmd_timeout=0.5)
    sim.advance(0.0)  # the first tick
    sim.publish('cmd_vel', Twist(linear=Vector3(x=1.0)))
    sim.advance(2.0)
    assert robot.pose[0] == pytest.approx(0.5, abs=1e-9)
    assert robot.twist == (0.0, 0.0, 0.0) and robot.node.timeouts == 1


def test_add_node_and_record(sim):
    """add_node constructs the user's class with use_sim_time and the parameters given."""
    sim.add_robot()
    node = sim.add_node(ControllerNode, trajectory='circle', size=0.5, period=4.0,
                        trigger='odometry')
    assert node.get_parameter('use_sim_time').value is True
    references = sim.record('controller/reference', Odometry)
    sim.run_until(lambda: node.tracker.state is State.TRACKING, timeout=2.0)
    sim.advance(1.0)
    assert len(references) >= 10


def test_run_until_fails_saying_what_and_where(sim):
    """After ``timeout`` simulated seconds: an AssertionError naming the wait and the robots."""
    sim.add_robot('r7')
    start = sim.time

    def never():
        return False
    with pytest.raises(AssertionError) as error:
        sim.run_until(never, timeout=1.5)
    assert 'never still false after 1.5 s of simulated time' in str(error.value)
    assert 'r7 at x=0.0000 y=0.0000 psi=0.0000' in str(error.value)
    assert sim.time - start == pytest.approx(1.5, abs=0.11)


def test_sixty_simulated_seconds_reach_a_far_goal(sim):
    """One robot (dt 0.1) and one user node for 60 s of simulated time (its speed: make bench)."""
    robot = sim.add_robot()
    sim.add_node(GoToGoal, goal=[3.0, -2.0])
    sim.advance(60.1)
    assert math.hypot(robot.pose[0] - 3.0, robot.pose[1] + 2.0) < 0.02


@pytest.mark.parametrize('call, error, message', [
    (lambda s: s.add_robot(dt=-1.0), ParameterError, "parameter 'dt': must be in"),
    (lambda s: s.add_robot(drive='tank'), ParameterError, "parameter 'drive': must be one of"),
    (lambda s: s.add_node(int), TypeError, 'is not an rclpy Node class'),
    (lambda s: s.add_node(object()), TypeError, 'is not an rclpy Node class'),
    (lambda s: s.run_until(lambda: True, timeout=0.0), ValueError, 'timeout must be'),
    (lambda s: s.run_until(lambda: True, timeout=-1.0), ValueError, 'timeout must be'),
    (lambda s: s.advance(-0.1), ValueError, 'advance: seconds must be a finite number >= 0'),
    (lambda s: s.advance(float('nan')), ValueError, 'advance: seconds must be'),
])
def test_bad_use_gets_one_clear_error(sim, call, error, message):
    """Each misuse raises one clear error naming it."""
    with pytest.raises(error) as raised:
        call(sim)
    assert message in str(raised.value)


def test_robots_of_one_world_share_dt(sim):
    """A second robot with another dt is refused: every robot ticks together."""
    sim.add_robot('a', dt=0.1)
    with pytest.raises(ValueError, match='differs from the world dt'):
        sim.add_robot('b', dt=0.05)


@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_a_user_node_that_raises_fails_the_test(ros_context, executor_name):
    """The exception from the user's callback comes out of advance(), not a hang."""
    world = SimWorld(ros_context, executor_name)
    try:
        world.add_robot()
        world.add_node(Raising)
        with pytest.raises(ZeroDivisionError, match='a bug in the user node'):
            world.advance(1.0)
    finally:
        world.close()


@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_teardown_runs_no_callback_on_a_destroyed_entity(executor_name):
    """Worlds torn down mid-run, a timer due at every tick: close() never raises InvalidHandle."""
    import rclpy
    from rclpy.context import Context
    # One context (one DDS participant) for all: Fast DDS can hang destroying a participant
    # while its discovery listener runs, which twenty contexts in a row made likely here.
    context = Context()
    rclpy.init(context=context)
    try:
        for k in range(20):
            world = SimWorld(context, executor_name)
            try:
                world.add_robot(dt=0.05)
                world.add_node(TimerDriver)
                world.add_node(GoToGoal)
                world.advance(0.05 * (k % 4))
            finally:
                world.close()
                world.close()  # twice: harmless
    finally:
        context.try_shutdown()


class Spawner(Node):
    """A user node with a client of the simulator's spawn_entity service."""

    def __init__(self, **kwargs):
        """Make the client."""
        super().__init__('spawner', **kwargs)
        from simulation_interfaces.srv import SpawnEntity
        self.client = self.create_client(SpawnEntity, '/simulator/spawn_entity')


def test_simulation_services_are_off_unless_asked(sim):
    """The world adds and ticks robots itself: a robot offers no standard's services idle."""
    robot = sim.add_robot()
    assert not robot.node.world_services
    assert not [s for s in robot.node.services if s.srv_name.endswith('spawn_entity')]
    spawner = sim.add_node(Spawner)
    with pytest.raises(AssertionError, match='/simulator/spawn_entity is not offered'):
        sim.call(spawner.client, spawner.client.srv_type.Request(), timeout=0.3)


@pytest.mark.parametrize('executor_name', ['single_threaded', 'events'])
def test_asked_for_the_services_answer_through_call(ros_context, executor_name):
    """simulation_services=True: sim.call spawns a robot at the current simulated time."""
    from mobile_robot_kinematics.core.resources import URI_PREFIX
    world = SimWorld(ros_context, executor_name)
    try:
        robot = world.add_robot(simulation_services=True)
        spawner = world.add_node(Spawner)
        world.advance(0.5)
        request = spawner.client.srv_type.Request(name='second', uri=URI_PREFIX + 'differential')
        request.initial_pose.pose.position.x = 2.0
        response = world.call(spawner.client, request)
        assert response.result.result == response.result.RESULT_OK, response.result
        assert response.entity_name == 'second' and 'second' in robot.node.entities
        world.advance(0.5)
        assert world.time == pytest.approx(CLOCK_START + 1.0)
    finally:
        world.close()


def test_a_message_of_another_type_is_refused_not_recorded(sim, tmp_path):
    """A world node publishing the wrong type gets rclpy's TypeError; the bag holds only Twists."""
    sim.add_robot()
    user = sim.add_node(TimerDriver)
    commands = sim.record('cmd_vel', Twist)
    sim.advance(0.4)
    with pytest.raises(TypeError):
        user.pub.publish(Odometry())
    sim.advance(0.2)
    counts = sim.record_bag(str(tmp_path / 'bag'), topics=['cmd_vel'])
    assert len(commands) >= 3 and counts == {'/cmd_vel': len(commands)}
    assert all(isinstance(msg, Twist) for msg in commands)
