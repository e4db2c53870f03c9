"""
The realism a plant can switch on: acceleration limits and odometry that drifts from the truth.

Acceleration: a command sets a target; the applied twist moves toward it at the limits, the
linear part (u, v) at ``max_linear_accel`` along the direction of the change and r at
``max_angular_accel`` independently; a wheeled drive moves all its wheels together (so the
motion keeps its direction) at the slowest of ``max_wheel_accel`` and the two body limits.
Within a step the twist is piecewise linear in time (it bends where a ramp reaches its target),
and each linear piece is integrated as such (``integrators.ramp_increments``).

Odometry: each integration step of a moving robot draws a velocity error n ~ N(0, Q), where
Q = diag(odom_noise^2) + wheel_noise^2 W W^T (wheel slip seen through W); the odometry pose
integrates the twist plus n, the truth the twist. The pose covariance P follows the usual
first-order propagation P <- F P F^T + G Q G^T, F = d eta+ / d eta, G = dt J(psi).
"""

from mobile_robot_kinematics.integrators import ramp_increments
import numpy as np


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
        self._seed = None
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
        if config.noise_seed != self._seed:
            self._seed = config.noise_seed
            self._rng = np.random.default_rng(config.noise_seed)

    def place(self, rows, eta):
        """Put rows' odometry on the (true) pose eta, their covariance to zero: no drift yet."""
        self.eta[rows] = eta
        self.covariance[rows] = 0.0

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

    def step(self, plant, rows, h, method):
        """Integrate rows (index array) over one step of h (rows,) seconds, h = 0 holding."""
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
        noise, wheel_noise = self._draw(len(rows), moving, plant)
        truth, odom = plant.eta[rows], self.eta[rows]
        odom_start = odom.copy()
        angles, measured = plant.wheel_angles[rows], self.wheel_angles[rows]
        for (za, wa), (zb, wb), t0, t1 in zip(points, points[1:], bounds, bounds[1:]):
            length = t1 - t0
            truth += ramp_increments(method, truth[:, 2], za, zb, length)
            odom += ramp_increments(method, odom[:, 2], za + noise, zb + noise, length)
            if wa is not None:
                angles += 0.5 * (wa + wb) * length[:, None]
                measured += (0.5 * (wa + wb) + wheel_noise) * length[:, None]
        if self.noisy:
            change = odom - odom_start
            self._propagate(rows, moving, change, odom_start[:, 2] + 0.5 * change[:, 2], h)
        plant.eta[rows], self.eta[rows] = truth, odom
        z_end, w_end = points[-1]
        plant.zeta[rows] = z_end
        still = ~np.any(z_end != 0.0, axis=1)
        self.zeta[rows] = np.where(still[:, None], 0.0, z_end + noise)
        if w_end is not None:
            plant.omega[rows] = w_end
            plant.wheel_angles[rows], self.wheel_angles[rows] = angles, measured
            self.omega[rows] = np.where(still[:, None], 0.0, w_end + wheel_noise)

    def _draw(self, n, moving, plant):
        """Return the body twist error (n, 3) and the wheel speed error of one step."""
        if not self.noisy:
            return 0.0, 0.0
        wheels = plant.omega.shape[1]
        noise = self._sigma * self._rng.standard_normal((n, 3))
        wheel_noise = 0.0
        if self._wheel_sigma and wheels:
            wheel_noise = self._wheel_sigma * self._rng.standard_normal((n, wheels))
            wheel_noise = wheel_noise * moving[:, None]
            noise = noise + wheel_noise @ self.config.drive.W.T
        return noise * moving[:, None], wheel_noise

    def _propagate(self, rows, moving, change, psi_mid, h):
        """P <- F P F^T + G Q G^T for the moving rows over their step of odometry ``change``."""
        rows, h, change, psi_mid = rows[moving], h[moving], change[moving], psi_mid[moving]
        if not rows.size:
            return
        c, s = np.cos(psi_mid), np.sin(psi_mid)
        f = np.repeat(np.eye(3)[None], rows.size, axis=0)
        f[:, 0, 2], f[:, 1, 2] = -change[:, 1], change[:, 0]
        g = np.zeros((rows.size, 3, 3))
        g[:, 0, 0], g[:, 0, 1], g[:, 1, 0], g[:, 1, 1], g[:, 2, 2] = h * c, -h * s, h * s, h * c, h
        p = self.covariance[rows]
        self.covariance[rows] = (f @ p @ f.transpose(0, 2, 1)
                                 + g @ self.twist_covariance @ g.transpose(0, 2, 1))
