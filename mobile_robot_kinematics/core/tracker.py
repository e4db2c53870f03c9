"""
The controller's behaviour for N robots, a state machine driven by integer-nanosecond times.

One robot is a fleet of one; robot i tracks the trajectory translated to start at its start
pose. ``State``: waiting for odometry -> waiting for a listener -> settling (``start_delay`` of
zeros) -> tracking -> finished. The start waits for every robot's odometry and listener; one
still silent ``odom_timeout`` after the others are ready is lost (it joins when it reports).
Each sample's error is taken at its stamp (at the next tick); feedforward and heading at the
middle of the interval the command is held. Per robot: outage (zeros) past ``odom_timeout``,
goal hold past the end until within ``goal_tolerance`` or ``goal_timeout``; the run finishes
when every robot not lost is done. Plain math per robot below ``VECTOR_MIN`` robots, numpy from
there. Nothing here logs or reads a clock: ``odometry`` and ``tick`` return what happened.
"""

from dataclasses import dataclass, field
import enum
import math
from typing import Optional

from mobile_robot_kinematics.core.control import body_error, pose_error
from mobile_robot_kinematics.core.events import Event, TrackerEvent
from mobile_robot_kinematics.core.kinematics import body_to_world_cs
from mobile_robot_kinematics.core.tracker_stats import ErrorStats
from mobile_robot_kinematics.core.tracking_law import commands, VECTOR_MIN
import numpy as np

NONE = -1        # no odometry (stamp), or no time
NO_EVENTS = ()


class State(enum.Enum):
    """Where the run is."""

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


@dataclass(slots=True)
class Output:
    """What a tick produced: commands (N, 3) to send, references, the samples' errors, events."""

    command: Optional[np.ndarray] = None  # (N, 3) body twists, one row a robot
    reference: Optional[tuple] = None     # (eta_d (N, 3), zeta_d (N, 3) body twist) now
    errors: Optional[tuple] = None        # (robots, stamps, body-frame (x, y, yaw) errors)
    events: list = field(default_factory=list)


class Tracker:
    """N robots tracking one trajectory (``trajectories.Trajectory``) with the law of control."""

    def __init__(self, config, trajectory, start_poses=None):
        """Wait for odometry (stopped without autostart); start_poses (N, 3) shift the copies."""
        self.config = config
        self.start_poses = None if start_poses is None else np.array(
            start_poses, dtype=float).reshape(-1, 3)
        n = self.count = 1 if start_poses is None else self.start_poses.shape[0]
        self.eta, self.zeta = np.zeros((n, 3)), np.zeros((n, 3))
        self._rows = self.eta.reshape(-1), self.zeta.reshape(-1)
        self.stamp = np.full(n, NONE, dtype=np.int64)
        self.received = np.full(n, NONE, dtype=np.int64)
        self._no_hold = np.zeros(n, dtype=bool)  # shared, never written
        self._forget()
        self.sent, self.sent_ns = np.zeros((n, 3)), None  # the latest commands, and when
        self.summaries = []
        self.state = State.WAITING_FOR_ODOMETRY if config.autostart else State.STOPPED
        self.set_trajectory(trajectory, keep_state=True)

    # The run ----------------------------------------------------------------------------------

    def set_trajectory(self, trajectory, keep_state=False):
        """Replace the trajectory (each robot's copy shifted to its start); the run restarts."""
        self.trajectory = trajectory
        self.shift = np.zeros((self.count, 3))
        if self.start_poses is not None:
            start, _ = trajectory.sample_one(0.0)
            self.shift[:, :2] = self.start_poses[:, :2] - start[:2]
        self._shift_rows = self.shift.tolist()
        self._sampled = None, None  # (tau, sample): lock-step samples one time thrice a tick
        self._restart()
        if not keep_state and (self.state is not State.STOPPED or self.config.autostart):
            self.state = self._waiting_state()

    def _forget(self):
        """Forget every robot's odometry: at the start, and on a new time base."""
        self.stamp[:] = self.received[:] = NONE
        self.heard, self.lost = np.zeros(self.count, dtype=bool), np.zeros(self.count, dtype=bool)
        self.outage = self._no_hold  # no robot: the one shared empty mask
        self._heard_count = self._lost_count = 0

    def _restart(self):
        n = self.count
        self.start_time = self._matched_since = self._ready_since = None
        self._lap = 0
        self.done, self._done_count = np.zeros(n, dtype=bool), 0
        self.goal = [None] * n
        self.goal_error = np.full((n, 2), math.nan)
        self._restart_stats()

    def _restart_stats(self):
        n = self.count
        self._pending = [], [], []  # robots, stamps, etas of the samples since the last tick
        self.stats = ErrorStats(n)

    @property
    def live_count(self):
        """Return how many robots are not lost (those a lock-step answer waits for)."""
        return self.count - self._lost_count

    def _waiting_state(self):
        if not self._heard_count:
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
        """Hold: zero commands for every robot, and the run's summary if it had samples."""
        out = Output(command=np.zeros((self.count, 3)))
        self.sent = out.command
        if self._pending[0]:
            self._measure(out)
        if self.running and self.stats.samples.any():
            out.events.append(self._summary(TrackerEvent.STOPPED))
        self.state = State.STOPPED
        return out

    def trajectory_time(self, t_ns):
        """Return the trajectory time (s) of clock time(s) (ns), lap-wrapped when looping."""
        tau = (t_ns - self.start_time) * 1e-9
        duration = self.trajectory.duration
        if self.config.loop and duration > 0.0:
            return np.mod(tau, duration) if isinstance(tau, np.ndarray) else tau % duration
        return tau

    def reference_one(self, i, tau):
        """Return robot i's shifted reference pose and rate (3-tuples) at trajectory time tau."""
        (x, y, psi), eta_dot = self._sample(tau)
        dx, dy, _ = self._shift_rows[i]
        return (x + dx, y + dy, psi), eta_dot

    def _sample(self, tau):
        if tau != self._sampled[0]:
            self._sampled = tau, self.trajectory.sample_one(tau)
        return self._sampled[1]

    def reference(self, tau, rows=slice(None)):
        """Return the shifted references (rows, 3) at trajectory time(s) tau, and their rates."""
        eta, eta_dot = self.trajectory.sample(np.asarray(tau, dtype=float))
        return eta + self.shift[rows], eta_dot

    # Statistics -------------------------------------------------------------------------------

    def summary(self):
        """Return the run's statistics: per robot and for the fleet (one format for 1 and N)."""
        return self.stats.summary(self.goal, self.goal_error, self.lost)

    def _summary(self, kind):
        summary = self.summary()
        self.summaries.append(summary)
        return Event(kind, value=summary)

    # Inputs -----------------------------------------------------------------------------------

    def odometry(self, eta, zeta, stamp_ns, now_ns, robot=0):
        """Take robot's sample (eta, zeta stamped stamp_ns) received at now_ns; return events."""
        i, finite = robot, math.isfinite
        if stamp_ns is None or not (finite(eta[0]) and finite(eta[1]) and finite(eta[2]) and
                                    finite(zeta[0]) and finite(zeta[1]) and finite(zeta[2])):
            return [Event(TrackerEvent.REFUSED_ODOMETRY, i, (eta, zeta))]
        events, last = NO_EVENTS, self.stamp.item(i)
        if stamp_ns < last:
            if last - stamp_ns <= self.config.odom_timeout * 1e9:
                return events  # older than what we have
            # Far older: a new time base (a restarted simulator): the run starts again.
            events = [Event(TrackerEvent.CLOCK_BACK, i, (last - stamp_ns) * 1e-9)]
            self._forget()
            self._restart()
            if self.running:
                self.state = State.WAITING_FOR_ODOMETRY
        k, rows = 3 * i, self._rows  # flat views: a row written as floats, one at a time
        rows[0][k], rows[0][k + 1], rows[0][k + 2] = eta
        rows[1][k], rows[1][k + 1], rows[1][k + 2] = zeta
        self.stamp[i], self.received[i] = stamp_ns, now_ns
        if not self.heard.item(i):
            self.heard[i] = True
            self._heard_count += 1
            if self.state is State.WAITING_FOR_ODOMETRY and self._heard_count == self.count:
                self.state = State.WAITING_FOR_LISTENER
        if self.lost.item(i):
            self.lost[i] = False
            self._lost_count -= 1
        if self.start_time is not None and (self.state is State.TRACKING or
                                            self.state is State.OUTAGE):
            self._pending[0].append(i)  # measured at the next tick
            self._pending[1].append(stamp_ns)
            self._pending[2].append(tuple(eta))
        return events

    def tick(self, now_ns, listeners, references=True):
        """Return the commands for now_ns; ``listeners``: each robot's command subscribers."""
        out = self._tick(now_ns, listeners, references)
        if out.command is not None:
            self.sent, self.sent_ns = out.command, now_ns
        return out

    def _tick(self, now_ns, listeners, references):
        out = Output()
        if now_ns is None or not self.running or not self._heard_count:
            return out
        if not self._outage(now_ns, out) or (
                self.start_time is None and not self._started(now_ns, listeners, out)):
            return out
        if self._pending[0]:
            self._measure(out)
        if references:  # before the law: in lock-step it samples the same time
            out.reference = self._references(now_ns)
        hold = self._no_hold
        if not self.config.loop:
            end = self.start_time + self.trajectory.duration * 1e9
            hold = self._rows_where(self.stamp, end, True)
            if hold is not self._no_hold:
                self._goals(hold)
                if (self.done | self.lost).all():
                    self.state = State.FINISHED
                    out.command, out.reference = np.zeros((self.count, 3)), None
                    out.events.append(self._summary(TrackerEvent.FINISHED))
                    return out
        out.command = commands(self, now_ns, hold, out.events)
        if self._heard_count < self.count or self.outage is not self._no_hold or \
                self._done_count:
            out.command[~self.heard | self.outage | self.done] = 0.0
        return out

    def _rows_where(self, times, limit, at_or_after):
        """Return the heard robots whose times are at/after (or before) limit: _no_hold if none."""
        if self.count < VECTOR_MIN:  # plain reads: cheaper than numpy for a few robots
            rows = [h and (t >= limit) is at_or_after
                    for h, t in zip(self.heard.tolist(), times.tolist())]
            return np.array(rows) if any(rows) else self._no_hold
        rows = self.heard & ((times >= limit) if at_or_after else (times < limit))
        return rows if rows.any() else self._no_hold

    def _outage(self, now_ns, out):
        """Mark the robots without recent odometry; return False when every one is out."""
        out_now = self._rows_where(self.received, now_ns - self.config.odom_timeout * 1e9, False)
        if out_now is not self.outage and (out_now != self.outage).any():
            for i in np.flatnonzero(out_now != self.outage).tolist():
                out.events.append(Event(TrackerEvent.OUTAGE, i, self.config.odom_timeout)
                                  if out_now[i] else Event(TrackerEvent.RESUMED, i))
            self.outage = out_now
        if out_now is not self._no_hold and out_now[self.heard].all():
            self.state = State.OUTAGE
            out.command = np.zeros((self.count, 3))
            return False
        if self.state is State.OUTAGE:
            self.state = self._waiting_state()
        return True

    def _started(self, now_ns, listeners, out):
        """Wait for listeners, for lost robots and start_delay; return True once started."""
        heard = self.heard
        live = heard & ~self.outage
        ready = live & (np.broadcast_to(np.asarray(listeners), (self.count,)) > 0)
        if not ready[live].all():
            self._matched_since = self._ready_since = None
            self.state = State.WAITING_FOR_LISTENER
            out.events.append(Event(TrackerEvent.WAITING))
            return False
        if not live.all():  # robots without odometry: waited for odom_timeout, then lost
            if self._ready_since is None:
                self._ready_since = now_ns
            if (now_ns - self._ready_since) * 1e-9 < self.config.odom_timeout:
                self.state = State.WAITING_FOR_ODOMETRY
                return False
            for i in np.flatnonzero(~heard & ~self.lost).tolist():
                out.events.append(Event(TrackerEvent.LOST, i, self.config.odom_timeout))
            self.lost |= ~heard
            self._lost_count = int(self.lost.sum())
        if self._matched_since is None:
            self._matched_since = now_ns
        if (now_ns - self._matched_since) * 1e-9 < self.config.start_delay:
            self.state = State.SETTLING
            out.command = np.zeros((self.count, 3))
            return False
        self.start_time = now_ns
        self.state = State.TRACKING
        out.events.append(Event(TrackerEvent.STARTED))
        return True

    def _measure(self, out):
        """Take the error of each sample since the last tick at its stamp, into the stats."""
        (rows, stamps, etas), self._pending = self._pending, ([], [], [])
        duration = self.trajectory.duration
        if self.config.loop and duration > 0.0:
            lap = int((max(stamps) - self.start_time) * 1e-9 // duration)
            if lap > self._lap:
                out.events.append(self._summary(TrackerEvent.LAP))
                self._lap = lap
                self._restart_stats()
        if len(rows) < VECTOR_MIN:
            kept = [(i, stamp, eta, tau) for i, stamp, eta in zip(rows, stamps, etas)
                    if 0.0 <= (tau := self.trajectory_time(stamp)) <= duration + 1e-9]
            errors = [body_error(self.reference_one(i, tau)[0], eta) for i, _, eta, tau in kept]
            for (i, _, _, tau), error in zip(kept, errors):
                self.stats.add(i, error, tau)
            if kept:
                out.errors = [k[0] for k in kept], [k[1] for k in kept], errors
            return
        stamps = np.array(stamps)
        tau = self.trajectory_time(stamps)
        kept = (tau >= 0.0) & (tau <= duration + 1e-9)  # not before the start or past the end
        if not kept.any():
            return
        rows, stamps, tau = np.array(rows)[kept], stamps[kept], tau[kept]
        eta_d, _ = self.reference(tau, rows)
        errors = np.stack(body_error(eta_d.T, np.array(etas)[kept].T), axis=-1)
        self.stats.add_rows(rows, errors, tau)
        out.errors = rows.tolist(), stamps.tolist(), errors.tolist()

    def _goals(self, past):
        """Past the end: record each robot's goal error; mark it done once reached or late."""
        cfg, duration = self.config, self.trajectory.duration
        for i in np.flatnonzero(past & ~self.done).tolist():
            end, _ = self.reference_one(i, self.trajectory.duration)
            ex, ey, epsi = pose_error(end, self.eta[i].tolist())
            distance, heading = math.hypot(ex, ey), abs(epsi)
            self.goal_error[i] = distance, heading
            if distance <= cfg.goal_tolerance[0] and heading <= cfg.goal_tolerance[1]:
                self.goal[i], self.done[i] = 'reached', True
                self._done_count += 1
            elif (self.stamp.item(i) - self.start_time) * 1e-9 - duration >= cfg.goal_timeout:
                self.goal[i], self.done[i] = 'timed out', True
                self._done_count += 1

    # References -------------------------------------------------------------------------------

    def _references(self, now_ns):
        """Return every robot's reference now: pose (N, 3) and body twist J^T eta_dot (N, 3)."""
        (x, y, psi), (x_dot, y_dot, psi_dot) = self._sample(self.trajectory_time(now_ns))
        c, s = math.cos(psi), math.sin(psi)
        eta, zeta = self.shift + (x, y, psi), np.empty((self.count, 3))
        zeta[:] = body_to_world_cs(c, -s, x_dot, y_dot, psi_dot)
        return eta, zeta
