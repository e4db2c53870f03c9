"""
Wheel configurations: zeta = W omega, and omega = W^+ zeta (numpy only).

omega is the vector of wheel angular velocities in rad/s, positive when the wheel rolls the
robot forward. Wheel order and geometry (x forward, y left, as in the body frame):

- ``differential(R, track_width)``: [left, right] at y = +-track_width / 2.
  u = R (wl + wr) / 2, v = 0, r = R (wr - wl) / track_width. Degree of mobility 2.
- ``skid_steer(R, track_width)``: [front_left, front_right, rear_left, rear_right], each side
  turning together: the differential drive with two wheels a side. Degree of mobility 2.
- ``mecanum(R, half_length, half_width)``: [front_left, front_right, rear_left, rear_right],
  45-degree rollers in the X arrangement (seen from above, the rollers in contact with the floor
  form an X). With k = half_length + half_width:
  w_fl = (u - v - k r) / R, w_fr = (u + v + k r) / R, w_rl = (u + v - k r) / R,
  w_rr = (u - v + k r) / R. Degree of mobility 3.
- ``omni(R, base_radius, angles)``: wheel i at angle a_i (degrees, counter-clockwise from +x)
  on a circle of base_radius, rolling tangentially: w_i = (-sin a_i u + cos a_i v + L r) / R.
  Three wheels at 0, 120, 240 degrees by default; four at 0, 90, 180, 270 also work.

``to_wheels`` gives W^+ zeta; ``to_body`` gives W omega; a twist the drive cannot make (a
differential drive moving sideways) is projected onto the nearest one it can, W W^+ zeta.
"""

from dataclasses import dataclass
import math

import numpy as np

DRIVES = ('differential', 'skid_steer', 'mecanum', 'omni')
DRIVE_NAMES = ('body',) + DRIVES  # 'body': the robot is commanded by its body twist


@dataclass(frozen=True)
class WheelConfiguration:
    """A drive: its name, wheel names, W (3 x n), W^+ (n x 3) and wheel positions (n x 2)."""

    name: str
    wheel_names: tuple
    W: np.ndarray
    W_pinv: np.ndarray
    positions: np.ndarray
    wheel_radius: float

    @property
    def wheel_count(self):
        """Return the number of wheels n."""
        return len(self.wheel_names)

    @property
    def mobility(self):
        """Return the degree of mobility: the rank of W (3 holonomic, 2 differential)."""
        return int(np.linalg.matrix_rank(self.W))

    @property
    def holonomic(self):
        """Return True when every body twist can be made (degree of mobility 3)."""
        return self.mobility == 3

    def to_body(self, omega):
        """Return zeta = W omega for wheel speeds omega (n,) or (N, n)."""
        return np.asarray(omega, dtype=float) @ self.W.T

    def to_wheels(self, zeta):
        """Return omega = W^+ zeta: the wheel speeds of (the nearest feasible) zeta."""
        return np.asarray(zeta, dtype=float) @ self.W_pinv.T

    def nearest_feasible(self, zeta):
        """Return W W^+ zeta, the twist the drive makes when asked for zeta."""
        return self.to_body(self.to_wheels(zeta))

    def residual(self, zeta):
        """Return the norm of zeta - W W^+ zeta: 0 for a twist the drive can make."""
        zeta = np.asarray(zeta, dtype=float)
        return float(np.linalg.norm(zeta - self.nearest_feasible(zeta)))

    def is_feasible(self, zeta, tolerance=1e-9):
        """Return True when the drive can make zeta exactly (to ``tolerance``)."""
        return self.residual(zeta) <= tolerance * (1.0 + float(np.linalg.norm(zeta)))


def saturate_wheels(omega, max_wheel_speed):
    """Scale the whole omega so no wheel exceeds max_wheel_speed (0 = off): direction kept."""
    omega = np.asarray(omega, dtype=float)
    if max_wheel_speed <= 0.0:
        return omega
    peak = float(np.max(np.abs(omega))) if omega.size else 0.0
    return omega * (max_wheel_speed / peak) if peak > max_wheel_speed else omega


def _positive(**values):
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'{name} must be a finite number > 0 (got {value})')


def differential(wheel_radius, track_width):
    """Return the two-wheel differential drive (left, right)."""
    _positive(wheel_radius=wheel_radius, track_width=track_width)
    R, half = float(wheel_radius), 0.5 * float(track_width)
    W = np.array([[R / 2, R / 2], [0.0, 0.0], [-R / (2 * half), R / (2 * half)]])
    W_pinv = np.array([[1 / R, 0.0, -half / R], [1 / R, 0.0, half / R]])
    return WheelConfiguration('differential', ('left_wheel_joint', 'right_wheel_joint'), W,
                              W_pinv, np.array([[0.0, half], [0.0, -half]]), R)


def skid_steer(wheel_radius, track_width, half_length=0.0):
    """Return the four-wheel skid steer (front_left, front_right, rear_left, rear_right)."""
    _positive(wheel_radius=wheel_radius, track_width=track_width)
    R, half = float(wheel_radius), 0.5 * float(track_width)
    W = np.array([[R / 4] * 4, [0.0] * 4, [-R / (4 * half), R / (4 * half)] * 2])
    W_pinv = np.array([[1 / R, 0.0, -half / R], [1 / R, 0.0, half / R]] * 2)
    positions = np.array([[half_length, half], [half_length, -half],
                          [-half_length, half], [-half_length, -half]])
    names = tuple(f'{w}_wheel_joint' for w in ('front_left', 'front_right', 'rear_left',
                                               'rear_right'))
    return WheelConfiguration('skid_steer', names, W, W_pinv, positions, R)


def mecanum(wheel_radius, half_length, half_width):
    """Return the mecanum drive, X arrangement (front_left, front_right, rear_left, rear_right)."""
    _positive(wheel_radius=wheel_radius, half_length=half_length, half_width=half_width)
    R, k = float(wheel_radius), float(half_length) + float(half_width)
    W_pinv = np.array([[1, -1, -k], [1, 1, k], [1, 1, -k], [1, -1, k]]) / R
    W = (R / 4) * np.array([[1, 1, 1, 1], [-1, 1, 1, -1], [-1 / k, 1 / k, -1 / k, 1 / k]])
    positions = np.array([[half_length, half_width], [half_length, -half_width],
                          [-half_length, half_width], [-half_length, -half_width]])
    names = tuple(f'{w}_wheel_joint' for w in ('front_left', 'front_right', 'rear_left',
                                               'rear_right'))
    return WheelConfiguration('mecanum', names, W, W_pinv, positions, R)


def omni(wheel_radius, base_radius, angles=(0.0, 120.0, 240.0)):
    """Return an omni-wheel base: wheels at ``angles`` (degrees) on a circle of base_radius."""
    _positive(wheel_radius=wheel_radius, base_radius=base_radius)
    angles = np.radians(np.asarray(angles, dtype=float))
    if angles.size < 3 or not np.all(np.isfinite(angles)):
        raise ValueError(f'omni needs at least 3 finite wheel angles (got {angles.size})')
    R, L = float(wheel_radius), float(base_radius)
    W_pinv = np.column_stack([-np.sin(angles), np.cos(angles), np.full(angles.size, L)]) / R
    if np.linalg.matrix_rank(W_pinv) < 3:
        raise ValueError('omni wheels at these angles cannot make every twist (rank < 3)')
    W = np.linalg.pinv(W_pinv)
    names = tuple(f'wheel_{i}_joint' for i in range(angles.size))
    positions = L * np.column_stack([np.cos(angles), np.sin(angles)])
    return WheelConfiguration('omni', names, W, W_pinv, positions, R)


def make_drive(name, wheel_radius, track_width, half_length, half_width, base_radius,
               omni_angles=(0.0, 120.0, 240.0)):
    """Return the configuration named ``name`` from the geometry parameters."""
    if name == 'differential':
        return differential(wheel_radius, track_width)
    if name == 'skid_steer':
        return skid_steer(wheel_radius, track_width, half_length)
    if name == 'mecanum':
        return mecanum(wheel_radius, half_length, half_width)
    if name == 'omni':
        return omni(wheel_radius, base_radius, omni_angles)
    raise ValueError(f"unknown drive {name!r} (choose from {', '.join(DRIVES)})")
