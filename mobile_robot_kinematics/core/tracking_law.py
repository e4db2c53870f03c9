"""
The law of control for N robots: body-frame commands from the references and the odometry.

``law`` is written once, for floats and for arrays alike (``core.control``); it is fed in plain
math robot by robot below ``VECTOR_MIN`` robots (cheaper for a few) and in one numpy evaluation
from there. The feedforward and the heading are taken at the middle of the interval the command
is held; the command is rate-limited and non-finite rows are refused (``Tracker.tick``).
"""

import math

from mobile_robot_kinematics.core.control import (
    lookahead_command, rate_limit, saturate, tracking_command)
from mobile_robot_kinematics.core.events import Event, TrackerEvent
import numpy as np

VECTOR_MIN = 16  # robots from which one numpy evaluation of the law beats plain math per robot


def commands(tracker, now_ns, hold, events):
    """
    Return what ``tracker``'s robots are to be sent at now_ns, (N, 3); refusals to ``events``.

    ``hold`` (N,): the robots past the end, driven toward the final pose without feedforward.
    """
    cfg = tracker.config
    t_mid = now_ns + int(0.5 * cfg.dt * 1e9)  # the command is held over [now, now + dt]
    if tracker.count < VECTOR_MIN:
        command = np.array([command_one(tracker, i, t_mid, held) for i, held in
                            enumerate(hold.tolist())], dtype=float)
    else:
        command = command_all(tracker, t_mid, hold)
    if cfg.max_linear_accel or cfg.max_angular_accel:
        held = cfg.dt if tracker.sent_ns is None else max(0, now_ns - tracker.sent_ns) * 1e-9
        command = np.stack(rate_limit(tracker.sent.T, command.T, cfg.max_linear_accel,
                                      cfg.max_angular_accel, held), axis=-1)
    if not np.isfinite(command).all():
        bad = ~np.isfinite(command).all(axis=1)
        for i in np.flatnonzero(bad).tolist():
            events.append(Event(TrackerEvent.REFUSED_COMMAND, i, tuple(command[i].tolist())))
        command[bad] = 0.0
    return command


def law(config, eta, eta_d, eta_ff, eta_dot_ff, psi):
    """Return the control law's body twist, for floats or arrays alike, within the limits."""
    cfg = config
    if cfg.lookahead_law:
        command = lookahead_command(eta, eta_d, eta_ff, eta_dot_ff, cfg.gains,
                                    cfg.lookahead, psi)
    else:
        command = tracking_command(eta, eta_d, eta_dot_ff, cfg.gains, psi)
    return saturate(command, cfg.max_linear_speed, cfg.max_angular_speed)


def command_one(tracker, i, t_mid, hold):
    """Return robot i's command in plain math (floats): the per-robot path."""
    stamp = int(tracker.stamp[i])
    if stamp < 0:
        return (0.0, 0.0, 0.0)
    eta, zeta = tracker.eta[i].tolist(), tracker.zeta[i].tolist()
    if hold:
        eta_d = eta_ff = tracker.reference_one(i, tracker.trajectory.duration)[0]
        eta_dot_ff = (0.0, 0.0, 0.0)
    else:
        eta_d, _ = tracker.reference_one(i, tracker.trajectory_time(stamp))
        eta_ff, eta_dot_ff = tracker.reference_one(i, tracker.trajectory_time(t_mid))
    psi = eta[2] + zeta[2] * (t_mid - stamp) * 1e-9
    if not math.isfinite(psi):
        psi = eta[2]  # an absurd yaw rate in the odometry: do not extrapolate
    return law(tracker.config, eta, eta_d, eta_ff, eta_dot_ff, psi)


def command_all(tracker, t_mid, hold):
    """Return every robot's command with one numpy evaluation of the law."""
    duration = tracker.trajectory.duration
    tau_d = np.where(hold, duration, tracker.trajectory_time(tracker.stamp))
    eta_d, _ = tracker.reference(tau_d)
    eta_ff, eta_dot_ff = tracker.reference(tracker.trajectory_time(t_mid))
    eta_ff = np.where(hold[:, None], eta_d, eta_ff)
    eta_dot_ff = np.where(hold[:, None], 0.0, np.broadcast_to(eta_dot_ff, eta_ff.shape))
    eta = tracker.eta.T
    with np.errstate(over='ignore', invalid='ignore'):
        psi = eta[2] + tracker.zeta[:, 2] * (t_mid - tracker.stamp) * 1e-9
        psi = np.where(np.isfinite(psi), psi, eta[2])
        command = law(tracker.config, eta, eta_d.T, eta_ff.T, eta_dot_ff.T, psi)
    return np.stack(command, axis=-1)
