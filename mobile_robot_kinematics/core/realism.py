"""
The realism a plant can switch on: acceleration limits and odometry that drifts from the truth.

Acceleration: a command sets a target; the applied twist moves toward it at the limits, the
linear part (u, v) at ``max_linear_accel`` along the direction of the change and r at
``max_angular_accel`` independently; a wheeled drive moves all its wheels together (so the
motion keeps its direction) at the slowest of ``max_wheel_accel`` and the two body limits.
Within a step the twist is piecewise linear in time (it bends where a ramp reaches its target),
and each linear piece is integrated as such (``integrators.ramp_increments``).

Odometry: time is cut into cells of dt on a fixed grid (cell k is [k dt, (k + 1) dt) of the
plant's clock); in each cell every robot has one velocity error n ~ N(0, Q), Q = diag(odom_noise^2)
+ wheel_noise^2 W W^T (wheel slip seen through W), held over the whole cell, and a function of
(noise_seed, k, robot) only. The odometry pose integrates the twist plus n while the robot moves,
the truth the twist. However command arrivals, catch-up or timer jitter cut time into pieces, the
drift over T seconds of motion has variance sigma^2 dt T. The pose covariance P follows the
first-order propagation of that model: P <- F P F^T + F C G^T + G C^T F^T + G Q G^T and
C <- F C + G Q per piece, with C = Cov(error, n) of the current cell (0 when a new cell begins),
F = d eta+ / d eta and G = d eta+ / d zeta of the piece (``integrators.twist_jacobian``), so
that with the exact integrator P too is the same however time is cut.
"""

from mobile_robot_kinematics.core.events import Event, PlantEvent
from mobile_robot_kinematics.core.integrators import increments, ramp_increments, twist_jacobian
from mobile_robot_kinematics.core.stepping import pieces, wrap_rows
import numpy as np


def with_zero_row(rows):
    """Return the array ``rows`` with one more row of zeros (a robot added)."""
    return np.concatenate((rows, np.zeros((1,) + rows.shape[1:], rows.dtype)))


class Realism:
    """Targets, odometry and its covariance for the N robots of a plant."""

    def __init__(self, plant):
        """Start with targets at the applied twists and odometry equal to the truth."""
        self.target_zeta = plant.zeta.copy()
        self.target_omega = plant.omega.copy()
        self.eta = plant.eta.copy()
        self.zeta = plant.zeta.copy()
        self.omega = plant.omega.copy()
        self.wheel_angles = plant.wheel_angles.copy()
        self.covariance = np.zeros((plant.count, 3, 3))
        self._cross = np.zeros((plant.count, 3, 3))  # C: Cov(pose error, the cell's n)
        self._cross_cell = np.full(plant.count, -1, dtype=np.int64)
        self._cells = {}
        self.configure(plant.config)

    def configure(self, config):
        """Take the limits and noise of a PlantConfig; a new seed restarts the random stream."""
        self.config = config
        self.ramps = bool(config.max_linear_accel or config.max_angular_accel
                          or (config.drive is not None and config.max_wheel_accel))
        sigma = np.asarray(config.odom_noise, dtype=float)
        self._sigma = sigma
        self._wheel_sigma = config.wheel_noise if config.drive is not None else 0.0
        self.noisy = bool(sigma.any() or self._wheel_sigma)
        q = np.diag(sigma ** 2)
        if self._wheel_sigma:
            w = config.drive.W
            q = q + self._wheel_sigma ** 2 * (w @ w.T)
        self.twist_covariance = q
        self._cells = {}
        self._cross_cell[:] = -1  # a new dt is a new grid

    def cell_noise(self, cell, count, wheels):
        """
        Return the twist error (count, 3) and wheel speed error (count, wheels) of one cell.

        Counter-based (Philox keyed by the seed, the cell in the counter): a cell's draws do
        not depend on which cells were drawn before, nor row i's on the number of rows.
        """
        found = self._cells.get(cell)
        if found is not None and found[0].shape[0] == count:
            return found
        key = self.config.noise_seed

        def normal(stream, shape):
            bits = np.random.Philox(key=key, counter=[0, cell, stream, 0])
            return np.random.Generator(bits).standard_normal(shape)

        wheel_noise = 0.0
        noise = self._sigma * normal(0, (count, 3))
        if self._wheel_sigma and wheels:
            wheel_noise = self._wheel_sigma * normal(1, (count, wheels))
            noise = noise + wheel_noise @ self.config.drive.W.T
        if len(self._cells) >= 4:
            self._cells.pop(min(self._cells))
        self._cells[cell] = noise, wheel_noise
        return noise, wheel_noise

    ROWS = ('target_zeta', 'target_omega', 'eta', 'zeta', 'omega', 'wheel_angles',
            'covariance', '_cross', '_cross_cell')

    def add_row(self, eta):
        """Add a robot's row at the true pose eta, stopped, without drift."""
        for name in self.ROWS:
            setattr(self, name, with_zero_row(getattr(self, name)))
        self.eta[-1], self._cross_cell[-1] = eta, -1

    def remove_row(self, i):
        """Remove robot i's row."""
        for name in self.ROWS:
            setattr(self, name, np.delete(getattr(self, name), i, axis=0))

    def place(self, rows, eta):
        """Put rows' odometry on the (true) pose eta, their covariance to zero: no drift yet."""
        self.eta[rows] = eta
        self.covariance[rows] = 0.0
        self._cross[rows] = 0.0

    def reset(self, eta):
        """Every robot on eta (N, 3) without drift, stopped, wheel angles at zero."""
        self.place(slice(None), eta)
        self.target_zeta[:] = self.zeta[:] = 0.0
        self.target_omega[:] = self.omega[:] = self.wheel_angles[:] = 0.0

    def _reach_times(self, zeta, omega, rows):
        """Return the times (rows,) at which the linear and the angular ramps reach targets."""
        cfg = self.config
        change = self.target_zeta[rows] - zeta
        linear, angular = np.hypot(change[:, 0], change[:, 1]), np.abs(change[:, 2])
        t_linear = linear / cfg.max_linear_accel if cfg.max_linear_accel else 0.0 * linear
        t_angular = angular / cfg.max_angular_accel if cfg.max_angular_accel else 0.0 * angular
        if cfg.drive is None:
            return change, None, t_linear, t_angular
        wheels = self.target_omega[rows] - omega
        both = np.maximum(t_linear, t_angular)
        if cfg.max_wheel_accel and wheels.shape[1]:
            both = np.maximum(both, np.abs(wheels).max(axis=1) / cfg.max_wheel_accel)
        return change, wheels, both, both

    def integrate(self, plant, rows, t_ns, events):
        """Integrate ``plant``'s rows (index array) to t_ns with ramps and noise (any count)."""
        elapsed = t_ns - plant.t_robot[rows]
        rows, elapsed = rows[elapsed > 0], elapsed[elapsed > 0]
        if not rows.size:
            return
        plant.t_robot[rows] = t_ns
        if not (plant.zeta[rows].any() or self.target_zeta[rows].any()):
            return
        before = plant.eta[rows], self.eta[rows]
        method = plant.config.integration_method
        with np.errstate(over='ignore', invalid='ignore'):
            for h, cell in pieces(t_ns - elapsed, t_ns, plant.config.dt, self.noisy):
                self.step(plant, rows, h, method, cell)
        bad = ~(np.all(np.isfinite(plant.eta[rows]), axis=1)
                & np.all(np.isfinite(self.eta[rows]), axis=1))
        for k in np.flatnonzero(bad).tolist():
            i = int(rows[k])
            target = tuple(self.target_zeta[i].tolist())
            events.append(Event(PlantEvent.REFUSED_OVERFLOW, i, target))
            plant.eta[i], self.eta[i] = before[0][k], before[1][k]
            plant.stop(i)
        wrap_rows(plant.eta, rows)
        wrap_rows(self.eta, rows)

    def step(self, plant, rows, h, method, cell=None):
        """Integrate rows (index array) over one step of h (rows,) seconds within noise cell."""
        zeta, omega = plant.zeta[rows], plant.omega[rows]
        change, wheels, t_lin, t_ang = self._reach_times(zeta, omega, rows)

        def at(t):
            f_lin = np.where(t_lin > 0.0, np.clip(t / np.where(t_lin > 0, t_lin, 1.0), 0, 1), 1)
            f_ang = np.where(t_ang > 0.0, np.clip(t / np.where(t_ang > 0, t_ang, 1.0), 0, 1), 1)
            z = zeta + change * np.stack((f_lin, f_lin, f_ang), axis=-1)
            return z, (None if wheels is None else omega + wheels * f_lin[:, None])

        bounds = (0.0 * h, np.minimum(np.minimum(t_lin, t_ang), h),
                  np.minimum(np.maximum(t_lin, t_ang), h), h)
        points = [at(t) for t in bounds]
        moving = (h > 0.0) & np.any([np.any(z != 0.0, axis=1) for z, _ in points], axis=0)
        noise, wheel_noise = self._draw(rows, moving, plant, cell)
        truth, odom = plant.eta[rows], self.eta[rows]
        odom_start = odom.copy()
        angles, measured = plant.wheel_angles[rows], self.wheel_angles[rows]
        for (za, wa), (zb, wb), t0, t1 in zip(points, points[1:], bounds, bounds[1:]):
            length = t1 - t0
            if not length.any():
                continue
            if np.array_equal(za, zb):  # a held twist: the plain step
                truth += increments(method, truth[:, 2], za, length)
                odom += increments(method, odom[:, 2], za + noise, length)
            else:
                truth += ramp_increments(method, truth[:, 2], za, zb, length)
                odom += ramp_increments(method, odom[:, 2], za + noise, zb + noise, length)
            if wa is not None:
                angles += 0.5 * (wa + wb) * length[:, None]
                measured += (0.5 * (wa + wb) + wheel_noise) * length[:, None]
        if self.noisy:
            mean = 0.5 * (points[0][0] + points[-1][0]) + noise  # the held twist, without ramps
            g = twist_jacobian(method, odom_start[:, 2], mean, h)
            self._propagate(rows, moving, odom - odom_start, g, cell)
        plant.eta[rows], self.eta[rows] = truth, odom
        z_end, w_end = points[-1]
        plant.zeta[rows] = z_end
        still = ~np.any(z_end != 0.0, axis=1)
        self.zeta[rows] = np.where(still[:, None], 0.0, z_end + noise)
        if w_end is not None:
            plant.omega[rows] = w_end
            plant.wheel_angles[rows], self.wheel_angles[rows] = angles, measured
            self.omega[rows] = np.where(still[:, None], 0.0, w_end + wheel_noise)

    def _draw(self, rows, moving, plant, cell):
        """Return the body twist error (rows, 3) and wheel speed error of cell, where moving."""
        if not self.noisy:
            return 0.0, 0.0
        noise, wheel_noise = self.cell_noise(cell, plant.count, plant.omega.shape[1])
        if np.ndim(wheel_noise):
            wheel_noise = wheel_noise[rows] * moving[:, None]
        return noise[rows] * moving[:, None], wheel_noise

    def _propagate(self, rows, moving, change, g, cell):
        """Propagate P and C of the moving rows over their piece: odometry ``change``, G ``g``."""
        rows, change, g = rows[moving], change[moving], g[moving]
        if not rows.size:
            return
        f = np.repeat(np.eye(3)[None], rows.size, axis=0)
        f[:, 0, 2], f[:, 1, 2] = -change[:, 1], change[:, 0]
        cross = self._cross[rows]
        cross[self._cross_cell[rows] != cell] = 0.0  # a new cell: a new, independent n
        p, q = self.covariance[rows], self.twist_covariance
        fc_gt = f @ cross @ g.transpose(0, 2, 1)
        self.covariance[rows] = (f @ p @ f.transpose(0, 2, 1) + fc_gt + fc_gt.transpose(0, 2, 1)
                                 + g @ q @ g.transpose(0, 2, 1))
        self._cross[rows] = f @ cross + g @ q
        self._cross_cell[rows] = cell
