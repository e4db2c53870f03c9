"""
Bench 2c's baseline: the code before the one-tracker rework, kept as it was to time it.

The tracker for a fleet: N robots, one trajectory, the law evaluated for all robots at once.

Robot i tracks the trajectory shifted (translated) so that it starts at the robot's start pose.
The fleet moves together through the states of ``tracker.State``: it waits until every robot
has odometry and every command topic a subscriber, settles for ``start_delay``, tracks, and
finishes at the end of a trajectory that is not looped. A robot whose odometry is older than
``odom_timeout`` gets zero commands until its odometry returns; the others go on. Odometry far
older than the last (a restarted simulator) starts the run again.

Odometry is only stored when it arrives (one call per message); each tick evaluates the
tracking errors of the new samples and the commands of every robot with one numpy expression
per step of the single-robot law (``control``, which takes rows). Nothing here logs or reads
a clock; ``tick`` returns the (N, 3) commands and the events (``plant.Event``).
"""

from dataclasses import dataclass, field
import math
from typing import Optional

from baseline.tracker import (
    CLOCK_BACK, FINISHED, LAP, OUTAGE, REFUSED_COMMAND, REFUSED_ODOMETRY, RESUMED, StartUp,
    State, STOPPED)
from mobile_robot_kinematics.core.control import (
    lookahead_command, pose_error, rate_limit, saturate, tracking_command)
from mobile_robot_kinematics.core.events import Event
import numpy as np


@dataclass
class FleetOutput:
    """What a tick produced: commands (N, 3) to send (or None), references, events."""

    command: Optional[np.ndarray] = None
    reference: Optional[np.ndarray] = None   # (N, 3) poses of the shifted trajectories now
    error: Optional[np.ndarray] = None       # (N, 3) body-frame errors of the new samples
    events: list = field(default_factory=list)


class FleetTracker(StartUp):
    """N robots tracking one trajectory, each shifted to start at its start pose."""

    def _zero_command(self):
        return np.zeros((self.count, 3))

    def __init__(self, config, trajectory, start_poses):
        """Wait for odometry (or stay stopped without autostart); start_poses is (N, 3)."""
        self.config = config
        self.start_poses = np.array(start_poses, dtype=float).reshape(-1, 3)
        n = self.count = self.start_poses.shape[0]
        self.eta = np.zeros((n, 3))
        self.zeta = np.zeros((n, 3))
        self.stamp = np.full(n, -1, dtype=np.int64)
        self.received = np.full(n, -1, dtype=np.int64)
        self._fresh = np.zeros(n, dtype=bool)
        self._out = np.zeros(n, dtype=bool)
        self._sent, self._sent_ns = np.zeros((n, 3)), None
        self.summaries = []
        self.state = State.WAITING_FOR_ODOMETRY if config.autostart else State.STOPPED
        self.set_trajectory(trajectory, keep_state=True)

    # The run ----------------------------------------------------------------------------------

    def set_trajectory(self, trajectory, keep_state=False):
        """Replace the trajectory (each robot's copy shifted to its start); the run restarts."""
        self.trajectory = trajectory
        start, _ = trajectory.sample(0.0)
        self.shift = np.zeros((self.count, 3))
        self.shift[:, :2] = self.start_poses[:, :2] - start[:2]
        self._restart()
        if not keep_state and (self.state is not State.STOPPED or self.config.autostart):
            self.state = self._waiting_state()

    def _restart(self):
        self.start_time = None
        self._matched_since = None
        self._lap = 0
        self._restart_stats()
        self._tau = 0.0

    def _waiting_state(self):
        if (self.stamp < 0).any():
            return State.WAITING_FOR_ODOMETRY
        return State.TRACKING if self.start_time is not None else State.WAITING_FOR_LISTENER

    @property
    def running(self):
        """Return True unless stopped or finished."""
        return self.state not in (State.STOPPED, State.FINISHED)

    def start(self):
        """(Re)start the trajectory for every robot at the next tick with odometry."""
        self._restart()
        self.state = self._waiting_state()

    def stop(self):
        """Hold: zero commands for all and the run's summary, if any."""
        out = FleetOutput(command=np.zeros((self.count, 3)))
        self._sent = out.command
        if self.running and self._samples.any():
            out.events.append(self._summary(STOPPED))
        self.state = State.STOPPED
        return out

    def trajectory_time(self, t_ns):
        """Return the trajectory time (s) of a clock time, lap-wrapped when looping."""
        tau = (t_ns - self.start_time) * 1e-9
        duration = self.trajectory.duration
        return np.mod(tau, duration) if self.config.loop and duration > 0.0 else tau

    def reference(self, tau, rows=slice(None)):
        """Return the shifted references (N, 3) of ``rows`` at trajectory time(s) tau, rates."""
        eta, eta_dot = self.trajectory.sample(tau)
        return eta + self.shift[rows], eta_dot

    def summary(self):
        """Return the fleet's statistics: RMS over all samples, max, worst robot, goal."""
        samples = int(self._samples.sum())
        per_robot = np.sqrt(self._sum_sq / np.maximum(self._samples, 1))
        worst = int(np.argmax(per_robot))
        end, _ = self.reference(self.trajectory.duration)
        ex, ey, epsi = pose_error(end.T, self.eta.T)
        tolerance = self.config.goal_tolerance
        reached = int(np.sum((np.hypot(ex, ey) <= tolerance[0]) & (np.abs(epsi) <= tolerance[1])))
        return {'duration': self._tau, 'robots': self.count, 'samples': samples,
                'rms': math.sqrt(self._sum_sq.sum() / samples) if samples else math.nan,
                'max': float(self._max.max()), 'worst_robot': worst,
                'worst_rms': float(per_robot[worst]), 'rms_per_robot': per_robot,
                'reached': reached}

    def _summary(self, kind):
        summary = self.summary()
        self.summaries.append(summary)
        return Event(kind, value=summary)

    # Inputs -----------------------------------------------------------------------------------

    def odometry(self, i, eta, zeta, stamp_ns, now_ns):
        """Store robot i's odometry sample (stamped stamp_ns, received at now_ns); events."""
        if stamp_ns is None or not all(math.isfinite(c) for c in (*eta, *zeta)):
            return [Event(REFUSED_ODOMETRY, i, (eta, zeta))]
        events = []
        if stamp_ns < self.stamp[i]:
            if self.stamp[i] - stamp_ns <= self.config.odom_timeout * 1e9:
                return events  # older than what we have
            # Far older: a new time base (a restarted simulator): the run starts again once
            # every robot has odometry of it.
            events.append(Event(CLOCK_BACK, i, (int(self.stamp[i]) - stamp_ns) * 1e-9))
            self.stamp[:] = self.received[:] = -1
            self._restart()
            if self.running:
                self.state = State.WAITING_FOR_ODOMETRY
        self.eta[i], self.zeta[i] = eta, zeta
        self.stamp[i], self.received[i] = stamp_ns, now_ns
        self._fresh[i] = True
        if self.state is State.WAITING_FOR_ODOMETRY and self.stamp.min() >= 0:
            self.state = State.WAITING_FOR_LISTENER
        return events

    def tick(self, now_ns, listeners_ready):
        """Return the commands for now_ns; ``listeners_ready()``: every command topic heard."""
        out = self._tick(now_ns, listeners_ready)
        if out.command is not None:
            self._sent, self._sent_ns = out.command, now_ns
        return out

    def _tick(self, now_ns, listeners_ready):
        out = FleetOutput()
        if now_ns is None or not self.running or self.state is State.WAITING_FOR_ODOMETRY:
            return out
        if self.start_time is None:
            if not self._settled(now_ns, listeners_ready(), out):
                return out
            self._fresh[:] = False  # measured before the start: not part of the run
        self._measure(out)
        if not self.config.loop and (self.stamp.min() - self.start_time) * 1e-9 >= \
                self.trajectory.duration:
            self.state = State.FINISHED
            out.command = np.zeros((self.count, 3))
            out.events.append(self._summary(FINISHED))
            return out
        out.command = self._command(now_ns, out)
        out.reference, _ = self.reference(self.trajectory_time(now_ns))
        return out

    def _measure(self, out):
        """Count the position errors of the samples that came since the last tick."""
        duration = self.trajectory.duration
        tau = (self.stamp - self.start_time) * 1e-9
        if self.config.loop and duration > 0.0:
            lap = int(tau.max() // duration)
            if lap > self._lap:
                out.events.append(self._summary(LAP))
                self._lap = lap
                self._restart_stats()
            tau = np.mod(tau, duration)
        new = self._fresh & (tau >= 0.0) & (tau <= duration + 1e-9)
        self._fresh[:] = False
        if not new.any():
            return
        eta_d, _ = self.reference(tau[new], new)
        ex, ey, epsi = pose_error(eta_d.T, self.eta[new].T)
        error = np.hypot(ex, ey)
        self._sum_sq[new] += error * error
        self._samples[new] += 1
        self._max[new] = np.maximum(self._max[new], error)
        self._final[new] = error
        self._tau = float(tau[new].max())

    def _restart_stats(self):
        n = self.count
        self._sum_sq, self._samples = np.zeros(n), np.zeros(n, dtype=np.int64)
        self._max, self._final = np.zeros(n), np.full(n, math.nan)

    def _command(self, now_ns, out):
        """Return the law's commands (N, 3), zero for robots in outage or beyond range."""
        cfg = self.config
        t_mid = now_ns + int(0.5 * cfg.dt * 1e9)
        eta_d, _ = self.reference(self.trajectory_time(self.stamp))
        eta_ff, eta_dot_ff = self.reference(self.trajectory_time(t_mid))
        eta = self.eta.T
        with np.errstate(over='ignore', invalid='ignore'):
            psi = eta[2] + self.zeta[:, 2] * (t_mid - self.stamp) * 1e-9
            psi = np.where(np.isfinite(psi), psi, eta[2])
            if cfg.lookahead_law:
                command = lookahead_command(eta, eta_d.T, eta_ff.T, eta_dot_ff, cfg.gains,
                                            cfg.lookahead, psi)
            else:
                command = tracking_command(eta, eta_d.T, eta_dot_ff, cfg.gains, psi)
            command = saturate(command, cfg.max_linear_speed, cfg.max_angular_speed)
            if cfg.max_linear_accel or cfg.max_angular_accel:
                held = cfg.dt if self._sent_ns is None else (now_ns - self._sent_ns) * 1e-9
                command = rate_limit(self._sent.T, command, cfg.max_linear_accel,
                                     cfg.max_angular_accel, held)
        command = np.stack(command, axis=-1)
        bad = ~np.all(np.isfinite(command), axis=1)
        if bad.any():
            out.events.append(Event(REFUSED_COMMAND, value=int(bad.sum())))
            command[bad] = 0.0
        out_now = (now_ns - self.received) * 1e-9 > cfg.odom_timeout
        if (out_now & ~self._out).any():
            out.events.append(Event(OUTAGE, value=np.flatnonzero(out_now & ~self._out)))
        if (self._out & ~out_now).any():
            out.events.append(Event(RESUMED, value=np.flatnonzero(self._out & ~out_now)))
        self._out = out_now
        command[out_now] = 0.0
        return command
