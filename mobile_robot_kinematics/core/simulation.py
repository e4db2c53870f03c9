"""
Offline kinematic simulation over a time grid, and inverse kinematics of a sampled path.

``simulate`` is the lecture's MATLAB script as a function: t = 0:dt:t_final, and with
``method='euler'`` the recursion eta[i+1] = eta[i] + dt J(psi_i) zeta_i. A constant or sampled
zeta is integrated without a Python loop per step (psi first, as a running sum, then x and y as
running sums of their increments); a feedback zeta(t, eta) is integrated step by step.
"""

from dataclasses import dataclass
import math

from mobile_robot_kinematics.core.integrators import (
    euler_increment, increments, sinc_cosc, step_function)
from mobile_robot_kinematics.core.kinematics import body_to_world, body_to_world_cs, world_to_body
import numpy as np


@dataclass(frozen=True)
class SimulationResult:
    """Samples of a run: t (N,), eta (N, 3), zeta (N, 3) and eta_dot = J(psi) zeta (N, 3)."""

    t: np.ndarray
    eta: np.ndarray
    zeta: np.ndarray
    eta_dot: np.ndarray
    method: str


def time_grid(dt, t_final):
    """Return t = 0, dt, ..., t_final with N = round(t_final / dt) + 1 samples (MATLAB 0:dt:ts)."""
    dt = float(dt)
    t_final = float(t_final)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt must be a finite number > 0 (got {dt})')
    if not (math.isfinite(t_final) and t_final >= dt):
        raise ValueError(f't_final must be a finite number >= dt (got {t_final})')
    n = int(round(t_final / dt)) + 1
    return dt * np.arange(n)


def _as_pose(eta0):
    eta0 = np.asarray(eta0, dtype=float).reshape(-1)
    if eta0.shape != (3,) or not np.all(np.isfinite(eta0)):
        raise ValueError(f'eta0 must be 3 finite numbers [x, y, psi] (got {eta0.tolist()})')
    return eta0


def simulate(zeta, eta0=(0.0, 0.0, 0.0), dt=0.1, t_final=10.0, method='euler'):
    """
    Integrate eta_dot = J(psi) zeta from eta0 over t = 0:dt:t_final.

    zeta is a constant (u, v, r), an (N, 3) array with one row per sample (row i is held over
    [t_i, t_i+1)), or a callable f(t, eta) -> (u, v, r) for state feedback.
    """
    step = step_function(method)
    t = time_grid(dt, t_final)
    n = t.size
    eta0 = _as_pose(eta0)
    if callable(zeta):
        return _simulate_feedback(zeta, eta0, t, dt, method, step)
    zeta = np.asarray(zeta, dtype=float)
    constant = zeta.shape == (3,)
    if not constant and zeta.shape != (n, 3):
        raise ValueError(f'zeta must be (u, v, r) or an array of shape ({n}, 3) '
                         f'(got shape {zeta.shape})')
    if not (math.isfinite(zeta.max()) and math.isfinite(zeta.min())):  # NaN propagates
        raise ValueError('zeta must be finite')
    if not constant:
        zeta = np.array(zeta, order='F')  # a copy, with contiguous u, v and r columns
    u, v, r = (zeta if constant else zeta.T)
    # eta is C-ordered, so x + i y of a row is one complex number; eta_dot and a constant zeta
    # are built as contiguous rows and returned transposed: no strided writes.
    eta = np.empty((n, 3))
    trig = np.empty((2, n))
    psi = eta[:, 2]
    # psi depends on r alone, so it is a running sum; then x and y are running sums too.
    psi[0] = eta0[2]
    np.multiply(r if constant else r[:-1], dt, out=psi[1:])
    np.cumsum(psi, out=psi)
    c, s = np.cos(psi, out=trig[0]), np.sin(psi, out=trig[1])
    eta_dot = body_to_world_cs(c, s, u, v, r, out=np.empty((3, n)))
    if method == 'euler':
        for k in range(2):
            euler_increment(eta_dot[k, :-1], dt, out=eta[1:, k])
    else:
        held = np.broadcast_to(zeta, (n, 3)) if constant else zeta
        eta[1:, :2] = increments(method, psi[:-1], held[:-1], dt)[:, :2]
    eta[0, :2] = eta0[:2]
    # x + i y as one complex running sum: the same additions as two real ones, in one pass.
    position = np.ndarray((n,), np.complex128, eta, strides=(eta.strides[0],))
    np.cumsum(position, out=position)
    if constant:
        zeta = np.broadcast_to(zeta, (n, 3))  # one row for every sample, read-only
    return SimulationResult(t, eta, zeta, eta_dot.T, method)


def _simulate_feedback(policy, eta0, t, dt, method, step):
    n = t.size
    eta = np.empty((n, 3))
    zeta = np.empty((n, 3))
    state = tuple(eta0)
    for i in range(n):
        eta[i] = state
        command = np.asarray(policy(float(t[i]), eta[i].copy()), dtype=float).reshape(-1)
        if command.shape != (3,) or not np.all(np.isfinite(command)):
            raise ValueError(f'zeta({t[i]:g}, eta) must return 3 finite numbers '
                             f'(got {command.tolist()})')
        zeta[i] = command
        if i + 1 < n:
            state = step(state, tuple(command), dt)
    return SimulationResult(t, eta, zeta, body_to_world(eta[:, 2], zeta), method)


def simulate_loop(zeta, eta0, dt, t_final, method='euler'):
    """Integrate a constant or sampled zeta with one scalar step per sample (the reference)."""
    step = step_function(method)
    t = time_grid(dt, t_final)
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), (t.size, 3))
    eta = np.empty((t.size, 3))
    state = tuple(_as_pose(eta0))
    for i in range(t.size):
        eta[i] = state
        state = step(state, tuple(zeta[i]), dt)
    return eta


def inverse_kinematics(t, eta_d, method='euler'):
    """
    Return zeta (N, 3) that drives the robot along the sampled trajectory eta_d (N, 3).

    The lecture's inverse problem, zeta = J^-1(psi) eta_dot, with eta_dot by forward differences
    after psi is unwrapped. ``method='euler'`` inverts the Euler step exactly; ``'exact'``
    inverts the SE(2) exponential, so a run of either ``simulate`` method is recovered. The last
    row repeats the one before it.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    eta_d = np.asarray(eta_d, dtype=float)
    if eta_d.ndim != 2 or eta_d.shape != (t.size, 3) or t.size < 2:
        raise ValueError(f'need t (N,) and eta_d (N, 3) with N >= 2 (got {t.shape}, '
                         f'{eta_d.shape})')
    h = np.diff(t)
    if not np.all(h > 0.0):
        raise ValueError('t must be strictly increasing')
    eta_d = eta_d.copy()
    eta_d[:, 2] = np.unwrap(eta_d[:, 2])
    delta = np.diff(eta_d, axis=0)
    psi = eta_d[:-1, 2]
    if method == 'euler':
        zeta = world_to_body(psi, delta / h[:, None])
    elif method == 'exact':
        r = delta[:, 2] / h
        body = world_to_body(psi, delta)
        sinc, cosc = sinc_cosc(delta[:, 2])
        norm = (sinc ** 2 + cosc ** 2) * h
        u = (sinc * body[:, 0] + cosc * body[:, 1]) / norm
        v = (-cosc * body[:, 0] + sinc * body[:, 1]) / norm
        zeta = np.stack([u, v, r], axis=-1)
    else:
        raise ValueError(f'unknown inverse kinematics method {method!r} (choose euler, exact)')
    return np.vstack([zeta, zeta[-1:]])
