"""The simulator's own clock on the nodes: lock-step, /clock, speed_factor, timeouts."""

import math
import time

from geometry_msgs.msg import Twist, TwistStamped, Vector3
from helpers import spin_for, spin_until
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.msg import Log
from rclpy.parameter import Parameter
from rclpy.time import Time
from rosgraph_msgs.msg import Clock


S = 1_000_000_000
MS = 1_000_000
START = 100 * S
FIG8 = AnalyticTrajectory('figure8', 1.0, 20.0)


def lockstep_nodes(make_node, dt=0.02, **simulator):
    """Return a lock-step simulator and an odometry-triggered controller, in one executor."""
    start = [float(c) for c in FIG8.sample(0.0)[0]]
    params = {'dt': dt, 'publish_clock': True, 'lockstep': True, 'initial_pose': start,
              'integration_method': 'exact'}
    params.update(simulator)
    sim = make_node(SimulatorNode, **params)
    ctl = make_node(ControllerNode, dt=dt, use_sim_time=True, trigger='odometry')
    return sim, ctl


def offline_run(dt_ns, ticks, start_delay=0.25):
    """Run the lock-step loop without ROS: tick k at START + k dt: advance, measure, command."""
    plant = Plant(PlantConfig(dt=dt_ns * 1e-9, integration_method='exact'), FIG8.sample(0.0)[0])
    tracker = Tracker(TrackerConfig(dt=dt_ns * 1e-9, start_delay=start_delay), FIG8)
    poses = {}
    for k in range(ticks):
        t = START + k * dt_ns
        plant.advance(t)
        poses[t] = plant.pose()
        tracker.odometry(plant.pose(), plant.twist(), t, t)
        out = tracker.tick(t, 1)
        if out.command is not None:
            plant.command(0, out.command[0].tolist(), t)
    return poses


def test_lockstep_loop_equals_the_offline_loop(make_node, probe, executor):
    """Every odometry of a lock-step lap equals the offline plant-tracker loop to 1e-9 m."""
    sim, ctl = lockstep_nodes(make_node)
    odom = {}
    probe.create_subscription(
        Odometry, 'odom', lambda m: odom.setdefault(Time.from_msg(m.header.stamp).nanoseconds,
                                                    m.pose.pose), 2000)
    assert spin_until(executor, lambda: ctl.tracker.state is State.FINISHED, timeout=60.0)
    assert spin_until(executor, lambda: len(odom) > 1000)  # the last ones still in flight
    offline = offline_run(20 * MS, 1100)
    assert ctl.tracker.summaries[-1]['samples'] == 1000
    assert min(odom) == START and len(odom) > 1000
    stamps = sorted(odom)
    assert all(b - a == 20 * MS for a, b in zip(stamps, stamps[1:]))
    worst = max(math.hypot(odom[t].position.x - offline[t][0],
                           odom[t].position.y - offline[t][1]) for t in stamps)
    assert worst <= 1e-9
    assert ctl.tracker.summaries[-1]['rms'] < 5e-5


def test_clock_steps_by_dt_from_clock_start(make_node, probe, executor):
    """publish_clock: /clock from clock_start in steps of exactly dt; odometry on those stamps."""
    make_node(SimulatorNode, dt=0.05, publish_clock=True, clock_start=7.5, speed_factor=4.0)
    clocks, odom = [], []
    probe.create_subscription(Clock, '/clock',
                              lambda m: clocks.append(Time.from_msg(m.clock).nanoseconds), 100)
    probe.create_subscription(Odometry, 'odom', lambda m: odom.append(
        Time.from_msg(m.header.stamp).nanoseconds), 100)
    assert spin_until(executor, lambda: len(clocks) >= 20 and len(odom) >= 20)
    assert clocks[0] == 7_500_000_000
    assert all(b - a == 50 * MS for a, b in zip(clocks, clocks[1:]))
    assert set(odom) <= set(clocks) and odom[0] == clocks[0]


def test_speed_factor_sets_the_wall_period_and_changes_live(make_node, probe, executor):
    """At dt 0.1 and speed_factor 20 its timer's period is 5 ms of wall time; set to 5, 20 ms."""
    sim = make_node(SimulatorNode, dt=0.1, publish_clock=True, speed_factor=20.0)
    assert spin_until(executor, lambda: sim.ticks > 10)
    for factor in (20.0, 5.0):
        sim.set_parameters([Parameter('speed_factor', value=factor)])
        period_ns = round(0.1 / factor * 1e9)
        assert sim.time_base.period == pytest.approx(0.1 / factor)
        assert [t.timer_period_ns for t in sim.timers] == [period_ns], factor
        before = sim.ticks
        assert spin_until(executor, lambda: sim.ticks >= before + 10), factor  # still ticking


def test_lockstep_waits_times_out_and_resumes(make_node, probe, executor):
    """
    The clock stands until answered, runs on after lockstep_timeout, waits again when answered.

    One warning for the timeout; the odometry watcher never holds the clock.
    """
    sim = make_node(SimulatorNode, namespace='waits', dt=0.1, publish_clock=True,
                    lockstep=True, lockstep_timeout=0.3, speed_factor=2.0)
    odom, warnings = [], []
    probe.create_subscription(Odometry, 'waits/odom', odom.append, 100)
    probe.create_subscription(Log, '/rosout', lambda m: warnings.append(m.msg)
                              if m.name == 'waits.simulator' and m.level >= 30 else None, 100)
    cmd = probe.create_publisher(Twist, 'waits/cmd_vel', 10)
    assert spin_until(executor, lambda: len(odom) >= 5 and cmd.get_subscription_count())
    assert {Time.from_msg(m.header.stamp).nanoseconds for m in odom} == {START}  # it stands
    answered = 0
    while answered < 5:  # answer each new tick: one step per answer
        count = sim.ticks
        cmd.publish(Twist(linear=Vector3(x=0.1)))
        assert spin_until(executor, lambda: sim.ticks == count + 1, timeout=5.0)
        answered += 1
    assert sim.plant.time_ns == START + 5 * S // 10
    count, start = sim.ticks, time.monotonic()
    # Silence: after the 0.3 s timeout, one warning, then a tick every 0.05 s of wall time.
    assert spin_until(executor, lambda: sim.ticks - count >= 10, timeout=5.0)
    assert time.monotonic() - start >= 0.3 + 9 * 0.05 * 0.9

    def timeouts():
        return sum('no answer within lockstep_timeout' in w for w in warnings)
    assert spin_until(executor, lambda: timeouts() >= 1)  # /rosout arrives on its own time
    assert timeouts() == 1
    cmd.publish(Twist())
    assert spin_until(executor, lambda: any('answers are back' in w for w in warnings))
    count = sim.ticks
    spin_for(executor, 0.2)
    assert sim.ticks == count  # waiting again, within the timeout


def test_controller_answers_each_odometry_once_with_its_stamp(make_node, probe, executor):
    """With trigger odometry: one TwistStamped per odometry stamp, stamped with it."""
    make_node(ControllerNode, use_sim_time=True, trigger='odometry', cmd_vel_stamped=True,
              start_delay=0.0)
    commands = []
    probe.create_subscription(TwistStamped, 'cmd_vel', commands.append, 100)
    odom = probe.create_publisher(Odometry, 'odom', 10)
    assert spin_until(executor, lambda: odom.get_subscription_count() > 0)
    from mobile_robot_kinematics.ros.conversions import make_odometry
    for k in range(5):
        stamp = Time(nanoseconds=START + k * 100 * MS).to_msg()
        for _ in range(2):  # the same odometry twice: answered once
            odom.publish(make_odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), stamp, 'odom',
                                       'base_link'))
        assert spin_until(executor, lambda: len(commands) >= k + 1)
    # One more odometry, answered after every duplicate before it (one topic keeps its order).
    odom.publish(make_odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                               Time(nanoseconds=START + 5 * 100 * MS).to_msg(), 'odom',
                               'base_link'))
    assert spin_until(executor, lambda: len(commands) >= 6)
    assert [Time.from_msg(c.header.stamp).nanoseconds for c in commands] == [
        START + k * 100 * MS for k in range(6)]


@pytest.mark.parametrize('overrides, message', [
    ({'speed_factor': 0.0}, "parameter 'speed_factor': must be in 0.001 .. 10000 (got 0)"),
    ({'speed_factor': -2.0}, "parameter 'speed_factor': must be in"),
    ({'speed_factor': float('nan')}, "parameter 'speed_factor': must be a finite number"),
    ({'speed_factor': float('inf')}, "parameter 'speed_factor': must be a finite number"),
    ({'lockstep': True}, "parameter 'lockstep': needs publish_clock: true"),
])
def test_bad_clock_parameters_refused(context, overrides, message):
    """A speed_factor of 0, negative, NaN or inf; lockstep without publish_clock: one line."""
    with pytest.raises(ParameterError) as error:
        SimulatorNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides.items()])
    assert message in str(error.value) and '\n' not in str(error.value)


def test_speed_factor_refused_at_run_time(make_node):
    """Through set_parameters: refused, the old value kept."""
    sim = make_node(SimulatorNode, publish_clock=True)
    result = sim.set_parameters([Parameter('speed_factor', value=0.0)])[0]
    assert not result.successful and sim.get_parameter('speed_factor').value == 1.0
