"""
The simulated robots: N kinematic robots driven by explicit integer-nanosecond times.

A ``Plant`` holds, one row per robot, the pose eta, the applied body velocity zeta and, for a
wheeled drive, the wheel speeds omega and wheel angles. It owns the simulator's time rules, so a
node (or a test) only feeds it commands and times:

- a command applies from when it arrives: ``command(i, zeta, t)`` first brings robot i up to t
  with its old command; a stamped command applies from its stamp when that lies between the
  robot's last update and t;
- ``advance(t)`` brings every robot up to t in equal steps of at most dt;
- ``cmd_timeout``: a robot that got no command for that long stops, exactly at the deadline;
- a backwards clock jump resets the time base without moving any robot;
- a forward gap longer than ``max_catchup`` is skipped without moving;
- a step that would leave the floating-point range is refused: that robot stops, pose kept;
- the speed limits, the lateral velocity dropped for a non-holonomic body, an infeasible twist
  projected onto W W^+ zeta and the wheel-speed limit of a wheeled drive;
- switched on, the realism of ``realism``: acceleration limits (a command is a target the
  twist ramps to; a timeout or a refused command decelerates) and odometry noise (``odom_eta``
  drifts from the true ``eta``). Off, the plant is the lecture's model exactly.

Times are integers in nanoseconds; ``None`` means "no clock yet" (such a command applies at
once and its timeout counts from the first time given). Nothing here logs or reads a clock:
every call returns the ``Event`` list of what happened.
"""

import math

from mobile_robot_kinematics.core.control import saturate
from mobile_robot_kinematics.core.events import Event, PlantEvent
from mobile_robot_kinematics.core.integrators import step_function
from mobile_robot_kinematics.core.kinematics import wrap_angle_scalar, ZETA_ZERO
from mobile_robot_kinematics.core.plant_config import PlantConfig
from mobile_robot_kinematics.core.realism import Realism, with_zero_row
from mobile_robot_kinematics.core.stepping import step_row, step_rows
from mobile_robot_kinematics.core.wheels import saturate_wheels
import numpy as np

NO_COMMAND = -1
PENDING = -2  # commanded before the clock started: the timeout counts from the first time
FOREVER = np.iinfo(np.int64).max
VECTOR_MIN = 16  # robots from which one numpy update per step beats plain math per robot

__all__ = ['Plant', 'PlantConfig']  # the rules live in core.plant_config, the steps in stepping


def _finite(values):
    return all(map(math.isfinite, values))


class Plant:
    """N robots integrating eta_dot = J(psi) zeta under the rules in the module docstring."""

    def __init__(self, config=PlantConfig(), eta0=(0.0, 0.0, 0.0)):
        """Start every robot at its row of ``eta0`` ((3,) for one robot, (N, 3) for N)."""
        eta0 = np.array(eta0, dtype=float).reshape(-1, 3)
        if eta0.shape[0] < 1 or not np.all(np.isfinite(eta0)):
            raise ValueError(f'eta0 must be rows of 3 finite numbers (got {eta0.tolist()})')
        self.count = eta0.shape[0]
        self._eta0 = eta0
        self.eta = eta0.copy()
        self._eta_flat = self.eta.reshape(-1)  # a view: one float written at a time, per tick
        self.zeta = np.zeros((self.count, 3))
        self.placed = np.ones(self.count, bool)  # put somewhere, not moved there: the World's
        self._t = None
        self.t_robot = np.zeros(self.count, dtype=np.int64)
        self._cmd_time = np.full(self.count, NO_COMMAND, dtype=np.int64)
        self._deadline_bound = FOREVER
        self.omega = self.wheel_angles = None
        self._real = None
        self.configure(config)

    # Configuration ----------------------------------------------------------------------------

    def configure(self, config):
        """Apply new rules from now on; the state is kept (wheel arrays if the count is)."""
        self.config = config
        self.drive = config.drive
        self._step = step_function(config.integration_method)
        self._timeout_ns = int(round(config.cmd_timeout * 1e9))
        self._dt_ns = int(round(config.dt * 1e9))
        self._max_gap_ns = int(round(config.max_catchup * 1e9))
        wheels = self._wheels = self.drive.wheel_count if self.drive is not None else 0
        if self.omega is None or self.omega.shape[1] != wheels:
            self.omega = np.zeros((self.count, wheels))
            self.wheel_angles = np.zeros((self.count, wheels))
            self._real = None
        if self._real is not None:
            self._real.configure(config)
        elif config.realistic:  # once on, kept: odometry that drifted stays where it is
            self._real = Realism(self)
        self._deadline_bound = min(self._deadline_bound, self._earliest_deadline())

    ROWS = ('eta', 'zeta', 't_robot', '_cmd_time', 'omega', 'wheel_angles', '_eta0', 'placed')

    def add(self, eta0):
        """Add a robot at eta0 (also its reset pose), stopped, at the plant's time; its row."""
        eta0 = tuple(float(c) for c in eta0)
        if len(eta0) != 3 or not _finite(eta0):
            raise ValueError(f'eta0 must be 3 finite numbers (got {list(eta0)})')
        i = self.count
        self._resize(with_zero_row)
        self.eta[i] = self._eta0[i] = (eta0[0], eta0[1], wrap_angle_scalar(eta0[2]))
        self.placed[i] = True
        self.t_robot[i] = self._t or 0
        self._cmd_time[i] = NO_COMMAND
        if self._real is not None:
            self._real.add_row(self.eta[i])
        return i

    def remove(self, i):
        """Remove robot i: the rows after it move up by one."""
        self._resize(lambda a: np.delete(a, i, axis=0))
        if self._real is not None:
            self._real.remove_row(i)
        self._deadline_bound = self._earliest_deadline()

    def _resize(self, change):
        for name in self.ROWS:
            setattr(self, name, change(getattr(self, name)))
        self.count = self.eta.shape[0]
        self._eta_flat = self.eta.reshape(-1)

    def set_initial_poses(self, eta0):
        """Replace the poses that ``reset`` returns to (same shape as the constructor's)."""
        eta0 = np.array(eta0, dtype=float).reshape(self.count, 3)
        self._eta0 = eta0

    # Reading ----------------------------------------------------------------------------------

    @property
    def time_ns(self):
        """Return the plant's time (the latest time given), or None before the first."""
        return self._t

    def pose(self, i=0):
        """Return robot i's eta as a tuple (x, y, psi)."""
        return tuple(self.eta[i].tolist())

    def twist(self, i=0):
        """Return robot i's applied zeta as a tuple (u, v, r)."""
        return tuple(self.zeta[i].tolist())

    @property
    def noisy(self):
        """Return True when the odometry differs from the truth (noise is on)."""
        return self._real is not None and self._real.noisy

    # What the robots' odometry says: the truth unless realism is on.
    odom_eta = property(lambda self: self.eta if self._real is None else self._real.eta)
    odom_zeta = property(lambda self: self.zeta if self._real is None else self._real.zeta)
    odom_omega = property(lambda self: self.omega if self._real is None else self._real.omega)
    odom_wheel_angles = property(
        lambda self: self.wheel_angles if self._real is None else self._real.wheel_angles)

    def odom_covariance(self, i=0):
        """Return robot i's odometry pose covariance (x, y, psi) and twist covariance (u, v, r)."""
        if self._real is None:
            return np.zeros((3, 3)), np.zeros((3, 3))
        return self._real.covariance[i], self._real.twist_covariance

    # Time -------------------------------------------------------------------------------------

    def advance(self, t_ns):
        """Bring every robot up to time t_ns; return the events."""
        events = []
        t = self._t
        if t is not None and t <= t_ns <= t + self._max_gap_ns:  # the usual tick
            self._t = t_ns
        elif not self._sync(t_ns, events):
            return events
        if t_ns >= self._deadline_bound:
            self._time_out(t_ns, events)
        if self._real is not None:
            self._real.integrate(self, np.arange(self.count), t_ns, events)
        elif self.count == 1:
            self._integrate_one(0, t_ns, events)
        elif self.count < VECTOR_MIN:
            for i in range(self.count):
                self._integrate_one(i, t_ns, events)
        else:
            self._integrate_all(t_ns, events)
        return events

    def _sync(self, t_ns, events):
        """Follow the clock to t_ns; return False when the robots are not to be integrated."""
        if self._t is None:
            self._start(t_ns)
            return False
        if t_ns < self._t:
            events.append(Event(PlantEvent.CLOCK_BACK, value=(self._t - t_ns) * 1e-9))
            self.rebase(t_ns)
            return False
        if t_ns - self._t > self._max_gap_ns:
            events.append(Event(PlantEvent.GAP_SKIPPED, value=(t_ns - self._t) * 1e-9))
            self._t = t_ns
            self.t_robot[:] = t_ns
            return False
        self._t = t_ns
        return True

    def rebase(self, t_ns):
        """Make t_ns the time base without moving any robot (the clock went back to it)."""
        self._t = self.t_robot[:] = t_ns
        later = self._cmd_time > t_ns
        self._cmd_time[later] = t_ns
        self._deadline_bound = self._earliest_deadline()

    def _start(self, t_ns):
        self._t = self.t_robot[:] = t_ns
        self._cmd_time[self._cmd_time == PENDING] = t_ns
        self._deadline_bound = self._earliest_deadline()

    def _earliest_deadline(self):
        if self._timeout_ns <= 0:
            return FOREVER
        commanded = self._cmd_time[self._cmd_time >= 0]
        return int(commanded.min()) + self._timeout_ns if commanded.size else FOREVER

    def _time_out(self, t_ns, events, robots=None):
        """Stop the robots (all, or those given) whose command is older than cmd_timeout."""
        if self._timeout_ns <= 0:
            self._deadline_bound = FOREVER
            return
        if self.count == 1 and robots is None:  # one robot: its deadline, without arrays
            commanded = self._cmd_time.item(0)
            if commanded < 0 or commanded + self._timeout_ns > t_ns:
                self._deadline_bound = FOREVER if commanded < 0 else commanded + self._timeout_ns
                return
        cmd_time = self._cmd_time if robots is None else self._cmd_time[robots]
        due = (cmd_time >= 0) & (cmd_time + self._timeout_ns <= t_ns)
        for k in np.flatnonzero(due).tolist():
            i = k if robots is None else robots[k]
            deadline = int(self._cmd_time[i]) + self._timeout_ns
            self._integrate_one(i, max(deadline, int(self.t_robot[i])), events)
            if self.zeta[i].any() or (self._real is not None
                                      and self._real.target_zeta[i].any()):
                events.append(Event(PlantEvent.TIMEOUT, i, self.config.cmd_timeout))
            self._apply(i, ZETA_ZERO, 0.0 if self._wheels else None)
            self._cmd_time[i] = NO_COMMAND
        if robots is None:
            self._deadline_bound = self._earliest_deadline()

    def _integrate_one(self, i, t_ns, events):
        """Integrate robot i from its own time to t_ns with the plain-math step (per tick)."""
        if self._real is not None:
            return self._real.integrate(self, np.array([i]), t_ns, events)
        t_robot = self.t_robot
        elapsed = t_ns - t_robot.item(i)
        if elapsed <= 0:
            return
        t_robot[i] = t_ns
        zeta = self.zeta.tolist()[i]
        if not (zeta[0] or zeta[1] or zeta[2]):
            return
        duration = elapsed * 1e-9
        eta = step_row(self._step, self.eta.tolist()[i], zeta, duration, self.config.dt)
        if eta is None:
            events.append(Event(PlantEvent.REFUSED_OVERFLOW, i, tuple(zeta)))
            self.stop(i)
            return
        flat, k = self._eta_flat, 3 * i
        flat[k], flat[k + 1], flat[k + 2] = eta
        if self._wheels:
            self.wheel_angles[i] += self.omega[i] * duration

    def _integrate_all(self, t_ns, events):
        """Integrate every robot to t_ns with one numpy update per step."""
        duration = (t_ns - self.t_robot) * 1e-9
        self.t_robot[:] = t_ns
        if not self.zeta.any():
            return
        eta, bad = step_rows(self.config.integration_method, self.eta, self.zeta, duration,
                             self.config.dt)
        for i in np.flatnonzero(bad).tolist():
            events.append(Event(PlantEvent.REFUSED_OVERFLOW, i, self.twist(i)))
            self.stop(i)
        self.eta[:] = eta
        if self._wheels:
            self.wheel_angles += self.omega * duration[:, None]

    def _arrive(self, i, t_ns, stamp_ns, events):
        """Bring robot i to the time its command applies from; return that time (or None)."""
        if t_ns is None:
            return None
        if self._t is None:
            self._start(t_ns)
        else:
            self._sync(t_ns, events)
        t_cmd = t_ns
        if stamp_ns is not None:
            t_cmd = min(max(stamp_ns, int(self.t_robot[i])), t_ns)
        if t_cmd >= self._deadline_bound:
            self._time_out(t_cmd, events, robots=[i])
        self._integrate_one(i, t_cmd, events)
        return t_cmd

    def _commanded(self, i, t_cmd):
        if t_cmd is None:
            t_cmd = PENDING if self._t is None else self._t
        self._cmd_time[i] = t_cmd
        if self._timeout_ns > 0 and t_cmd >= 0:
            self._deadline_bound = min(self._deadline_bound, int(t_cmd) + self._timeout_ns)

    # Commands ---------------------------------------------------------------------------------

    def command(self, i, zeta, t_ns=None, stamp_ns=None):
        """Apply the body velocity zeta to robot i from t_ns (or its stamp); return events."""
        events = []
        t_cmd = self._arrive(i, t_ns, stamp_ns, events)
        zeta = tuple(map(float, zeta))
        cfg = self.config
        if not _finite(zeta):
            events.append(Event(PlantEvent.REFUSED_COMMAND, i, zeta))
            zeta = ZETA_ZERO
        if self.drive is None and not cfg.holonomic and zeta[1] != 0.0:
            events.append(Event(PlantEvent.LATERAL_DROPPED, i, zeta[1]))
            zeta = (zeta[0], 0.0, zeta[2])
        zeta = saturate(zeta, cfg.max_linear_speed, cfg.max_angular_speed)
        if self.drive is None:
            self._apply(i, zeta)
        else:
            if zeta != ZETA_ZERO and not self.drive.is_feasible(zeta):
                events.append(Event(PlantEvent.PROJECTED, i, (zeta, tuple(
                    self.drive.nearest_feasible(zeta).tolist()))))
            self._set_wheels(i, self.drive.to_wheels(zeta))
        self._commanded(i, t_cmd)
        return events

    def command_wheels(self, i, omega, t_ns=None):
        """Apply wheel speeds omega (rad/s) to robot i from t_ns; return events."""
        events = []
        t_cmd = self._arrive(i, t_ns, None, events)
        omega = tuple(float(w) for w in omega)
        if len(omega) != self.omega.shape[1] or not omega or not _finite(omega):
            events.append(Event(PlantEvent.REFUSED_WHEELS, i, omega))
            self._apply(i, ZETA_ZERO, 0.0)
            self._cmd_time[i] = NO_COMMAND
            return events
        self._set_wheels(i, omega)
        self._commanded(i, t_cmd)
        return events

    def _set_wheels(self, i, omega):
        omega = saturate_wheels(omega, self.config.max_wheel_speed)
        self._apply(i, self.drive.to_body(omega), omega)

    def _apply(self, i, zeta, omega=None):
        """Make zeta (and the wheel speeds omega) robot i's twist: at once, or its target."""
        real = self._real
        if real is not None:
            real.target_zeta[i] = zeta
            if omega is not None:
                real.target_omega[i] = omega
            if real.ramps:
                return
        self.zeta[i] = zeta
        if omega is not None:
            self.omega[i] = omega

    def stop(self, i):
        """Stop robot i at once: zeta = 0 and every wheel still (no ramp)."""
        self.zeta[i] = self.omega[i] = 0.0
        if self._real is not None:
            self._real.target_zeta[i] = self._real.target_omega[i] = 0.0

    def hold(self, rows, eta):
        """Put robots ``rows`` back on eta (a contact), stopped until their next command."""
        eta = np.asarray(eta, float)
        if self._real is not None:  # the odometry is cut by what the truth is cut by
            self._real.eta[rows] += eta - self.eta[rows]
        self.eta[rows] = eta
        for i in np.atleast_1d(rows).tolist():
            self.stop(i)

    def set_pose(self, i, eta, t_ns=None):
        """Move robot i to eta at t_ns (after integrating it up to then); return events."""
        events = []
        eta = tuple(float(c) for c in eta)
        if not _finite(eta):
            events.append(Event(PlantEvent.REFUSED_POSE, i, eta))
            return events
        self._arrive(i, t_ns, None, events)
        self.eta[i] = (eta[0], eta[1], wrap_angle_scalar(eta[2]))
        self.placed[i] = True
        if self._real is not None:
            self._real.place(i, self.eta[i])
        return events

    def reset(self, t_ns=None):
        """Put every robot back on its initial pose, stopped, wheels at 0, commands cleared."""
        self.eta[:] = self._eta0
        self.placed[:] = True
        self.zeta[:] = self.omega[:] = self.wheel_angles[:] = 0.0
        if self._real is not None:
            self._real.reset(self._eta0)
        self._cmd_time[:] = NO_COMMAND
        self._deadline_bound = FOREVER
        self._t = t_ns
        self.t_robot[:] = 0 if t_ns is None else t_ns
