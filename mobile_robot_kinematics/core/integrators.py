"""
One integration step of eta_dot = J(psi) zeta with zeta held constant over the step.

Three methods, by name in ``METHODS``:

- ``euler``: the lecture's eta + dt J(psi) zeta (first order);
- ``rk4``: classical Runge-Kutta (fourth order);
- ``exact``: the SE(2) exponential of the constant body twist, exact for any dt.

The scalar functions (``euler_step``, ``rk4_step``, ``exact_step``) use plain ``math`` on
floats: the simulator node calls one per tick. ``increments`` computes the same steps for
arrays of headings and twists at once, for the vectorized offline simulation.
``ramp_increments`` integrates a twist that changes linearly within the step (an acceleration
limit), with the same three methods.
"""

import math

from mobile_robot_kinematics.core.kinematics import body_to_world_cs
import numpy as np

METHODS = ('euler', 'rk4', 'exact')

# Below this |r dt| the exact step uses the series of sin(th)/th and (1 - cos th)/th.
_SERIES_LIMIT = 1e-4


def euler_increment(eta_dot, dt, out=None):
    """
    Return dt eta_dot, eta_dot = J(psi_i) zeta_i: the lecture's Euler increment.

    The one place the Euler rule eta[i+1] = eta[i] + dt J(psi_i) zeta_i is written: a tuple of
    floats for the scalar step, arrays for ``increments`` and ``simulation.simulate``.
    """
    if out is None and isinstance(eta_dot, tuple):
        x_dot, y_dot, psi_dot = eta_dot
        return dt * x_dot, dt * y_dot, dt * psi_dot
    return np.multiply(eta_dot, dt, out=out)


def euler_step(eta, zeta, dt):
    """Return eta + dt J(psi) zeta: the lecture's Euler step, as a tuple (x, y, psi)."""
    x, y, psi = eta
    u, v, r = zeta
    dx, dy, dpsi = euler_increment(body_to_world_cs(math.cos(psi), math.sin(psi), u, v, r), dt)
    return (x + dx, y + dy, psi + dpsi)


def rk4_step(eta, zeta, dt):
    """Return one classical Runge-Kutta step of eta_dot = J(psi) zeta, zeta held."""
    x, y, psi = eta
    u, v, r = zeta
    # psi_dot = r is constant, so the two middle stages share psi + r dt / 2.
    c0, s0 = math.cos(psi), math.sin(psi)
    c1, s1 = math.cos(psi + 0.5 * dt * r), math.sin(psi + 0.5 * dt * r)
    c2, s2 = math.cos(psi + dt * r), math.sin(psi + dt * r)
    c = (c0 + 4.0 * c1 + c2) / 6.0
    s = (s0 + 4.0 * s1 + s2) / 6.0
    x_dot, y_dot, _ = body_to_world_cs(c, s, u, v, r)
    return (x + dt * x_dot, y + dt * y_dot, psi + dt * r)


def _sinc_cosc(theta):
    """Return (sin th / th, (1 - cos th) / th), smooth through th = 0."""
    if abs(theta) < _SERIES_LIMIT:
        t2 = theta * theta
        return 1.0 - t2 / 6.0, theta * (0.5 - t2 / 24.0)
    half = math.sin(0.5 * theta)
    return math.sin(theta) / theta, 2.0 * half * half / theta


def exact_step(eta, zeta, dt):
    """Return the exact pose after moving with the constant body twist zeta for dt."""
    x, y, psi = eta
    u, v, r = zeta
    sinc, cosc = _sinc_cosc(r * dt)
    c, s = math.cos(psi), math.sin(psi)
    # The body-frame displacement dt * [[sinc, -cosc], [cosc, sinc]] [u, v], rotated by psi.
    bx = dt * (sinc * u - cosc * v)
    by = dt * (cosc * u + sinc * v)
    dx, dy, _ = body_to_world_cs(c, s, bx, by, 0.0)
    return (x + dx, y + dy, psi + dt * r)


STEPS = {'euler': euler_step, 'rk4': rk4_step, 'exact': exact_step}


def step_function(method):
    """Return the scalar step function for a method name, or raise ValueError naming it."""
    try:
        return STEPS[method]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown integration method {method!r} (choose from {', '.join(METHODS)})"
        ) from None


def sinc_cosc(theta):
    """Return arrays sin(th) / th and (1 - cos th) / th, smooth through th = 0."""
    theta = np.asarray(theta, dtype=float)
    small = np.abs(theta) < _SERIES_LIMIT
    safe = np.where(small, 1.0, theta)
    t2 = theta * theta
    sinc = np.where(small, 1.0 - t2 / 6.0, np.sin(safe) / safe)
    cosc = np.where(small, theta * (0.5 - t2 / 24.0), 2.0 * np.sin(0.5 * safe) ** 2 / safe)
    return sinc, cosc


def increments(method, psi, zeta, dt):
    """Return the world-frame change of one step for headings psi (N,) and twists zeta (N, 3)."""
    step_function(method)
    psi = np.asarray(psi, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    dt = np.asarray(dt, dtype=float)
    u, v, r = zeta[:, 0], zeta[:, 1], zeta[:, 2]
    if method == 'euler':
        rates = body_to_world_cs(np.cos(psi), np.sin(psi), u, v, r)
        return euler_increment(np.stack(rates, axis=-1), dt[..., None])
    if method == 'rk4':
        c = (np.cos(psi) + 4.0 * np.cos(psi + 0.5 * dt * r) + np.cos(psi + dt * r)) / 6.0
        s = (np.sin(psi) + 4.0 * np.sin(psi + 0.5 * dt * r) + np.sin(psi + dt * r)) / 6.0
        bx, by = dt * u, dt * v
    else:
        sinc, cosc = sinc_cosc(r * dt)
        c, s = np.cos(psi), np.sin(psi)
        bx = dt * (sinc * u - cosc * v)
        by = dt * (cosc * u + sinc * v)
    return np.stack(body_to_world_cs(c, s, bx, by, dt * r * np.ones_like(c)), axis=-1)


def twist_jacobian(method, psi, zeta, dt):
    """
    Return d increment / d zeta (N, 3, 3) of one held-twist step: G of the noise propagation.

    Exact for ``euler`` (dt J(psi)) and ``exact`` (the derivative of the SE(2) exponential, so
    that the linearization of a step cut in two is the product of its pieces'); ``rk4`` takes
    the exact one, which it approximates to fourth order.
    """
    psi, dt = np.asarray(psi, dtype=float), np.asarray(dt, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    g = np.zeros(psi.shape + (3, 3))
    g[..., 2, 2] = dt
    if method == 'euler':
        g[..., 0, 0], g[..., 0, 1], g[..., 1, 0], g[..., 1, 1] = dt * c, -dt * s, dt * s, dt * c
        return g
    u, v, theta = zeta[..., 0], zeta[..., 1], zeta[..., 2] * dt
    sinc, cosc = sinc_cosc(theta)
    small = np.abs(theta) < _SERIES_LIMIT
    safe = np.where(small, 1.0, theta)
    t2 = theta * theta
    d_sinc = np.where(small, theta * (t2 / 30.0 - 1.0 / 3.0), (np.cos(safe) - sinc) / safe)
    d_cosc = np.where(small, 0.5 - t2 / 8.0, sinc - cosc / safe)
    body = np.stack((dt * sinc, dt * cosc, -dt * cosc, dt * sinc,  # d b / d u, d b / d v
                     dt * dt * (d_sinc * u - d_cosc * v), dt * dt * (d_cosc * u + d_sinc * v)),
                    axis=-1).reshape(psi.shape + (3, 2))
    g[..., 0, :] = c[..., None] * body[..., 0] - s[..., None] * body[..., 1]
    g[..., 1, :] = s[..., None] * body[..., 0] + c[..., None] * body[..., 1]
    return g


_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


def ramp_increments(method, psi, zeta0, zeta1, dt):
    """
    Return the world-frame change of one step whose twist goes linearly from zeta0 to zeta1.

    Arrays: psi (N,), zeta0 and zeta1 (N, 3), dt (N,). The heading change dt (r0 + r1) / 2 is
    exact for every method. ``euler`` moves along J(psi) times the step's mean twist (the
    lecture's step for a held twist); ``rk4`` is classical Runge-Kutta of the time-varying
    twist; ``exact`` integrates J(psi(t)) over the exact quadratic heading psi(t) with 8-point
    Gauss-Legendre (error below 1e-15 of the step for heading changes up to a radian).
    """
    step_function(method)
    psi, dt = np.asarray(psi, dtype=float), np.asarray(dt, dtype=float)
    zeta0, zeta1 = np.asarray(zeta0, dtype=float), np.asarray(zeta1, dtype=float)
    dpsi = 0.5 * dt * (zeta0[:, 2] + zeta1[:, 2])
    if method == 'euler':
        mean = 0.5 * (zeta0 + zeta1)
        x_dot, y_dot, _ = body_to_world_cs(np.cos(psi), np.sin(psi), mean[:, 0], mean[:, 1], 0.0)
        return np.stack((dt * x_dot, dt * y_dot, dpsi), axis=-1)
    if method == 'rk4':
        mid = 0.5 * (zeta0 + zeta1)
        stages = ((psi, zeta0, 1.0), (psi + 0.5 * dt * zeta0[:, 2], mid, 2.0),
                  (psi + 0.5 * dt * mid[:, 2], mid, 2.0), (psi + dt * mid[:, 2], zeta1, 1.0))
    else:
        slope = zeta1 - zeta0
        stages = []
        for node, weight in zip(_GAUSS_NODES, _GAUSS_WEIGHTS):
            s = 0.5 * (node + 1.0)  # the fraction of the step
            heading = psi + dt * s * (zeta0[:, 2] + 0.5 * s * slope[:, 2])
            stages.append((heading, zeta0 + s * slope, 3.0 * weight))
    x_dot = y_dot = 0.0
    for heading, zeta, weight in stages:
        dx, dy, _ = body_to_world_cs(np.cos(heading), np.sin(heading), zeta[:, 0], zeta[:, 1],
                                     0.0)
        x_dot, y_dot = x_dot + weight * dx, y_dot + weight * dy
    return np.stack((dt * x_dot / 6.0, dt * y_dot / 6.0, dpsi), axis=-1)
