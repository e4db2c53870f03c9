"""Closed-form motion under a constant body twist, written independently of the package."""

import numpy as np


def constant_twist_pose(eta0, zeta, t):
    """Return eta (N, 3) at times t for a constant (u, v, r), r != 0 or r == 0."""
    x0, y0, psi0 = eta0
    u, v, r = zeta
    t = np.asarray(t, dtype=float)
    psi = psi0 + r * t
    if r == 0.0:
        x = x0 + t * (u * np.cos(psi0) - v * np.sin(psi0))
        y = y0 + t * (u * np.sin(psi0) + v * np.cos(psi0))
    else:
        x = x0 + (u * (np.sin(psi) - np.sin(psi0)) + v * (np.cos(psi) - np.cos(psi0))) / r
        y = y0 + (-u * (np.cos(psi) - np.cos(psi0)) + v * (np.sin(psi) - np.sin(psi0))) / r
    return np.stack([x, y, psi], axis=-1)
