"""SimulatorNode spun in-process: the lecture's run, timing, commands, poses, parameters."""

import math
import time

from geometry_msgs.msg import PoseWithCovarianceStamped, Twist, TwistStamped, Vector3
from helpers import SimClock, spin_until
from mobile_robot_kinematics.ros import conversions
from mobile_robot_kinematics.ros.conversions import quaternion_to_yaw
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.time import Time
from std_srvs.srv import Trigger


LECTURE_POSE = [0.0, 0.0, math.pi / 4]


def twist(u=0.0, v=0.0, r=0.0):
    """Return a Twist carrying zeta = (u, v, r)."""
    return Twist(linear=Vector3(x=float(u), y=float(v)), angular=Vector3(z=float(r)))


class Probe:
    """A test node's publishers and an odometry recorder for one simulator namespace."""

    def __init__(self, node, namespace='', stamped=False):
        """Create the publishers and the odometry subscription under ``namespace``."""
        prefix = f'{namespace}/' if namespace else ''
        self.node = node
        self.cmd = node.create_publisher(TwistStamped if stamped else Twist,
                                         f'{prefix}cmd_vel', 10)
        self.pose = node.create_publisher(PoseWithCovarianceStamped, f'{prefix}initialpose', 10)
        self.odom = []
        self.odom_sub = node.create_subscription(Odometry, f'{prefix}odom', self.odom.append, 100)

    def wait_for_odom_publisher(self, executor):
        """Spin until the odometry subscription is matched with the simulator's publisher."""
        assert spin_until(executor, lambda: self.odom_sub.get_publisher_count() > 0)


def send_until(executor, probe, sim, msg, expected, timeout=5.0):
    """Publish ``msg`` until the simulator applies ``expected`` (discovery takes a moment)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        probe.cmd.publish(msg)
        if spin_until(executor, lambda: sim.zeta == expected, timeout=0.05):
            return
    raise AssertionError(f'simulator never applied {expected}: zeta = {sim.zeta}')


def test_lecture_run_on_the_kit(sim):
    """The lecture's run, 100 ticks of 0.1 s in the kit's world: its pose and its odometry."""
    robot = sim.add_robot(initial_pose=LECTURE_POSE, cmd_timeout=0.0)
    odom = sim.record('odom', Odometry)
    sim.advance(0.0)
    sim.publish('cmd_vel', twist(0.1, 0.05))
    sim.advance(10.0)
    x, y, _ = robot.pose
    assert x == pytest.approx(0.35355339, abs=1e-8)
    assert y == pytest.approx(1.06066017, abs=1e-8)
    stamps = [Time.from_msg(m.header.stamp).nanoseconds for m in odom]
    assert stamps == [100 * 10 ** 9 + k * 10 ** 8 for k in range(101)]
    assert robot.history.eta[-1].tolist() == list(robot.pose)
    msg = odom[-1]
    assert msg.header.frame_id == 'odom' and msg.child_frame_id == 'base_link'
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (x, y)
    assert msg.pose.pose.position.z == 0.0
    q = msg.pose.pose.orientation
    assert (q.x, q.y) == (0.0, 0.0)
    assert (q.z, q.w) == pytest.approx((math.sin(math.pi / 8), math.cos(math.pi / 8)))
    assert quaternion_to_yaw(q) == pytest.approx(math.pi / 4)
    t = msg.twist.twist
    assert (t.linear.x, t.linear.y, t.angular.z) == (0.1, 0.05, 0.0)
    assert msg.pose.covariance[0] == 1e-6 and msg.pose.covariance[35] == 1e-6
    assert msg.twist.covariance[7] == 1e-6 and msg.pose.covariance[1] == 0.0


def test_real_time_displacement_matches_stamps(make_node, probe, executor):
    """On the wall clock the odometry moved u * (stamp difference), within one step."""
    sim = make_node(SimulatorNode, dt=0.02, cmd_timeout=0.0)
    io = Probe(probe)
    send_until(executor, io, sim, twist(0.5), (0.5, 0.0, 0.0))
    spin_until(executor, lambda: len(io.odom) > 0)
    first = len(io.odom)
    assert spin_until(executor, lambda: len(io.odom) > first + 50)  # a second of ticks
    a, b = io.odom[first], io.odom[-1]
    elapsed = (Time.from_msg(b.header.stamp) - Time.from_msg(a.header.stamp)).nanoseconds * 1e-9
    moved = b.pose.pose.position.x - a.pose.pose.position.x
    assert elapsed > 0.5
    assert moved == pytest.approx(0.5 * elapsed, abs=1e-9)


def test_timeout_stops_the_robot(sim):
    """One command, then silence: the robot moves for exactly cmd_timeout, then stops."""
    robot = sim.add_robot(cmd_timeout=0.3, dt=0.05)
    sim.advance(0.0)
    sim.publish('cmd_vel', twist(1.0))
    sim.advance(1.0)
    assert robot.twist == (0.0, 0.0, 0.0)
    assert robot.pose[0] == pytest.approx(0.3, abs=1e-9)
    assert robot.node.timeouts == 1
    sim.publish('cmd_vel', twist(0.5))  # a new command starts it again
    sim.advance(0.1)
    assert robot.pose[0] == pytest.approx(0.35, abs=1e-9)


def test_zero_timeout_holds_the_command(sim):
    """cmd_timeout = 0 disables the timeout."""
    robot = sim.add_robot(cmd_timeout=0.0)
    sim.advance(0.0)
    sim.publish('cmd_vel', twist(0.0, 0.0, 0.5))
    sim.advance(5.0)
    assert robot.pose[2] == pytest.approx(2.5)
    assert robot.node.timeouts == 0


def test_twist_stamped_mode(make_node, probe, executor):
    """cmd_vel_stamped: TwistStamped is taken, a zero stamp meaning now."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_vel_stamped=True)
    io = Probe(probe, stamped=True)
    msg = TwistStamped()
    msg.twist = twist(0.2, 0.0, 0.1)
    send_until(executor, io, sim, msg, (0.2, 0.0, 0.1))


def test_stamped_command_applies_from_its_stamp(make_node, probe, executor):
    """A TwistStamped stamped between the last tick and now applies from its stamp."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_vel_stamped=True, cmd_timeout=0.0,
                    dt=5.0, max_catchup=10.0)
    io = Probe(probe, stamped=True)
    clock = SimClock(probe, executor, [sim])
    clock.advance(10.0)
    assert spin_until(executor, lambda: sim.ticks >= 1)
    clock.advance(10.5)  # no tick: the next one is due at 15 s
    msg = TwistStamped()
    msg.header.stamp = Time(nanoseconds=10_400_000_000).to_msg()
    msg.twist = twist(1.0)
    send_until(executor, io, sim, msg, (1.0, 0.0, 0.0))
    clock.advance(15.0)
    assert spin_until(executor, lambda: io.odom and io.odom[-1].header.stamp.sec == 15)
    assert sim.eta[0] == pytest.approx(4.6, abs=1e-9)


def test_nan_command_refused_pose_unchanged(make_node, probe, executor):
    """Commands with NaN or inf are refused, counted, treated as a stop; the pose stays finite."""
    sim = make_node(SimulatorNode, use_sim_time=True)
    io = Probe(probe)
    send_until(executor, io, sim, twist(0.3), (0.3, 0.0, 0.0))
    for bad in (twist(float('nan')), twist(0.1, float('inf')), twist(0, 0, -float('inf'))):
        count = sim.refused_commands
        io.cmd.publish(bad)
        assert spin_until(executor, lambda: sim.refused_commands == count + 1)
    assert sim.zeta == (0.0, 0.0, 0.0)
    assert all(math.isfinite(c) for c in sim.eta)


def test_holonomic_false_ignores_v_and_limits_keep_direction(make_node, probe, executor):
    """holonomic: false drops v; max speeds scale (u, v) as a vector and clip r."""
    sim = make_node(SimulatorNode, use_sim_time=True, holonomic=False)
    io = Probe(probe)
    send_until(executor, io, sim, twist(0.3, 0.2, 0.1), (0.3, 0.0, 0.1))
    sim.set_parameters([Parameter('holonomic', value=True),
                        Parameter('max_linear_speed', value=0.5),
                        Parameter('max_angular_speed', value=0.2)])
    send_until(executor, io, sim, twist(0.6, 0.8, -1.0), pytest.approx((0.3, 0.4, -0.2)))


def test_initialpose_sets_and_refuses(make_node, probe, executor):
    """A pose on initialpose in the odom frame is taken; another frame or a NaN is refused."""
    sim = make_node(SimulatorNode, use_sim_time=True)
    io = Probe(probe)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = 'odom'
    msg.pose.pose.position.x, msg.pose.pose.position.y = 1.5, -2.0
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(0.5), math.cos(0.5)
    deadline = time.monotonic() + 5
    while sim.eta[0] != 1.5 and time.monotonic() < deadline:
        io.pose.publish(msg)
        spin_until(executor, lambda: sim.eta[0] == 1.5, timeout=0.05)
    assert sim.eta == pytest.approx((1.5, -2.0, 1.0))
    msg.header.frame_id = 'map'
    msg.pose.pose.position.x = 9.0
    io.pose.publish(msg)
    assert spin_until(executor, lambda: sim.refused_poses == 1)
    msg.header.frame_id = 'odom'
    msg.pose.pose.position.x = float('nan')
    io.pose.publish(msg)
    assert spin_until(executor, lambda: sim.refused_poses == 2)
    assert sim.eta == pytest.approx((1.5, -2.0, 1.0))


def test_reset_service(make_node, probe, executor):
    """~/reset puts the robot back on initial_pose and clears the command."""
    sim = make_node(SimulatorNode, dt=0.02, initial_pose=[1.0, 2.0, 0.5])
    io = Probe(probe)
    send_until(executor, io, sim, twist(0.3), (0.3, 0.0, 0.0))
    assert spin_until(executor, lambda: sim.eta[0] > 1.01)
    client = probe.create_client(Trigger, '/simulator/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert spin_until(executor, future.done)
    assert future.result().success
    assert sim.eta == (1.0, 2.0, 0.5) and sim.zeta == (0.0, 0.0, 0.0)


def test_clock_jumps(make_node, probe, executor):
    """A backwards jump resets the time base without moving; a long gap is skipped."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_timeout=0.0, max_catchup=1.0)
    io = Probe(probe)
    clock = SimClock(probe, executor, [sim])
    clock.advance(20.0)
    send_until(executor, io, sim, twist(1.0), (1.0, 0.0, 0.0))
    clock.advance(20.5)
    x = sim.eta[0]
    assert x == pytest.approx(0.5, abs=1e-9)
    clock.advance(5.0)     # sim restarted: advance() ran what the jump back causes
    assert sim.eta[0] == x
    clock.advance(5.2)
    assert sim.eta[0] == pytest.approx(x + 0.2, abs=1e-9)
    clock.advance(15.0)    # a 9.8 s leap: skipped
    assert sim.eta[0] == pytest.approx(x + 0.2, abs=1e-9)
    clock.advance(15.1)
    assert sim.eta[0] == pytest.approx(x + 0.3, abs=1e-9)


def stamp_ns(msg):
    """Return a message's header stamp in ns."""
    return conversions.stamp_to_ns(msg.header.stamp)


def test_late_ticks_are_each_run_at_their_own_time(make_node, probe, executor):
    """A 0.35 s gap at dt 0.1: every tick of the grid inside it is run and published, in order."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_timeout=0.0, dt=0.1,
                    integration_method='euler')
    io = Probe(probe)
    clock = SimClock(probe, executor, [sim])
    clock.advance(3.0)
    send_until(executor, io, sim, twist(1.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    assert spin_until(executor, lambda: io.odom)
    before = len(io.odom)
    last = stamp_ns(io.odom[-1])
    clock.advance(3.35)
    ticks = (3_350_000_000 - last) // 100_000_000
    assert spin_until(executor, lambda: len(io.odom) - before >= ticks)
    stamps = [stamp_ns(m) for m in io.odom[before:]]
    assert stamps == [last + k * 100_000_000 for k in range(1, ticks + 1)]
    eta, t = (0.0, 0.0, 0.0), 3_000_000_000  # the command applies from its arrival at 3 s
    for tick, msg in zip(stamps, io.odom[before:]):
        h, t = (tick - t) * 1e-9, tick
        c, s = math.cos(eta[2]), math.sin(eta[2])
        eta = (eta[0] + h * c, eta[1] + h * s, eta[2] + h)
        assert conversions.odometry_to_state(msg)[0] == pytest.approx(eta, abs=1e-12)
    assert sim.plant.time_ns == stamps[-1]


def call_set_parameters(probe, executor, node_name, *parameters):
    """Set parameters through the parameter service from another node; return the results."""
    client = probe.create_client(SetParameters, f'/{node_name}/set_parameters')
    assert client.wait_for_service(timeout_sec=5.0)
    request = SetParameters.Request(parameters=[p.to_parameter_msg() for p in parameters])
    future = client.call_async(request)
    assert spin_until(executor, future.done)
    return future.result().results


@pytest.mark.parametrize('name, value, reason', [
    ('dt', -1.0, 'out of range'),
    ('dt', float('nan'), 'out of range'),
    ('dt', 1, 'type'),
    ('initial_pose', [0.0, 1.0], 'must have 3 values'),
    ('initial_pose', [0.0, float('nan'), 1.0], 'must be finite'),
    ('integration_method', 'heun', 'must be one of euler, rk4, exact'),
    ('cmd_timeout', -0.5, 'out of range'),
    ('odom_frame_id', 'map', 'read-only'),
    ('drive', 'mecanum', 'read-only'),
    ('pose_covariance_diagonal', [1.0] * 5, 'must have 6 values'),
    ('twist_covariance_diagonal', [-1.0] * 6, 'must be >= 0'),
    ('max_catchup', 0.0, 'out of range'),
])
def test_bad_parameter_refused_at_run_time(make_node, probe, executor, name, value, reason):
    """Through the parameter service: refused with the reason, the old value kept."""
    sim = make_node(SimulatorNode)
    old = sim.get_parameter(name).value
    results = call_set_parameters(probe, executor, 'simulator', Parameter(name, value=value))
    assert not results[0].successful
    assert reason in results[0].reason, results[0].reason
    assert sim.get_parameter(name).value == old


@pytest.mark.parametrize('name, value, reason', [
    ('dt', 0.0, "parameter 'dt'"),
    ('dt', 'fast', "parameter 'dt'"),
    ('initial_pose', [1.0, 2.0], "parameter 'initial_pose': must have 3 values (got 2)"),
    ('integration_method', 'verlet', "parameter 'integration_method': must be one of"),
    ('max_linear_speed', float('inf'), "parameter 'max_linear_speed': must be a finite "
                                       'number (got inf)'),
    ('dt', 20.0, "parameter 'dt': must be in 0.0001 .. 10 (got 20)"),
    ('dt', 1, "parameter 'dt': must be a floating-point number"),
    ('odom_frame_id', '', "parameter 'odom_frame_id': must be a frame name"),
    ('max_catchup', float('nan'), "parameter 'max_catchup'"),
])
def test_bad_parameter_refused_at_start(context, name, value, reason):
    """A bad start-up value stops construction with one line naming the parameter."""
    with pytest.raises(ParameterError) as error:
        SimulatorNode(context=context, parameter_overrides=[Parameter(name, value=value)])
    assert reason in str(error.value)
    assert '\n' not in str(error.value)


def test_accepted_parameter_changes_take_effect(make_node, probe, executor):
    """A new dt re-creates the timer; a new method and limits reach the plant at once."""
    sim = make_node(SimulatorNode, dt=0.5, odom_frame_id='world')
    io = Probe(probe)
    results = call_set_parameters(probe, executor, 'simulator',
                                  Parameter('dt', value=0.02),
                                  Parameter('max_linear_speed', value=0.7),
                                  Parameter('integration_method', value='exact'))
    assert all(r.successful for r in results)
    assert sim.config.dt == 0.02 and sim.plant.config.integration_method == 'exact'
    assert sim.plant.config.max_linear_speed == 0.7 and sim.plant.config.dt == 0.02
    count, start = len(io.odom), time.monotonic()
    assert spin_until(executor, lambda: len(io.odom) - count > 10, timeout=5.0)
    assert time.monotonic() - start < 0.5  # 0.02 s ticks, not 0.5 s ones
    assert io.odom[-1].header.frame_id == 'world'


def test_namespaced_simulators_do_not_cross_talk(make_node, probe, executor):
    """Two robots in one process: each obeys only its own cmd_vel and publishes its own odom."""
    a = make_node(SimulatorNode, namespace='robot1', dt=0.02, cmd_timeout=0.0)
    b = make_node(SimulatorNode, namespace='robot2', dt=0.02, cmd_timeout=0.0)
    io_a, io_b = Probe(probe, '/robot1'), Probe(probe, '/robot2')
    send_until(executor, io_a, a, twist(1.0), (1.0, 0.0, 0.0))
    send_until(executor, io_b, b, twist(0.0, 0.0, 0.5), (0.0, 0.0, 0.5))
    assert a.zeta == (1.0, 0.0, 0.0)
    assert spin_until(executor, lambda: a.eta[0] > 0.1 and abs(b.eta[2]) > 0.05)
    assert a.eta[1:] == (0.0, 0.0) and b.eta[:2] == (0.0, 0.0)
    assert spin_until(executor, lambda: io_a.odom and io_b.odom)
    assert io_a.odom[-1].pose.pose.position.x > 0.0
    assert io_b.odom[-1].twist.twist.angular.z == 0.5
    assert all(m.pose.pose.position.x == 0.0 for m in io_b.odom)
    assert all(m.pose.pose.orientation.z == 0.0 for m in io_a.odom)


@pytest.mark.parametrize('max_catchup, skipped', [(1.0, True), (3.0, False)])
def test_stalled_executor(make_node, probe, executor, max_catchup, skipped):
    """The node's thread blocked 2 s: skipped beyond max_catchup, else caught up in steps."""
    sim = make_node(SimulatorNode, dt=0.02, cmd_timeout=0.0, max_catchup=max_catchup,
                    integration_method='exact')
    io = Probe(probe)
    send_until(executor, io, sim, twist(0.5, 0.0, 0.3), (0.5, 0.0, 0.3))
    ticking = len(io.odom)
    assert spin_until(executor, lambda: len(io.odom) >= ticking + 5)
    time.sleep(2.0)  # a stalled executor: nothing runs

    def stall_pair():
        stamps = [Time.from_msg(m.header.stamp).nanoseconds for m in io.odom]
        return next(((io.odom[k - 1], io.odom[k], stamps[k] - stamps[k - 1])
                     for k in range(1, len(stamps)) if stamps[k] - stamps[k - 1] > 1.5e9), None)
    assert spin_until(executor, lambda: stall_pair() is not None)
    before, after, gap = stall_pair()
    moved = math.hypot(after.pose.pose.position.x - before.pose.pose.position.x,
                       after.pose.pose.position.y - before.pose.pose.position.y)
    if skipped:
        assert moved == 0.0
    else:
        # 2 s of a 0.5 m/s, 0.3 rad/s arc: chord 2 (u / r) sin(r T / 2), all steps finite.
        chord = 2 * (0.5 / 0.3) * math.sin(0.3 * gap * 1e-9 / 2)
        assert moved == pytest.approx(chord, rel=1e-6)
