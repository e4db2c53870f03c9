"""
Bench 2c's baseline: the code before the one-tracker rework, kept as it was to time it.

The controller's behaviour as a state machine driven by explicit integer-nanosecond times.

States (``State``): waiting for odometry -> waiting for a listener (nobody subscribes to the
commands yet) -> settling (``start_delay`` of zero commands while DDS discovery settles) ->
tracking -> (with ``goal_timeout``, holding the final pose until it is within ``goal_tolerance``
or the timeout passes) -> finished (a trajectory that is not looped). Odometry older than
``odom_timeout`` puts it in outage (zero commands) until odometry returns; ``stop()`` holds it
stopped until ``start()``.

Tracking: the error is taken at the odometry's stamp; the feedforward and the heading in J^-1
are evaluated for the middle of the interval over which the command is held (the heading
predicted with the measured yaw rate). The trajectory starts at a tick with odometry, not at
the first odometry's stamp: a backlog queued during start-up would put that stamp in the past.

Nothing here logs or reads a clock: ``odometry`` and ``tick`` return an ``Output`` with the
command, the reference, the tracking error and the events (``plant.Event``) to report.
"""

from dataclasses import dataclass, field
import enum
import math
from typing import Optional

from mobile_robot_kinematics.core.control import (
    body_error, lookahead_command, pose_error, rate_limit, saturate, tracking_command)
from mobile_robot_kinematics.core.events import Event
from mobile_robot_kinematics.core.kinematics import world_to_body, ZETA_ZERO
import numpy as np

# Event kinds.
STARTED = 'started'
WAITING = 'waiting_for_listener'
OUTAGE = 'outage'                # value: odom_timeout in s
RESUMED = 'resumed'
LAP = 'lap'                      # value: the lap's summary
FINISHED = 'finished'            # value: the run's summary
STOPPED = 'stopped'              # value: the run's summary
REFUSED_ODOMETRY = 'refused_odometry'
REFUSED_COMMAND = 'refused_command'
CLOCK_BACK = 'clock_back'        # value: how far back the odometry jumped, in s


def _sample(trajectory, t):
    """Sample one time through the array path, as every sample was before the one-time path."""
    eta, eta_dot = trajectory.sample(np.atleast_1d(np.asarray(t, dtype=float)))
    return eta[0], eta_dot[0]


class State(enum.Enum):
    """Where the tracker is."""

    WAITING_FOR_ODOMETRY = 'waiting for odometry'
    WAITING_FOR_LISTENER = 'waiting for a listener'
    SETTLING = 'settling'
    TRACKING = 'tracking'
    OUTAGE = 'odometry outage'
    FINISHED = 'finished'
    STOPPED = 'stopped'


@dataclass(frozen=True)
class TrackerConfig:
    """The tracker's settings; see the controller's parameters for meanings and units."""

    dt: float = 0.1
    gains: tuple = (1.0, 1.0, 1.0)
    lookahead_law: bool = False
    lookahead: float = 0.1
    max_linear_speed: float = 0.0
    max_angular_speed: float = 0.0
    loop: bool = False
    autostart: bool = True
    start_delay: float = 0.25
    odom_timeout: float = 0.5
    max_linear_accel: float = 0.0
    max_angular_accel: float = 0.0
    goal_tolerance: tuple = (0.05, 0.1)
    goal_timeout: float = 0.0


@dataclass
class TrackingStats:
    """Position error statistics over the odometry samples of one run of the trajectory."""

    samples: int = 0
    sum_sq: float = 0.0
    max_error: float = 0.0
    final_error: float = math.nan
    duration: float = 0.0

    def add(self, error, tau):
        """Count one sample's position error (m) at trajectory time tau (s)."""
        self.samples += 1
        self.sum_sq += error * error
        self.max_error = max(self.max_error, error)
        self.final_error = error
        self.duration = tau

    @property
    def rms(self):
        """Return the RMS position error in metres."""
        return math.sqrt(self.sum_sq / self.samples) if self.samples else math.nan

    goal: Optional[str] = None            # 'reached' or 'timed out', once the run ended
    goal_error: tuple = (math.nan, math.nan)  # distance (m), heading error (rad) at the end

    def summary(self):
        """Return the statistics as a dict: duration, rms, max, final, samples, goal."""
        return {'duration': self.duration, 'rms': self.rms, 'max': self.max_error,
                'final': self.final_error, 'samples': self.samples, 'goal': self.goal,
                'goal_error': self.goal_error}


@dataclass
class Output:
    """What one input produced: a command to send, the reference, the error, the events."""

    command: Optional[tuple] = None
    reference: Optional[tuple] = None     # (eta_d, zeta_d in the body frame) at the tick
    error: Optional[tuple] = None         # body-frame (x, y, yaw) error at the odometry stamp
    events: list = field(default_factory=list)


class StartUp:
    """The start shared by Tracker and FleetTracker: a listener, then start_delay of zeros."""

    def _settled(self, now_ns, heard, out):
        """Wait for listeners and start_delay; return True once the trajectory started."""
        if not heard:
            self._matched_since = None
            self.state = State.WAITING_FOR_LISTENER
            out.events.append(Event(WAITING))
            return False
        if self._matched_since is None:
            self._matched_since = now_ns
        if (now_ns - self._matched_since) * 1e-9 < self.config.start_delay:
            self.state = State.SETTLING
            out.command = self._zero_command()
            return False
        self.start_time = now_ns
        self.state = State.TRACKING
        out.events.append(Event(STARTED))
        return True


class Tracker(StartUp):
    """Tracks a trajectory (``trajectories.Trajectory``) with the law of ``control``."""

    def _zero_command(self):
        return ZETA_ZERO

    def __init__(self, config, trajectory):
        """Start waiting for odometry (or stopped, without autostart)."""
        self.config = config
        self.trajectory = trajectory
        self.state = State.WAITING_FOR_ODOMETRY if config.autostart else State.STOPPED
        self.summaries = []
        self._odom = None
        self._odom_rx = None
        self._sent = (ZETA_ZERO, None)  # the last command and its time, for the rate limit
        self._restart()

    def _restart(self):
        self.start_time = None
        self._matched_since = None
        self._lap = 0
        self.stats = TrackingStats()

    def _waiting_state(self):
        if self._odom is None:
            return State.WAITING_FOR_ODOMETRY
        return State.TRACKING if self.start_time is not None else State.WAITING_FOR_LISTENER

    @property
    def running(self):
        """Return True unless stopped or finished."""
        return self.state not in (State.STOPPED, State.FINISHED)

    # Inputs -----------------------------------------------------------------------------------

    def set_trajectory(self, trajectory):
        """Replace the trajectory; it restarts at the next tick with odometry."""
        self.trajectory = trajectory
        self._restart()
        if self.state is not State.STOPPED or self.config.autostart:
            self.state = self._waiting_state()

    def start(self):
        """(Re)start the trajectory at the next tick with odometry."""
        self._restart()
        self.state = self._waiting_state()

    def stop(self):
        """Hold: return the zero command to send and the summary event of the run, if any."""
        out = Output(command=ZETA_ZERO)
        self._sent = (ZETA_ZERO, self._sent[1])
        if self.running and self.stats.samples:
            out.events.append(self._summary(STOPPED))
        self.state = State.STOPPED
        return out

    def trajectory_time(self, t_ns):
        """Return the trajectory time (s) of a clock time t_ns, lap-wrapped when looping."""
        return self._tau(t_ns)

    def _tau(self, t_ns):
        """Return the trajectory time of a clock time, lap-wrapped when looping."""
        tau = (t_ns - self.start_time) * 1e-9
        duration = self.trajectory.duration
        return tau % duration if self.config.loop and duration > 0.0 else tau

    def _summary(self, kind):
        summary = self.stats.summary()
        self.summaries.append(summary)
        return Event(kind, value=summary)

    def odometry(self, eta, zeta, stamp_ns, now_ns):
        """Take one odometry sample (eta, zeta stamped stamp_ns) received at now_ns."""
        out = Output()
        if not all(math.isfinite(c) for c in (*eta, *zeta)) or stamp_ns is None:
            out.events.append(Event(REFUSED_ODOMETRY, value=(eta, zeta)))
            return out
        if self._odom is not None and stamp_ns < self._odom[2]:
            if self._odom[2] - stamp_ns <= self.config.odom_timeout * 1e9:
                return out  # older than what we have
            # Far older: a new time base (a restarted simulator): the run starts again.
            out.events.append(Event(CLOCK_BACK, value=(self._odom[2] - stamp_ns) * 1e-9))
            self._restart()
            if self.running:
                self.state = State.WAITING_FOR_LISTENER
        self._odom = (tuple(eta), tuple(zeta), stamp_ns)
        self._odom_rx = now_ns
        if self.state is State.WAITING_FOR_ODOMETRY:
            self.state = State.WAITING_FOR_LISTENER
        if self.state is not State.TRACKING:
            return out
        tau = (stamp_ns - self.start_time) * 1e-9
        if tau < 0.0:
            return out  # measured before the start
        duration = self.trajectory.duration
        if self.config.loop and duration > 0.0:
            lap = int(tau // duration)
            if lap > self._lap:
                out.events.append(self._summary(LAP))
                self._lap = lap
                self.stats = TrackingStats()
        tau = self._tau(stamp_ns)
        if tau > duration + 1e-9:
            return out  # past the end, before the tick finishes: not part of the run
        eta_d, _ = _sample(self.trajectory, tau)
        out.error = body_error(eta_d, eta)
        self.stats.add(math.hypot(out.error[0], out.error[1]), tau)
        return out

    def tick(self, now_ns, listeners):
        """Return the command for now_ns; ``listeners`` = subscribers of the commands."""
        out = self._tick(now_ns, listeners)
        if out.command is not None:
            self._sent = (out.command, now_ns)
        return out

    def _tick(self, now_ns, listeners):
        out = Output()
        if now_ns is None or not self.running or self._odom is None:
            return out
        cfg = self.config
        if (now_ns - self._odom_rx) * 1e-9 > cfg.odom_timeout:
            if self.state is not State.OUTAGE:
                self.state = State.OUTAGE
                out.events.append(Event(OUTAGE, value=cfg.odom_timeout))
            out.command = ZETA_ZERO
            return out
        if self.state is State.OUTAGE:
            self.state = self._waiting_state()
            out.events.append(Event(RESUMED))
        eta, zeta, stamp = self._odom
        if self.start_time is None and not self._settled(now_ns, listeners > 0, out):
            return out
        past_end = (stamp - self.start_time) * 1e-9 - self.trajectory.duration
        if not cfg.loop and past_end >= 0.0 and self._goal_done(eta, past_end):
            self.state = State.FINISHED
            out.command = ZETA_ZERO
            out.events.append(self._summary(FINISHED))
            return out
        out.command = self._command(eta, zeta, stamp, now_ns, out,
                                    hold=not cfg.loop and past_end >= 0.0)
        eta_now, eta_dot_now = _sample(self.trajectory, self._tau(now_ns))
        out.reference = (eta_now, world_to_body(eta_now[2], eta_dot_now))
        return out

    def _goal_done(self, eta, past_end):
        """Past the end: record the goal error; return True once within tolerance or too late."""
        ex, ey, epsi = pose_error(_sample(self.trajectory, self.trajectory.duration)[0], eta)
        self.stats.goal_error = (math.hypot(ex, ey), abs(epsi))
        tolerance = self.config.goal_tolerance
        if self.stats.goal_error[0] <= tolerance[0] and self.stats.goal_error[1] <= tolerance[1]:
            self.stats.goal = 'reached'
        elif past_end >= self.config.goal_timeout:
            self.stats.goal = 'timed out'
        return self.stats.goal is not None

    def _command(self, eta, zeta, stamp, now_ns, out, hold=False):
        """Return the law's command (limited); ``hold``: toward the final pose, no feedforward."""
        cfg = self.config
        # The command is held over [now, now + dt]: aim the feedforward at its middle.
        t_mid = now_ns + int(0.5 * cfg.dt * 1e9)
        if hold:
            eta_d = eta_ff = _sample(self.trajectory, self.trajectory.duration)[0]
            eta_dot_ff = np.zeros(3)
        else:
            eta_d, _ = _sample(self.trajectory, self._tau(stamp))
            eta_ff, eta_dot_ff = _sample(self.trajectory, self._tau(t_mid))
        psi = eta[2] + zeta[2] * (t_mid - stamp) * 1e-9
        if not math.isfinite(psi):
            psi = eta[2]  # an absurd yaw rate in the odometry: do not extrapolate
        with np.errstate(over='ignore', invalid='ignore'):
            if cfg.lookahead_law:
                command = lookahead_command(eta, eta_d, eta_ff, eta_dot_ff, cfg.gains,
                                            cfg.lookahead, psi)
            else:
                command = tracking_command(eta, eta_d, eta_dot_ff, cfg.gains, psi)
            command = saturate(command, cfg.max_linear_speed, cfg.max_angular_speed)
        if not all(math.isfinite(c) for c in command):
            out.events.append(Event(REFUSED_COMMAND))
            return ZETA_ZERO
        previous, sent_ns = self._sent
        if cfg.max_linear_accel or cfg.max_angular_accel:
            held = cfg.dt if sent_ns is None else max(0, now_ns - sent_ns) * 1e-9
            command = rate_limit(previous, command, cfg.max_linear_accel,
                                 cfg.max_angular_accel, held)
        return command
