"""
Differential kinematics of a land-based mobile robot (numpy only).

The names used throughout the core:

- eta = [x, y, psi]: the pose in the odom (inertial) frame; metres and radians, psi the heading
  (yaw) measured counter-clockwise from the x axis (REP 103 / REP 105).
- zeta = [u, v, r]: the body velocity in the base frame; u forward, v lateral (to the left),
  r the yaw rate.
- J(psi): the Jacobian that maps body to inertial velocity, eta_dot = J(psi) zeta, with
  J(psi) = [[cos psi, -sin psi, 0], [sin psi, cos psi, 0], [0, 0, 1]].
  It is a rotation, so J^-1(psi) = J^T(psi) and det J = 1.
- dt: the integration step in seconds.

Every function also takes arrays: psi of shape (N,) gives J of shape (N, 3, 3), and zeta or
eta_dot of shape (N, 3) give results of shape (N, 3).
"""

import math

import numpy as np

ZETA_ZERO = (0.0, 0.0, 0.0)  # a robot at rest


def jacobian(psi):
    """Return J(psi), the body-to-inertial velocity map eta_dot = J(psi) zeta."""
    psi = np.asarray(psi, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    zero, one = np.zeros_like(psi), np.ones_like(psi)
    return np.stack([
        np.stack([c, -s, zero], axis=-1),
        np.stack([s, c, zero], axis=-1),
        np.stack([zero, zero, one], axis=-1),
    ], axis=-2)


def jacobian_inv(psi):
    """Return J^-1(psi) in closed form: the transpose of J(psi), since J is a rotation."""
    return np.swapaxes(jacobian(psi), -1, -2)


def body_to_world_cs(c, s, u, v, r, out=None):
    """
    Return J(psi) zeta as (x_dot, y_dot, psi_dot) from c = cos psi and s = sin psi.

    The one place J is applied: plain floats for the per-tick steps, arrays for the rest;
    ``out`` (three arrays) takes the rows in place, sparing large temporaries.
    """
    if out is None:
        return c * u - s * v, s * u + c * v, r
    x_dot, y_dot, psi_dot = out
    np.multiply(c, u, out=x_dot)
    x_dot -= s * v
    np.multiply(s, u, out=y_dot)
    y_dot += c * v
    psi_dot[...] = r
    return out


def body_to_world(psi, zeta):
    """Return eta_dot = J(psi) zeta: the inertial velocity of a body velocity."""
    psi = np.asarray(psi, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    u, v, r = zeta[..., 0], zeta[..., 1], zeta[..., 2]
    return np.stack(body_to_world_cs(c, s, u, v, r * np.ones_like(c)), axis=-1)


def world_to_body(psi, eta_dot):
    """Return zeta = J^-1(psi) eta_dot: the body velocity of an inertial velocity."""
    psi = np.asarray(psi, dtype=float)
    eta_dot = np.asarray(eta_dot, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    x_dot, y_dot, psi_dot = eta_dot[..., 0], eta_dot[..., 1], eta_dot[..., 2]
    return np.stack([c * x_dot + s * y_dot, -s * x_dot + c * y_dot, psi_dot * np.ones_like(c)],
                    axis=-1)


def wrap_angle(angle):
    """Wrap an angle (scalar or array) to (-pi, pi]."""
    if np.ndim(angle) == 0:
        return wrap_angle_scalar(float(angle))
    angle = np.asarray(angle, dtype=float)
    wrapped = np.mod(angle + math.pi, 2.0 * math.pi) - math.pi
    return np.where(wrapped == -math.pi, math.pi, wrapped)


def wrap_angle_scalar(angle):
    """Wrap one float to (-pi, pi] with plain math: the per-tick path of the nodes."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def yaw_xyzw(psi):
    """Return the quaternion (x, y, z, w) of a rotation psi about z."""
    return 0.0, 0.0, math.sin(0.5 * psi), math.cos(0.5 * psi)


def xyzw_yaw(x, y, z, w):
    """Return the yaw of the quaternion (x, y, z, w) (any roll and pitch are ignored)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def map_to_odom(eta_true, eta_odom):
    """
    Return the planar transforms map -> odom (N, 3) that put each odometry pose on the truth.

    T(map, odom) = T(map, base) T(odom, base)^-1: with drift-free odometry the identity; with
    drift, what a perfect localizer publishes (the true pose is in the map frame).
    """
    eta_true, eta_odom = np.atleast_2d(eta_true), np.atleast_2d(eta_odom)
    yaw = eta_true[:, 2] - eta_odom[:, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    x = eta_true[:, 0] - (c * eta_odom[:, 0] - s * eta_odom[:, 1])
    y = eta_true[:, 1] - (s * eta_odom[:, 0] + c * eta_odom[:, 1])
    return np.stack([x, y, np.arctan2(np.sin(yaw), np.cos(yaw))], axis=1)
