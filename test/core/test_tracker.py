"""The tracker's state machine with plain integer nanoseconds: every transition, no DDS."""

import math

from helpers import kinds
from mobile_robot_kinematics.core.events import TrackerEvent
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.core.tracker import State, Tracker, TrackerConfig
from mobile_robot_kinematics.core.trajectories import AnalyticTrajectory
import pytest


S = 1_000_000_000
MS = 1_000_000
CIRCLE = AnalyticTrajectory('circle', 2.0, 10.0)


def started(config=TrackerConfig(dt=0.02, start_delay=0.1), trajectory=CIRCLE, t=S):
    """Return a tracker that started tracking at time t (odometry on the start pose)."""
    tr = Tracker(config, trajectory)
    eta0, _ = trajectory.sample(0.0)
    for time in sorted({t - int(round(config.start_delay * S)), t}):
        tr.odometry(tuple(eta0), (0.0, 0.0, 0.0), time, time)
        out = tr.tick(time, 1)
    assert tr.state is State.TRACKING and kinds(out) == [TrackerEvent.STARTED]
    return tr


def test_start_up_waits_for_odometry_then_a_listener_then_settles():
    """Waiting for odometry -> waiting for a listener -> settling (zeros) -> tracking."""
    tr = Tracker(TrackerConfig(start_delay=0.25), CIRCLE)
    assert tr.state is State.WAITING_FOR_ODOMETRY
    assert tr.tick(S, 1).command is None
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S, S)
    assert tr.state is State.WAITING_FOR_LISTENER
    out = tr.tick(S, 0)
    assert out.command is None and kinds(out) == [TrackerEvent.WAITING]
    for t in (S + 100 * MS, S + 200 * MS, S + 300 * MS):
        tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), t, t)
        out = tr.tick(t, 1)
        assert tr.state is State.SETTLING and out.command.tolist() == [[0.0, 0.0, 0.0]]
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 350 * MS, S + 350 * MS)
    out = tr.tick(S + 350 * MS, 1)
    assert tr.state is State.TRACKING and tr.start_time == S + 350 * MS
    assert kinds(out) == [TrackerEvent.STARTED] and out.reference is not None


def test_losing_the_listener_while_settling_restarts_the_delay():
    """A listener that goes away before start_delay sends it back to waiting."""
    tr = Tracker(TrackerConfig(start_delay=0.25), CIRCLE)
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S, S)
    tr.tick(S, 1)
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 200 * MS, S + 200 * MS)
    assert tr.tick(S + 200 * MS, 0).command is None
    assert tr.state is State.WAITING_FOR_LISTENER
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 300 * MS, S + 300 * MS)
    tr.tick(S + 300 * MS, 1)
    assert tr.state is State.SETTLING


def test_feedforward_on_the_reference():
    """On the reference, the command is J^-1(psi) eta_dot_d: (speed, 0, rate) on a circle."""
    tr = started()
    speed, rate = 2.0 * 2 * math.pi / 10.0, 2 * math.pi / 10.0
    for k in range(1, 20):
        t = S + k * 20 * MS
        eta, _ = CIRCLE.sample((t - tr.start_time) * 1e-9)
        assert tr.odometry(tuple(eta), (speed, 0.0, rate), t, t) == ()
        out = tr.tick(t, 1)
        robots, stamps, errors = out.errors  # each sample's error, at its stamp
        assert robots == [0] and stamps == [t]
        assert errors[0] == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
        assert out.command[0] == pytest.approx((speed, 0.0, rate), rel=1e-9, abs=1e-12)


def test_outage_sends_zeros_once_warned_then_resumes():
    """Odometry older than odom_timeout: one outage event, zeros; odometry back: resumed."""
    tr = started(TrackerConfig(dt=0.02, start_delay=0.0, odom_timeout=0.2))
    out = tr.tick(S + 300 * MS, 1)
    assert tr.state is State.OUTAGE and kinds(out) == [TrackerEvent.OUTAGE]
    assert out.command.tolist() == [[0.0, 0.0, 0.0]]
    out = tr.tick(S + 320 * MS, 1)
    assert out.events == [] and out.command.tolist() == [[0.0, 0.0, 0.0]]
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 330 * MS, S + 330 * MS)
    out = tr.tick(S + 340 * MS, 1)
    assert tr.state is State.TRACKING and kinds(out) == [TrackerEvent.RESUMED]
    assert out.command.tolist() != [[0.0, 0.0, 0.0]]


def test_finishes_with_zero_and_a_summary():
    """Past the end of a trajectory that is not looped: zero, summary, then silence."""
    line = AnalyticTrajectory('line', 1.0, 1.0)
    tr = started(TrackerConfig(dt=0.1, start_delay=0.0), line, t=S)
    for k in range(1, 12):
        t = S + k * 100 * MS
        eta, _ = line.sample((t - S) * 1e-9)
        tr.odometry(tuple(eta), (1.0, 0.0, 0.0), t, t)
        out = tr.tick(t, 1)
        if tr.state is State.FINISHED:
            break
    assert t == 2 * S
    assert out.command.tolist() == [[0.0, 0.0, 0.0]] and kinds(out) == [TrackerEvent.FINISHED]
    summary = out.events[0].value
    assert summary['samples'] == 10 and summary['rms'] == pytest.approx(0.0, abs=1e-12)
    assert tr.tick(t + S, 1).command is None


def test_loop_reports_each_lap():
    """loop: true restarts the trajectory and reports each lap's statistics."""
    line = AnalyticTrajectory('line', 1.0, 1.0)
    tr = started(TrackerConfig(dt=0.1, start_delay=0.0, loop=True), line, t=S)
    laps = []
    for k in range(1, 26):
        t = S + k * 100 * MS
        tr.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), t, t)
        laps += [e for e in tr.tick(t, 1).events if e.kind == TrackerEvent.LAP]
    assert len(laps) == 2 and tr.state is State.TRACKING
    assert [lap.value['samples'] for lap in laps] == [9, 10]  # the start tick had none


def test_stop_and_start():
    """stop(): zero and a summary, held; start(): tracking restarts from a new start time."""
    tr = started(TrackerConfig(dt=0.02, start_delay=0.0))
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 20 * MS, S + 20 * MS)
    out = tr.stop()
    assert out.command.tolist() == [[0.0, 0.0, 0.0]] and kinds(out) == [TrackerEvent.STOPPED]
    assert tr.state is State.STOPPED and tr.tick(S + 40 * MS, 1).command is None
    tr.start()
    assert tr.state is State.WAITING_FOR_LISTENER
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S + 60 * MS, S + 60 * MS)
    tr.tick(S + 60 * MS, 1)
    assert tr.state is State.TRACKING and tr.start_time == S + 60 * MS


def test_without_autostart_it_waits_for_start():
    """Without autostart: stopped with odometry flowing, until start()."""
    tr = Tracker(TrackerConfig(autostart=False, start_delay=0.0), CIRCLE)
    tr.odometry((0.0, -2.0, 0.0), (0.0, 0.0, 0.0), S, S)
    assert tr.state is State.STOPPED and tr.tick(S, 1).command is None
    tr.start()
    tr.tick(S, 1)
    assert tr.state is State.TRACKING


def test_new_trajectory_restarts_and_a_finished_run_runs_again():
    """set_trajectory() restarts the time; after finishing it tracks the new one."""
    tr = started(TrackerConfig(dt=0.02, start_delay=0.0), AnalyticTrajectory('line', 1.0, 0.1))
    tr.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 2 * S, 2 * S)
    tr.tick(2 * S, 1)
    assert tr.state is State.FINISHED
    tr.set_trajectory(CIRCLE)
    assert tr.state is State.WAITING_FOR_LISTENER and tr.start_time is None
    tr.tick(2 * S, 1)
    assert tr.state is State.TRACKING


def test_bad_odometry_refused():
    """A NaN odometry or a bad stamp is refused and changes nothing; older odometry is ignored."""
    tr = started()
    for eta, stamp in (((math.nan, 0.0, 0.0), 2 * S), ((0.0, 0.0, 0.0), None)):
        assert kinds(tr.odometry(eta, (0.0, 0.0, 0.0), stamp, 2 * S)) == [
            TrackerEvent.REFUSED_ODOMETRY]
    assert tr.odometry((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), S // 2, 2 * S) == ()
    assert tr.tick(2 * S, 1).errors is None  # nothing was measured


def test_absurd_odometry_gives_a_zero_command():
    """A pose so far off that the law overflows: zero command, one event."""
    tr = started(TrackerConfig(dt=0.02, start_delay=0.0, gains=(1e300, 1e300, 1.0)))
    tr.odometry((-1e300, 1e300, 0.0), (0.0, 0.0, 1e308), S + 20 * MS, S + 20 * MS)
    out = tr.tick(S + 20 * MS, 1)
    assert out.command.tolist() == [[0.0, 0.0, 0.0]]
    assert kinds(out) == [TrackerEvent.REFUSED_COMMAND]


@pytest.mark.parametrize('lookahead_law', [False, True])
def test_offline_closed_loop_with_the_plant(lookahead_law):
    """Plant and tracker stepped in integer time: a figure8 lap tracked to 0.014 mm RMS."""
    figure8 = AnalyticTrajectory('figure8', 1.0, 20.0)
    eta0, _ = figure8.sample(0.0)
    plant = Plant(PlantConfig(dt=0.02, holonomic=not lookahead_law, integration_method='exact'),
                  tuple(eta0))
    tr = Tracker(TrackerConfig(dt=0.02, start_delay=0.0, lookahead_law=lookahead_law),
                 figure8)
    t = S
    while tr.state is not State.FINISHED:
        plant.advance(t)
        tr.odometry(plant.pose(), plant.twist(), t, t)
        out = tr.tick(t, 1)
        if out.command is not None:
            plant.command(0, out.command[0].tolist(), t)
        t += 20 * MS
    assert tr.summaries[-1]['samples'] == 1000
    assert tr.summaries[-1]['rms'] < 5e-5  # 0.014 mm: the sampled-data loop's own error


def test_accel_limits_ramp_the_commands():
    """The commands' (u, v) change by at most max_linear_accel dt, r by max_angular_accel dt."""
    line = AnalyticTrajectory('line', 10.0, 10.0)  # 1 m/s from the start
    config = TrackerConfig(dt=0.1, start_delay=0.0, gains=(0.0, 0.0, 0.0), max_linear_accel=0.5,
                           max_angular_accel=1.0)
    tr = Tracker(config, line)
    commands = []
    for k in range(40):
        t = S + k * 100 * MS
        tr.odometry(tuple(line.sample(0.0)[0]), (0.0, 0.0, 0.0), t, t)
        commands.append(tr.tick(t, 1).command[0].tolist())
    speeds = [math.hypot(u, v) for u, v, _ in commands]
    assert speeds[:3] == pytest.approx([0.05, 0.1, 0.15], abs=1e-12)  # from rest
    assert max(abs(b - a) for a, b in zip(speeds, speeds[1:])) <= 0.05 + 1e-12
    assert speeds[-1] == pytest.approx(1.0)


@pytest.mark.parametrize('final_error, timeout, goal, finished_after', [
    (0.01, 0.0, 'reached', 0.0),       # within tolerance at the end
    (0.5, 0.0, 'timed out', 0.0),      # no goal_timeout: the end is the end
    (0.5, 2.0, 'timed out', 2.0),      # held toward the goal until goal_timeout
])
def test_goal_tolerance_and_timeout(final_error, timeout, goal, finished_after):
    """A run that is not looped ends reached, or timed out goal_timeout after the end."""
    line = AnalyticTrajectory('line', 1.0, 1.0)
    tr = started(TrackerConfig(dt=0.1, start_delay=0.0, goal_timeout=timeout), line)
    end, _ = line.sample(1.0)
    t, out = S, None
    while tr.state is not State.FINISHED:
        t += 100 * MS
        tr.odometry((end[0] - final_error, end[1], end[2]), (0.0, 0.0, 0.0), t, t)
        out = tr.tick(t, 1)
        if tr.state is State.TRACKING and (t - S) * 1e-9 > 1.0:
            assert out.command[0, 0] > 0.0  # driving on toward the goal, no feedforward
    assert (t - S) * 1e-9 == pytest.approx(1.0 + finished_after)
    summary = out.events[-1].value
    assert summary['goal'] == goal
    assert summary['goal_error'][0] == pytest.approx(final_error)
