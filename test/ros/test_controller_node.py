"""ControllerNode spun in-process against a test node that plays the odometry."""

import math

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, Vector3Stamped
from helpers import call, spin_until
from mobile_robot_kinematics.core.control import body_error
from mobile_robot_kinematics.core.kinematics import world_to_body
from mobile_robot_kinematics.core.tracker import State
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.conversions import make_odometry, make_path
from mobile_robot_kinematics.ros.parameters import ParameterError
from nav_msgs.msg import Odometry, Path
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.time import Time


class Plant:
    """The test node's side: publishes odometry, records what the controller sends."""

    def __init__(self, node, stamped=False):
        """Create the odometry publisher and the recorders."""
        self.node = node
        self.odom = node.create_publisher(Odometry, 'odom', 10)
        self.path = node.create_publisher(Path, '/controller/path', 10)
        self.cmd, self.reference, self.errors, self.paths = [], [], [], []
        node.create_subscription(TwistStamped if stamped else Twist, 'cmd_vel',
                                 self.cmd.append, 50)
        node.create_subscription(Odometry, '/controller/reference', self.reference.append, 50)
        node.create_subscription(Vector3Stamped, '/controller/tracking_error',
                                 self.errors.append, 50)
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(Path, '/controller/desired_path', self.paths.append, latched)

    def publish_odom(self, eta, zeta=(0.0, 0.0, 0.0), stamp_ns=None):
        """Publish one odometry sample stamped now (or at ``stamp_ns``)."""
        if stamp_ns is None:
            stamp_ns = self.node.get_clock().now().nanoseconds
        self.odom.publish(make_odometry(eta, zeta, Time(nanoseconds=stamp_ns).to_msg(),
                                        'odom', 'base_link'))


def odometry(sim, eta, zeta=(0.0, 0.0, 0.0)):
    """Return an Odometry of the plant the test plays, stamped with the simulated time."""
    return make_odometry(eta, zeta, Time(nanoseconds=ns(sim)).to_msg(), 'odom', 'base_link')


def ns(sim):
    """Return the kit's simulated time in integer nanoseconds."""
    return int(round(sim.time * 1e9))


def play(sim, seconds, eta=(0.0, 0.0, 0.0), until=None):
    """Play a plant standing at eta in the kit: one odometry a tick; stop early once until()."""
    for _ in range(int(round(seconds / sim.dt))):
        sim.publish('odom', odometry(sim, eta))
        sim.advance(sim.dt)
        if until is not None and until():
            return True
    return until is None


def quiet(executor, plant, ctl, samples=10):
    """Publish odometry samples one by one, each spun until the controller has taken it."""
    for _ in range(samples):
        stamp = plant.node.get_clock().now().nanoseconds
        plant.publish_odom((0.0, 0.0, 0.0), stamp_ns=stamp)
        assert spin_until(executor, lambda: ctl.tracker.stamp[0] == stamp)


def feed_until(executor, plant, ctl, predicate):
    """Publish odometry stamped now, each spun until taken, until ``predicate()`` holds."""
    for _ in range(500):
        quiet(executor, plant, ctl, samples=1)
        if spin_until(executor, predicate, timeout=0.02):
            return
    raise AssertionError('condition never held')


def test_feedforward_on_the_reference(sim):
    """In the kit: a plant exactly on the reference gets zeta = J^-1(psi) eta_dot_d (the IK)."""
    sim.dt = 0.02  # the test plays the plant: no robot, the controller's own period
    ctl = sim.add_node(ControllerNode, trajectory='circle', size=2.0, period=10.0, dt=0.02)
    cmd = sim.record('cmd_vel', Twist)
    traj = AnalyticTrajectory('circle', 2.0, 10.0)
    speed, rate = 2.0 * 2 * math.pi / 10.0, 2 * math.pi / 10.0
    sim.advance(0.0)
    for _ in range(100):
        t = int(round(sim.time * 1e9))
        started = ctl.start_time is not None
        eta, _ = traj.sample((t - ctl.start_time) * 1e-9 if started else 0.0)
        twist = (speed, 0.0, rate) if started else (0.0, 0.0, 0.0)
        sim.publish('odom', make_odometry(tuple(eta), twist, Time(nanoseconds=t).to_msg(),
                                          'odom', 'base_link'))
        sim.advance(0.02)
    # On a circle the body twist is constant: u = speed, v = 0, r = speed / radius.
    assert ctl.start_time is not None and len(cmd) > 60
    for c in cmd[-10:]:
        assert c.linear.x == pytest.approx(speed, rel=1e-6)
        assert c.linear.y == pytest.approx(0.0, abs=1e-6)
        assert c.angular.z == pytest.approx(rate, rel=1e-6)


def test_reference_and_tracking_error(sim):
    """~/reference carries eta_d and the body twist; ~/tracking_error the error at each stamp."""
    sim.dt = 0.05
    ctl = sim.add_node(ControllerNode, trajectory='figure8', size=1.0, period=20.0, dt=0.05)
    sim.record('cmd_vel', Twist)  # a listener: the controller starts
    reference = sim.record('/controller/reference', Odometry)
    errors = sim.record('/controller/tracking_error', Vector3Stamped)
    eta = (0.0, 0.0, math.pi / 4)
    assert play(sim, 2.0, eta, until=lambda: len(errors) >= 5)
    traj = AnalyticTrajectory('figure8', 1.0, 20.0)
    ref = reference[-1]
    assert ref.header.frame_id == 'odom' and ref.child_frame_id == 'base_link'
    tau = (Time.from_msg(ref.header.stamp).nanoseconds - ctl.start_time) * 1e-9
    eta_d, eta_dot_d = traj.sample(tau)
    assert (ref.pose.pose.position.x, ref.pose.pose.position.y) == pytest.approx(
        tuple(eta_d[:2]), abs=1e-12)
    u, v, r = world_to_body(eta_d[2], eta_dot_d)  # the body twist J^T(psi_d) eta_dot_d
    twist = ref.twist.twist
    assert (twist.linear.x, twist.linear.y, twist.angular.z) == pytest.approx(
        (u, v, r), abs=1e-12)
    for err in errors:  # each at its odometry's stamp, against the reference there
        assert err.header.frame_id == 'base_link'
        tau = (Time.from_msg(err.header.stamp).nanoseconds - ctl.start_time) * 1e-9
        expected = body_error(tuple(traj.sample(tau)[0]), eta)
        assert (err.vector.x, err.vector.y, err.vector.z) == pytest.approx(expected, abs=1e-12)
    # The plant stands still at the start while the reference moves on: the error grows ahead.
    assert errors[-1].vector.x > 0.0


def test_desired_path_is_latched(make_node, probe, executor):
    """~/desired_path: the whole trajectory, latched, so a late RViz still gets it."""
    make_node(ControllerNode, trajectory='figure8', size=1.0, period=20.0, dt=0.05)
    plant = Plant(probe)
    assert spin_until(executor, lambda: plant.paths)
    path = plant.paths[-1]
    assert path.header.frame_id == 'odom' and len(path.poses) == 400
    xs = [p.pose.position.x for p in path.poses]
    assert max(xs) == pytest.approx(1.0, abs=1e-3) and min(xs) == pytest.approx(-1.0, abs=1e-3)


def test_odom_timeout_sends_zero_and_resumes(sim):
    """No odometry for odom_timeout: zero commands from the first tick past it, then resume."""
    sim.dt = 0.02
    ctl = sim.add_node(ControllerNode, trajectory='line', size=10.0, period=10.0, dt=0.02,
                       odom_timeout=0.2)
    cmd = sim.record('cmd_vel', Twist)
    assert play(sim, 2.0, until=lambda: cmd and cmd[-1].linear.x > 0.5)
    last = ctl.tracker.received[0]
    sim.run_until(lambda: ctl.tracker.state is State.OUTAGE, timeout=1.0)
    assert 0.2 < (ns(sim) - last) * 1e-9 <= 0.2 + 0.02 + 1e-9
    assert (cmd[-1].linear.x, cmd[-1].angular.z) == (0.0, 0.0)
    count = len(cmd)
    sim.advance(0.2)
    assert len(cmd) == count + 10 and all(c.linear.x == 0.0 for c in cmd[count:])
    assert play(sim, 0.2, until=lambda: ctl.tracker.state is State.TRACKING and
                cmd[-1].linear.x > 0.5)


def test_non_finite_odometry_ignored(sim):
    """Odometry with NaN is ignored and counted; no NaN command is ever sent."""
    sim.dt = 0.02
    ctl = sim.add_node(ControllerNode, dt=0.02)
    cmd = sim.record('cmd_vel', Twist)
    assert play(sim, 1.0, until=lambda: len(cmd) > 2)
    for k, (eta, zeta) in enumerate((((math.nan, 0.0, 0.0), (0.0, 0.0, 0.0)),
                                     ((0.0, math.inf, 0.0), (0.0, 0.0, 0.0)),
                                     ((0.0, 0.0, 0.0), (math.nan, 0.0, 0.0)))):
        sim.publish('odom', odometry(sim, eta, zeta))
        assert ctl.refused_odometry == k + 1
    count = len(cmd)
    play(sim, 0.1)
    assert len(cmd) == count + 5  # commands go on, one a tick
    assert all(math.isfinite(c.linear.x) and math.isfinite(c.angular.z) for c in cmd)


def test_stop_and_start_services(make_node, probe, executor):
    """With autostart false it waits for ~/start; ~/stop sends one zero command and holds."""
    ctl = make_node(ControllerNode, dt=0.02, autostart=False)
    plant = Plant(probe)
    quiet(executor, plant, ctl, samples=20)
    assert not plant.cmd and ctl.tracker.state is State.STOPPED
    assert call(probe, executor, '/controller/start').success
    feed_until(executor, plant, ctl, lambda: len(plant.cmd) > 3)
    assert call(probe, executor, '/controller/stop').success
    assert spin_until(executor, lambda: plant.cmd[-1].linear.x == 0.0 and
                      plant.cmd[-1].angular.z == 0.0)
    count = len(plant.cmd)
    quiet(executor, plant, ctl)
    assert len(plant.cmd) == count


def test_end_of_trajectory_publishes_zero_and_summary(sim):
    """At the end: one zero Twist, a summary of every sample, then nothing more."""
    sim.dt = 0.02
    ctl = sim.add_node(ControllerNode, trajectory='line', size=0.1, period=0.3, dt=0.02)
    cmd = sim.record('cmd_vel', Twist)
    assert play(sim, 3.0, until=lambda: ctl.tracker.state is State.FINISHED)
    assert (cmd[-1].linear.x, cmd[-1].angular.z) == (0.0, 0.0)
    summary = ctl.tracker.summaries[-1]
    # The plant never moved: the error is the line's progress, 0.1 m at its end (tau = 0.3 s).
    assert summary['samples'] == 16 and summary['final'] == pytest.approx(0.1, abs=1e-12)
    assert summary['max'] == pytest.approx(0.1, abs=1e-12)
    count = len(cmd)
    play(sim, 0.5)
    assert len(cmd) == count


def test_stamped_commands(sim):
    """cmd_vel_stamped: TwistStamped in the base frame, stamped with the tick's time."""
    sim.dt = 0.02
    sim.add_node(ControllerNode, dt=0.02, cmd_vel_stamped=True)
    cmd = sim.record('cmd_vel', TwistStamped)
    assert play(sim, 1.0, until=lambda: len(cmd) > 2)
    assert cmd[-1].header.frame_id == 'base_link'
    assert Time.from_msg(cmd[-1].header.stamp).nanoseconds == ns(sim)


def test_path_topic_replaces_the_trajectory(make_node, probe, executor):
    """A Path with zero stamps is timed by arc length at path_speed; bad paths are refused."""
    ctl = make_node(ControllerNode, dt=0.02, path_speed=0.5)
    plant = Plant(probe)
    feed_until(executor, plant, ctl, lambda: len(plant.cmd) > 0)
    eta = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, math.pi / 2]])
    stamp = probe.get_clock().now().to_msg()
    short = make_path(eta[:1], stamp, 'odom')
    plant.path.publish(short)
    assert spin_until(executor, lambda: ctl.refused_paths == 1)
    plant.path.publish(make_path(eta, stamp, 'map'))
    assert spin_until(executor, lambda: ctl.refused_paths == 2)
    good = make_path(eta, stamp, 'odom')
    for pose in good.poses:
        pose.header.stamp = Time().to_msg()
    plant.path.publish(good)
    assert spin_until(executor, lambda: ctl.tracker.trajectory.duration == pytest.approx(4.0))


def test_path_stamps_give_the_timing(make_node, probe, executor):
    """Increasing pose stamps time the path (relative to the first)."""
    ctl = make_node(ControllerNode, dt=0.02)
    plant = Plant(probe)
    msg = Path()
    msg.header.frame_id = 'odom'
    for k, x in enumerate((0.0, 0.5, 2.0)):
        pose = PoseStamped()
        pose.header.frame_id = 'odom'
        pose.header.stamp = Time(seconds=100 + 3 * k).to_msg()
        pose.pose.position.x = x
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    assert spin_until(executor, lambda: plant.path.get_subscription_count() > 0)
    plant.path.publish(msg)
    assert spin_until(executor, lambda: ctl.tracker.trajectory.duration == pytest.approx(6.0))
    _, rate = ctl.tracker.trajectory.sample(4.0)
    assert rate[0] == pytest.approx(0.5)


def test_trajectory_file(make_node, probe, executor, tmp_path):
    """A t,x,y,psi file becomes the trajectory."""
    path = tmp_path / 'traj.csv'
    path.write_text('t,x,y,psi\n0,0,0,0\n2,1,0,0\n4,1,1,1.5707963\n')
    ctl = make_node(ControllerNode, trajectory_file=str(path))
    assert ctl.tracker.trajectory.duration == 4.0
    eta, eta_dot = ctl.tracker.trajectory.sample(1.0)
    np.testing.assert_allclose(eta, (0.5, 0.0, 0.0))
    np.testing.assert_allclose(world_to_body(0.0, eta_dot), (0.5, 0.0, 0.0))


@pytest.mark.parametrize('text, problem', [
    ('t,x,psi\n0,0,0\n1,1,0\n', ':1: missing column y'),
    ('t,x,y,psi\n0,0,0,0\n1,one,0,0\n', ':3: x is not a number'),
    ('t,x,y,psi\n0,0,0,0\n0,1,0,0\n', ':3: t is not strictly increasing'),
    ('t,x,y,psi\n0,0,0,0\n', 'need at least 2 rows'),
])
def test_malformed_trajectory_file_fails_start_up(context, tmp_path, text, problem):
    """A malformed file stops start-up with one line naming the file, the line, the problem."""
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(ParameterError) as error:
        ControllerNode(context=context,
                       parameter_overrides=[Parameter('trajectory_file', value=str(path))])
    message = str(error.value)
    assert message.startswith(f"parameter 'trajectory_file': {path}") and problem in message
    assert '\n' not in message


@pytest.mark.parametrize('name, value, reason', [
    ('gains', [1.0, -1.0, 1.0], 'must be >= 0'),
    ('gains', [1.0, 1.0], 'must have 3 values'),
    ('trajectory', 'spiral', 'must be one of line, circle, figure8, square'),
    ('heading', 'north', 'must be one of tangent, fixed, spin'),
    ('size', 0.0, 'must be in 1e-06 .. 10000 (got 0)'),
    ('lookahead', float('nan'), 'must be a finite number (got nan)'),
    ('center', [0.0, float('inf')], 'must be finite'),
    ('trajectory_file', '/nonexistent.csv', '/nonexistent.csv: cannot read'),
    ('max_linear_accel', -1.0, 'must be in 0 .. 1e+06 (got -1)'),
    ('max_angular_accel', float('inf'), 'must be a finite number (got inf)'),
    ('goal_tolerance', [0.05, -0.1], 'must be >= 0'),
    ('goal_tolerance', [0.05], 'must have 2 values'),
    ('goal_timeout', float('nan'), 'must be a finite number (got nan)'),
])
def test_bad_parameters_refused(make_node, context, name, value, reason):
    """
    Refused at start-up (ParameterError, our reason) and at run time (value kept).

    At run time a value out of the range is refused by the descriptor's range, in rclpy's words.
    """
    with pytest.raises(ParameterError, match=f"parameter '{name}'") as error:
        ControllerNode(context=context, parameter_overrides=[Parameter(name, value=value)])
    assert reason in str(error.value)
    ctl = make_node(ControllerNode)
    old = ctl.get_parameter(name).value
    result = ctl.set_parameters([Parameter(name, value=value)])[0]
    in_range = ctl.describe_parameter(name).floating_point_range
    assert not result.successful
    assert ('out of range' if in_range else reason) in result.reason
    assert ctl.get_parameter(name).value == old


def test_trajectory_parameters_change_at_run_time(make_node):
    """A new shape or size applies at once and restarts the trajectory time."""
    ctl = make_node(ControllerNode)
    result = ctl.set_parameters([Parameter('trajectory', value='circle'),
                                 Parameter('size', value=3.0)])
    assert all(r.successful for r in result)
    eta, _ = ctl.tracker.trajectory.sample(0.0)
    np.testing.assert_allclose(eta, (0.0, -3.0, 0.0), atol=1e-12)


def test_loop_logs_a_summary_per_lap(sim):
    """With loop true the trajectory repeats and each lap gets its own summary."""
    sim.dt = 0.02
    ctl = sim.add_node(ControllerNode, trajectory='circle', size=0.1, period=0.4, dt=0.02,
                       loop=True)
    sim.record('cmd_vel', Twist)
    assert play(sim, 5.0, until=lambda: len(ctl.tracker.summaries) >= 3)
    assert ctl.tracker.state is State.TRACKING
    # 20 samples a lap (0.4 s at 50 Hz); the first lap's start tick measured none.
    assert [s['samples'] for s in ctl.tracker.summaries] == [20, 20, 20]
