"""
Time-parameterised desired trajectories eta_d(t) with their rates eta_dot_d(t) (numpy only).

Built-in shapes, started at t = 0 and one lap long (``duration`` = ``period``):

- ``line``: ``size`` metres along +x from ``center`` at constant speed;
- ``circle``: radius ``size`` about ``center``, counter-clockwise, starting below the centre
  heading +x;
- ``figure8``: the lemniscate of Gerono x = size sin(w t), y = (size / 2) sin(2 w t) about
  ``center``, w = 2 pi / period;
- ``square``: side ``size`` centred on ``center``, counter-clockwise from the lower-left corner,
  stop-and-turn: each side is driven with a smooth (cycloidal) speed profile that is zero at the
  corners, and with ``heading='tangent'`` the robot turns 90 degrees in place at each corner.

Heading modes: ``tangent`` (face along the path), ``fixed`` (hold ``heading_angle``; only a
holonomic robot can while moving sideways), ``spin`` (``heading_angle + spin_rate t``).
``SampledTrajectory`` interpolates samples (a CSV file, a nav_msgs/Path) linearly.
"""

import bisect
import csv
import io
import math

from mobile_robot_kinematics.core.specs import shown
import numpy as np

SHAPES = ('line', 'circle', 'figure8', 'square')
HEADINGS = ('tangent', 'fixed', 'spin')

_MOVE_FRACTION = 0.75  # of each square side's time; the rest turns in place


def _cycloid(tau):
    """Return s, ds/dtau, d2s/dtau2 of s = tau - sin(2 pi tau) / (2 pi): 0 -> 1, still at ends."""
    w = 2.0 * math.pi
    return tau - np.sin(w * tau) / w, 1.0 - np.cos(w * tau), w * np.sin(w * tau)


class Trajectory:
    """A desired trajectory: ``sample(t)`` gives eta_d and eta_dot_d for a time or an array."""

    duration = 0.0

    def sample(self, t):
        """Return (eta_d, eta_dot_d), each (3,) for a scalar t or (N, 3) for t of shape (N,)."""
        if isinstance(t, (float, int)):  # one time, as a controller asks each tick: plain math
            eta, eta_dot = self.sample_one(float(t))
            return np.array(eta), np.array(eta_dot)
        t = np.asarray(t, dtype=float)
        eta, eta_dot = self._sample(np.atleast_1d(t))
        if t.ndim == 0:
            return eta[0], eta_dot[0]
        return eta, eta_dot

    def _sample(self, t):
        raise NotImplementedError

    def sample_one(self, t):
        """Return (eta_d, eta_dot_d) as 3-tuples of floats for one time t (plain math)."""
        eta, eta_dot = self._sample(np.array([t]))
        return tuple(eta[0].tolist()), tuple(eta_dot[0].tolist())


class AnalyticTrajectory(Trajectory):
    """One of the built-in shapes with a heading mode; see the module docstring."""

    def __init__(self, shape='figure8', size=1.0, period=20.0, center=(0.0, 0.0),
                 heading='tangent', heading_angle=0.0, spin_rate=0.0):
        """Check and keep the shape parameters; ValueError names the bad one."""
        if shape not in SHAPES:
            raise ValueError(f"unknown trajectory {shape!r} (choose from {', '.join(SHAPES)})")
        if heading not in HEADINGS:
            raise ValueError(f"unknown heading {heading!r} (choose from {', '.join(HEADINGS)})")
        for name, value in (('size', size), ('period', period)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a finite number > 0 (got {value})')
        center = tuple(float(c) for c in center)
        if len(center) != 2 or not all(math.isfinite(c) for c in center):
            raise ValueError(f'center must be 2 finite numbers (got {list(center)})')
        self.shape, self.size, self.period = shape, float(size), float(period)
        self.center, self.heading = center, heading
        self.heading_angle, self.spin_rate = float(heading_angle), float(spin_rate)
        self.duration = self.period

    def _position(self, t):
        """Return p, dp/dt, d2p/dt2 (each (N, 2)) and, for the square, its own tangent heading."""
        a, period = self.size, self.period
        zero = np.zeros_like(t)
        if self.shape == 'line':
            speed = a / period
            p = np.stack([speed * t, zero], axis=-1)
            dp = np.stack([speed + zero, zero], axis=-1)
            return p, dp, np.zeros_like(p), None
        w = 2.0 * math.pi / period
        if self.shape == 'circle':
            s, c = np.sin(w * t), np.cos(w * t)
            p = np.stack([a * s, -a * c], axis=-1)
            dp = np.stack([a * w * c, a * w * s], axis=-1)
            return p, dp, -w * w * p, None
        if self.shape == 'figure8':
            p = np.stack([a * np.sin(w * t), 0.5 * a * np.sin(2.0 * w * t)], axis=-1)
            dp = np.stack([a * w * np.cos(w * t), a * w * np.cos(2.0 * w * t)], axis=-1)
            ddp = np.stack([-a * w * w * np.sin(w * t),
                            -2.0 * a * w * w * np.sin(2.0 * w * t)], axis=-1)
            return p, dp, ddp, None
        return self._square(t)

    def _square(self, t):
        a, side_time = self.size, self.period / 4.0
        t_move = _MOVE_FRACTION * side_time
        t_turn = side_time - t_move
        k = np.clip(np.floor(t / side_time), 0, 3)
        local = t - k * side_time
        angle = k * (0.5 * math.pi)
        corner_x = np.choose(k.astype(int), [-0.5, 0.5, 0.5, -0.5]) * a
        corner_y = np.choose(k.astype(int), [-0.5, -0.5, 0.5, 0.5]) * a
        moving = local < t_move
        s, ds, dds = _cycloid(np.clip(local / t_move, 0.0, 1.0))
        s = np.where(moving, s, 1.0)
        ds, dds = np.where(moving, ds, 0.0), np.where(moving, dds, 0.0)
        c, sn = np.cos(angle), np.sin(angle)
        p = np.stack([corner_x + a * s * c, corner_y + a * s * sn], axis=-1)
        speed = a * ds / t_move
        dp = np.stack([speed * c, speed * sn], axis=-1)
        accel = a * dds / t_move ** 2
        ddp = np.stack([accel * c, accel * sn], axis=-1)
        turn_s, turn_ds, _ = _cycloid(np.clip((local - t_move) / t_turn, 0.0, 1.0))
        turning = ~moving
        psi = angle + np.where(turning, 0.5 * math.pi * turn_s, 0.0)
        psi_dot = np.where(turning, 0.5 * math.pi * turn_ds / t_turn, 0.0)
        return p, dp, ddp, (psi, psi_dot)

    def _position_one(self, t):
        """Return p, dp, ddp (2-tuples) and the square's own heading, for one time t."""
        a, period = self.size, self.period
        if self.shape == 'line':
            speed = a / period
            return (speed * t, 0.0), (speed, 0.0), (0.0, 0.0), None
        w = 2.0 * math.pi / period
        if self.shape == 'circle':
            s, c = math.sin(w * t), math.cos(w * t)
            return ((a * s, -a * c), (a * w * c, a * w * s),
                    (-w * w * (a * s), -w * w * (-a * c)), None)
        if self.shape == 'figure8':
            s1, s2 = math.sin(w * t), math.sin(2.0 * w * t)
            dp = (a * w * math.cos(w * t), a * w * math.cos(2.0 * w * t))
            return (a * s1, 0.5 * a * s2), dp, (-a * w * w * s1, -2.0 * a * w * w * s2), None
        p, dp, ddp, (psi, psi_dot) = self._square(np.array([t]))
        return (tuple(p[0].tolist()), tuple(dp[0].tolist()), tuple(ddp[0].tolist()),
                (float(psi[0]), float(psi_dot[0])))

    def sample_one(self, t):
        """Return (eta_d, eta_dot_d) as 3-tuples of floats for one time t (plain math)."""
        past = t > self.duration or t < 0.0
        t = min(max(t, 0.0), self.duration)
        p, dp, ddp, tangent = self._position_one(t)
        x, y = p[0] + self.center[0], p[1] + self.center[1]
        if self.heading == 'tangent':
            if tangent is None:
                speed2 = dp[0] ** 2 + dp[1] ** 2
                psi = math.atan2(dp[1], dp[0])
                psi_dot = (dp[0] * ddp[1] - dp[1] * ddp[0]) / speed2 if speed2 > 0.0 else 0.0
            else:
                psi, psi_dot = tangent
        elif self.heading == 'fixed':
            psi, psi_dot = self.heading_angle, 0.0
        else:
            psi, psi_dot = self.heading_angle + self.spin_rate * t, self.spin_rate
        if past:
            return (x, y, psi), (0.0, 0.0, 0.0)
        return (x, y, psi), (dp[0], dp[1], psi_dot)

    def _sample(self, t):
        past = (t > self.duration) | (t < 0.0)
        t = np.clip(t, 0.0, self.duration)
        p, dp, ddp, tangent = self._position(t)
        eta = np.empty((t.size, 3))
        eta_dot = np.empty((t.size, 3))
        eta[:, :2] = p + np.asarray(self.center)
        eta_dot[:, :2] = dp
        if self.heading == 'tangent':
            if tangent is None:
                speed2 = dp[:, 0] ** 2 + dp[:, 1] ** 2
                eta[:, 2] = np.arctan2(dp[:, 1], dp[:, 0])
                eta_dot[:, 2] = np.divide(dp[:, 0] * ddp[:, 1] - dp[:, 1] * ddp[:, 0], speed2,
                                          out=np.zeros_like(speed2), where=speed2 > 0.0)
            else:
                eta[:, 2], eta_dot[:, 2] = tangent
        elif self.heading == 'fixed':
            eta[:, 2], eta_dot[:, 2] = self.heading_angle, 0.0
        else:
            eta[:, 2] = self.heading_angle + self.spin_rate * t
            eta_dot[:, 2] = self.spin_rate
        eta_dot[past] = 0.0
        return eta, eta_dot


class SampledTrajectory(Trajectory):
    """Linear interpolation of samples (t, eta); eta_dot_d is each segment's slope."""

    def __init__(self, t, eta):
        """Check the samples (N >= 2, t strictly increasing, finite) and unwrap psi."""
        t = np.asarray(t, dtype=float).reshape(-1)
        eta = np.asarray(eta, dtype=float)
        if t.size < 2 or eta.shape != (t.size, 3):
            raise ValueError(f'need at least 2 samples of (t, x, y, psi) (got {t.size})')
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(eta))):
            raise ValueError('samples must be finite')
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            raise ValueError(f't must be strictly increasing (sample {bad[0] + 1} has '
                             f't = {t[bad[0] + 1]} after {t[bad[0]]})')
        self.t = t - t[0]
        self.eta = eta.copy()
        self.eta[:, 2] = np.unwrap(eta[:, 2])
        with np.errstate(over='ignore', invalid='ignore'):
            self.rates = np.diff(self.eta, axis=0) / np.diff(self.t)[:, None]
        if not np.all(np.isfinite(self.rates)):
            raise ValueError('the samples are too far apart for their times '
                             '(the rates overflow)')
        self.duration = float(self.t[-1])
        self._times = self.t.tolist()  # plain lists for the one-time path
        self._rows, self._rate_rows = self.eta.tolist(), [tuple(r) for r in self.rates.tolist()]

    def sample_one(self, t):
        """Return (eta_d, eta_dot_d) as 3-tuples of floats for one time t (plain math)."""
        times = self._times
        i = min(max(bisect.bisect_right(times, t) - 1, 0), len(times) - 2)
        tc = min(max(t, 0.0), self.duration)
        eta, rate = self._rows[i], self._rate_rows[i]
        dt = tc - times[i]
        position = (eta[0] + rate[0] * dt, eta[1] + rate[1] * dt, eta[2] + rate[2] * dt)
        return position, (rate if 0.0 <= t < self.duration else (0.0, 0.0, 0.0))

    def _sample(self, t):
        i = np.clip(np.searchsorted(self.t, t, side='right') - 1, 0, self.t.size - 2)
        tc = np.clip(t, 0.0, self.duration)
        eta = self.eta[i] + self.rates[i] * (tc - self.t[i])[:, None]
        eta_dot = np.where(((t >= 0.0) & (t < self.duration))[:, None], self.rates[i], 0.0)
        return eta, eta_dot


def times_by_arc_length(eta, speed):
    """
    Return sample times for poses (N, 3) driven at ``speed`` m/s, dropping repeated points.

    Returns (t, eta) without the poses that would not advance along the path.
    """
    eta = np.asarray(eta, dtype=float)
    if not (math.isfinite(speed) and speed > 0.0):
        raise ValueError(f'path speed must be a finite number > 0 (got {speed})')
    step = np.hypot(*np.diff(eta[:, :2], axis=0).T)
    keep = np.concatenate(([True], step > 1e-9))
    eta = eta[keep]
    return np.concatenate(([0.0], np.cumsum(step[step > 1e-9]))) / speed, eta


def parse_csv_columns(text, columns, path):
    """
    Parse the named numeric columns of CSV text with a header: (array (N, k), line numbers).

    Raises ValueError with 'FILE:LINE: problem' (``path`` names the text) for a missing column,
    a non-number or an empty file, so a command-line tool or a node can show it in one line.
    """
    try:
        rows = list(csv.reader(io.StringIO(text, newline='')))
    except csv.Error as error:
        raise ValueError(f'{path}: not CSV: {error}') from None
    if not rows:
        raise ValueError(f'{path}:1: empty file (expected a header {",".join(columns)})')
    header = [name.strip() for name in rows[0]]
    missing = [name for name in columns if name not in header]
    if missing:
        raise ValueError(f'{path}:1: missing column {", ".join(missing)} '
                         f'(header is {",".join(header)}; need {",".join(columns)})')
    index = [header.index(name) for name in columns]
    data, lines = [], []
    for number, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) < len(header):
            raise ValueError(f'{path}:{number}: expected {len(header)} fields, got {len(row)}')
        values = []
        for name, k in zip(columns, index):
            try:
                value = float(row[k])
            except ValueError:
                raise ValueError(f'{path}:{number}: {name} is not a number: '
                                 f'{shown(row[k])}') from None
            if not math.isfinite(value):
                raise ValueError(f'{path}:{number}: {name} is not finite: {shown(row[k])}')
            values.append(value)
        data.append(values)
        lines.append(number)
    return np.array(data, dtype=float).reshape(-1, len(columns)), lines


def parse_time_series(text, columns, path, min_rows=1):
    """Parse CSV text whose first column is a strictly increasing t; ValueError names the line."""
    data, lines = parse_csv_columns(text, columns, path)
    if data.shape[0] < min_rows:
        raise ValueError(f'{path}: need at least {min_rows} row{"s" * (min_rows > 1)} of '
                         f'{",".join(columns)} (got {data.shape[0]})')
    bad = np.flatnonzero(np.diff(data[:, 0]) <= 0.0)
    if bad.size:
        raise ValueError(f'{path}:{lines[bad[0] + 1]}: t is not strictly increasing '
                         f'(t = {data[bad[0] + 1, 0]:g} after {data[bad[0], 0]:g})')
    return data


def zero_order_hold(data, t):
    """Return the rows of ``data`` (t first) held over the grid t: each from its t on."""
    index = np.clip(np.searchsorted(data[:, 0], t + 1e-9, side='right') - 1, 0, None)
    return data[index, 1:]


def trajectory_from_csv(text, path):
    """Return the SampledTrajectory of ``t,x,y,psi`` CSV text; ValueError names the line."""
    data = parse_time_series(text, ('t', 'x', 'y', 'psi'), path, min_rows=2)
    return SampledTrajectory(data[:, 0], data[:, 1:])
