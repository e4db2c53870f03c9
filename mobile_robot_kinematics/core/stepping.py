"""
How a plant cuts time into steps: the fewest equal steps of at most dt, per robot or per row.

Every integrate path of ``core.plant`` (one robot in plain math, N robots in numpy, the realism's
noise cells) steps by ``equal_steps``; a step that leaves the floating-point range is reported,
never written.
"""

import math

from mobile_robot_kinematics.core.integrators import increments
from mobile_robot_kinematics.core.kinematics import wrap_angle, wrap_angle_scalar
import numpy as np

PI = math.pi


def equal_steps(duration, dt):
    """
    Yield the step lengths (s) that cut each duration into its fewest equal steps of at most dt.

    ``duration``: seconds, a float or an array of rows; a row done in fewer steps than the
    longest gets 0 for the rest (it holds). Every integrate path steps by these.
    """
    steps = np.maximum(1, np.ceil(np.asarray(duration) / dt - 1e-9)).astype(np.int64)
    h = duration / steps
    for k in range(int(steps.max())):
        yield h if k == 0 else np.where(k < steps, h, 0.0)


def step_row(step, eta, zeta, duration, dt):
    """Return one robot's eta after ``duration`` s (psi in (-pi, pi]), or None if not finite."""
    if duration <= dt:
        eta = step(eta, zeta, duration)
    else:
        for h in equal_steps(duration, dt):
            eta = step(eta, zeta, float(h))
    x, y, psi = eta
    if (x - x) + (y - y) + (psi - psi) != 0.0:  # NaN unless all three are finite
        return None
    if not -PI < psi <= PI:
        psi = wrap_angle_scalar(psi)
    return x, y, psi


def step_rows(method, eta, zeta, duration, dt):
    """
    Return (eta after each row's ``duration`` (rows,) s, the rows that left the float range).

    One numpy update per step; a bad row keeps its ``eta``; headings wrapped to (-pi, pi].
    """
    after = eta.copy()
    for hk in equal_steps(duration, dt):
        with np.errstate(over='ignore', invalid='ignore'):
            after += increments(method, after[:, 2], zeta, hk)
    bad = ~np.all(np.isfinite(after), axis=1)
    if bad.any():
        after[bad] = eta[bad]
    wrap_rows(after)
    return after, bad


def wrap_rows(eta, rows=slice(None)):
    """Wrap the headings of eta[rows] into (-pi, pi] in place."""
    psi = eta[rows, 2]
    outside = (psi <= -PI) | (psi > PI)
    if outside.any():
        psi[outside] = wrap_angle(psi[outside])
        eta[rows, 2] = psi


def pieces(start, t_ns, dt, noisy):
    """
    Yield (h (rows,) in s, noise cell) covering each row's [start, t_ns] (ns), h = 0 holding.

    With noise on, time is cut on the fixed grid of dt (the noise cells); else each row's
    interval is cut into equal steps of at most dt, as the plain paths do.
    """
    if not noisy:
        for h in equal_steps((t_ns - start) * 1e-9, dt):
            yield h, None
        return
    dt_ns = int(round(dt * 1e9))
    for cell in range(int(start.min()) // dt_ns, (t_ns - 1) // dt_ns + 1):
        low = np.maximum(start, cell * dt_ns)
        yield np.maximum(min(t_ns, (cell + 1) * dt_ns) - low, 0) * 1e-9, cell
