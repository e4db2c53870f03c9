"""Closed-form motion under a constant body twist, written independently of the package."""

import numpy as np


def constant_twist_pose(eta0, zeta, t):
    """
    Return eta (N, 3) at times t for a constant (u, v, r), any r including 0.

    In complex form the position moves by t (u + i v) e^(i psi0) e^(i th / 2) sinc(th / 2),
    th = r t: the chord of the arc, which has no cancellation as r -> 0.
    """
    x0, y0, psi0 = eta0
    u, v, r = zeta
    t = np.asarray(t, dtype=float)
    half = 0.5 * r * t
    safe = np.where(half == 0.0, 1.0, half)
    sinc = np.where(half == 0.0, 1.0, np.sin(safe) / safe)
    chord = t * (u + 1j * v) * np.exp(1j * (psi0 + half)) * sinc
    return np.stack([x0 + chord.real, y0 + chord.imag, psi0 + r * t], axis=-1)
