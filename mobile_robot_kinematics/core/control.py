"""
Trajectory tracking through the inverse kinematics zeta = J^-1(psi) eta_dot.

Plain math for one robot (floats); the laws also take rows of arrays, one entry per robot of a
fleet (``_trig`` and ``_wrap`` pick numpy then), so each law is written once.

Holonomic law: zeta = J^-1(psi) (eta_dot_d + K (eta_d - eta)), K = diag(gains), the yaw error
wrapped to (-pi, pi]. In the inertial frame the error then obeys e_dot = -K e, so each
component decays as exp(-k t); gains of zero leave the lecture's pure inverse kinematics.

Unicycle (differential drive, v = 0): the point P a distance ``lookahead`` ahead of the axle is
fully actuated, P_dot = [[cos psi, -l sin psi], [sin psi, l cos psi]] [u, r], so the same law
applied to P (feedback linearisation) makes P track the reference's point with e_dot = -K e.
"""

import math

from mobile_robot_kinematics.core.kinematics import wrap_angle, wrap_angle_scalar
import numpy as np


def _trig(psi):
    """Return (cos psi, sin psi) of a float, or of an array elementwise."""
    if isinstance(psi, np.ndarray):
        return np.cos(psi), np.sin(psi)
    return math.cos(psi), math.sin(psi)


def _wrap(angle):
    """Wrap a float or an array to (-pi, pi]."""
    return wrap_angle(angle) if isinstance(angle, np.ndarray) else wrap_angle_scalar(angle)


def saturate(zeta, max_linear_speed=0.0, max_angular_speed=0.0):
    """Limit |(u, v)| and |r|; (u, v) is scaled as a vector so its direction is kept. 0 = off."""
    u, v, r = zeta
    if isinstance(u, np.ndarray):  # rows of a fleet
        if max_linear_speed > 0.0:
            speed = np.hypot(u, v)
            scale = max_linear_speed / np.maximum(speed, max_linear_speed)
            u, v = u * scale, v * scale
        if max_angular_speed > 0.0:
            r = np.clip(r, -max_angular_speed, max_angular_speed)
        return (u, v, r)
    if max_linear_speed > 0.0:
        speed = math.hypot(u, v)
        if speed > max_linear_speed:
            scale = max_linear_speed / speed
            u, v = u * scale, v * scale
    if max_angular_speed > 0.0 and abs(r) > max_angular_speed:
        r = math.copysign(max_angular_speed, r)
    return (u, v, r)


def rate_limit(previous, zeta, max_linear_accel, max_angular_accel, dt):
    """
    Return zeta moved from ``previous`` by at most an acceleration limit over dt. 0 = off.

    The change of (u, v) is scaled as a vector (its direction kept) to max_linear_accel dt, the
    change of r clamped to max_angular_accel dt: the simulator's acceleration limits, per command.
    """
    dt = max(dt, 1e-9)  # a zero limit would mean none
    du, dv, dr = saturate(tuple(zeta[k] - previous[k] for k in range(3)),
                          max_linear_accel * dt, max_angular_accel * dt)
    return (previous[0] + du, previous[1] + dv, previous[2] + dr)


def pose_error(eta_d, eta):
    """Return eta_d - eta in the inertial frame with the yaw error wrapped to (-pi, pi]."""
    return (eta_d[0] - eta[0], eta_d[1] - eta[1], _wrap(eta_d[2] - eta[2]))


def body_error(eta_d, eta):
    """Return the pose error expressed in the robot's body frame: J^-1(psi) (eta_d - eta)."""
    ex, ey, epsi = pose_error(eta_d, eta)
    c, s = _trig(eta[2])
    return (c * ex + s * ey, -s * ex + c * ey, epsi)


def tracking_command(eta, eta_d, eta_dot_d, gains, psi=None):
    """
    Return zeta = J^-1(psi) (eta_dot_d + K (eta_d - eta)) for a holonomic robot.

    eta_d is the reference at the time eta was measured; eta_dot_d the reference rate for the
    time the command takes effect; psi the heading then (default: the measured one).
    """
    ex, ey, epsi = pose_error(eta_d, eta)
    wx = eta_dot_d[0] + gains[0] * ex
    wy = eta_dot_d[1] + gains[1] * ey
    psi = eta[2] if psi is None else psi
    c, s = _trig(psi)
    return (c * wx + s * wy, -s * wx + c * wy, eta_dot_d[2] + gains[2] * epsi)


def lookahead_point(eta, lookahead):
    """Return the point ``lookahead`` metres ahead of the pose along its heading."""
    c, s = _trig(eta[2])
    return (eta[0] + lookahead * c, eta[1] + lookahead * s)


def lookahead_command(eta, eta_d, eta_ff, eta_dot_ff, gains, lookahead, psi=None):
    """
    Return zeta = (u, 0, r) steering the lookahead point onto the reference's one.

    eta_d is the reference at the measurement time (for the error); eta_ff and eta_dot_ff are the
    reference and its rate at the time the command takes effect (for the feedforward).
    """
    px, py = lookahead_point(eta, lookahead)
    qx, qy = lookahead_point(eta_d, lookahead)
    c_ff, s_ff = _trig(eta_ff[2])
    wx = eta_dot_ff[0] - lookahead * s_ff * eta_dot_ff[2] + gains[0] * (qx - px)
    wy = eta_dot_ff[1] + lookahead * c_ff * eta_dot_ff[2] + gains[1] * (qy - py)
    psi = eta[2] if psi is None else psi
    c, s = _trig(psi)
    v = np.zeros_like(wx) if isinstance(wx, np.ndarray) else 0.0
    return (c * wx + s * wy, v, (-s * wx + c * wy) / lookahead)
