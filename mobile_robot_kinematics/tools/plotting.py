"""Figures of a run: the lecture's x(t), y(t), psi(t) plots, the path, and an animation (Agg)."""

import math
import os

import matplotlib

matplotlib.use('Agg')
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402


def _ensure_dir(path):
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)


def _heading_marks(ax, eta, count=12, color='C1'):
    """Draw arrows along the path showing the heading psi."""
    idx = np.unique(np.linspace(0, len(eta) - 1, count).astype(int))
    span = max(np.ptp(eta[:, 0]), np.ptp(eta[:, 1]), 0.1)
    ax.quiver(eta[idx, 0], eta[idx, 1], np.cos(eta[idx, 2]), np.sin(eta[idx, 2]),
              color=color, angles='xy', scale_units='xy', scale=12.0 / span, width=0.004)


def plot_run(result, path, title='Kinematic simulation', wheels=None, metadata=None):
    """
    Write a PNG with x(t), y(t), psi(t) (as in the lecture) and the path with headings.

    ``wheels`` = (drive, omega (N, n)) adds the wheel speeds over time.
    """
    _ensure_dir(path)
    t, eta = result.t, result.eta
    rows = 3 if wheels is not None else 2
    fig, grid = plt.subplots(rows, 2, figsize=(10, 3.5 * rows))
    axes = grid[:2]
    if wheels is not None:
        gs = grid[2, 0].get_gridspec()
        for ax in grid[2]:
            ax.remove()
        ax = fig.add_subplot(gs[2, :])
        drive, omega = wheels
        for i, name in enumerate(drive.wheel_names):
            ax.plot(t, omega[:, i], label=name.replace('_joint', ''))
        ax.set_xlabel('t [s]')
        ax.set_ylabel('wheel speed [rad/s]')
        ax.grid(True)
        ax.legend(loc='best', fontsize='small')
    for ax, k, label in zip(axes.flat[:3], range(3), ('x [m]', 'y [m]', 'psi [rad]')):
        ax.plot(t, eta[:, k], 'C0')
        ax.set_xlabel('t [s]')
        ax.set_ylabel(label)
        ax.grid(True)
    ax = axes.flat[3]
    ax.plot(eta[:, 0], eta[:, 1], 'C0', label='path')
    _heading_marks(ax, eta)
    ax.plot(eta[0, 0], eta[0, 1], 'go', label='start')
    ax.plot(eta[-1, 0], eta[-1, 1], 'rs', label='end')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True)
    ax.legend(loc='best')
    fig.suptitle(f'{title} ({result.method}, dt = {t[1] - t[0]:g} s)')
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata=metadata)
    plt.close(fig)


def robot_outline(eta, length, width):
    """Return the corners (4, 2) of a rectangle of the robot body at pose eta."""
    x, y, psi = eta
    half = np.array([[length, width], [length, -width], [-length, -width], [-length, width]])
    half = 0.5 * half
    c, s = math.cos(psi), math.sin(psi)
    return half @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def animate_run(result, path, max_frames=120, fps=10, progress=None, reference=None,
                wheels=None):
    """
    Write a GIF of the robot (an oriented rectangle, nose marked) moving with its trail.

    ``reference`` (M, 2), when given, is drawn dashed as the desired path; ``wheels`` =
    (drive, omega) draws the drive's wheels on the body.
    """
    _ensure_dir(path)
    t, eta = result.t, result.eta
    frames = np.unique(np.linspace(0, len(t) - 1, min(max_frames, len(t))).astype(int))
    span = max(np.ptp(eta[:, 0]), np.ptp(eta[:, 1]), 0.2)
    length, width = 0.12 * span, 0.08 * span
    fig, ax = plt.subplots(figsize=(6, 6))
    margin = length
    ax.set_xlim(eta[:, 0].min() - margin, eta[:, 0].max() + margin)
    ax.set_ylim(eta[:, 1].min() - margin, eta[:, 1].max() + margin)
    ax.set_aspect('equal')
    ax.grid(True)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.plot(eta[:, 0], eta[:, 1], color='0.85', lw=1)
    if reference is not None:
        ax.plot(reference[:, 0], reference[:, 1], 'k--', lw=1, label='desired')
        ax.legend(loc='upper right')
    trail, = ax.plot([], [], 'C0', lw=2)
    body = Polygon(robot_outline(eta[0], length, width), closed=True, fc='C1', ec='k', alpha=0.8)
    ax.add_patch(body)
    nose, = ax.plot([], [], 'k-', lw=2)
    label = ax.set_title('')
    tyres = []
    if wheels is not None:
        drive = wheels[0]
        extent = max(np.abs(drive.positions).max(), 1e-9)
        scale = 0.5 * min(length, width) / extent
        tyre = (0.35 * length, 0.12 * width)
        for _ in range(drive.wheel_count):
            tyres.append(Polygon(np.zeros((4, 2)), closed=True, fc='k'))
            ax.add_patch(tyres[-1])

    def place_tyres(pose):
        if not tyres:
            return
        x, y, psi = pose
        c, s = math.cos(psi), math.sin(psi)
        for patch, (bx, by) in zip(tyres, wheels[0].positions * scale):
            patch.set_xy(robot_outline((x + c * bx - s * by, y + s * bx + c * by, psi), *tyre))

    def draw(k):
        i = frames[k]
        trail.set_data(eta[:i + 1, 0], eta[:i + 1, 1])
        body.set_xy(robot_outline(eta[i], length, width))
        x, y, psi = eta[i]
        nose.set_data([x, x + 0.6 * length * math.cos(psi)], [y, y + 0.6 * length * math.sin(psi)])
        label.set_text(f't = {t[i]:.2f} s')
        place_tyres(eta[i])
        return trail, body, nose, label

    animation = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    callback = None if progress is None else (lambda done, total: progress(done + 1, total))
    animation.save(path, writer=PillowWriter(fps=fps), progress_callback=callback)
    plt.close(fig)
    return len(frames)


def plot_drift(run, path, title, metadata=None):
    """Write a PNG of a closed loop with noisy odometry: the paths and the errors over time."""
    _ensure_dir(path)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5))
    left.plot(run.reference[:, 0], run.reference[:, 1], 'k--', lw=1, label='reference')
    left.plot(run.odom[:, 0], run.odom[:, 1], 'C0', label='odom (what the controller sees)')
    left.plot(run.truth[:, 0], run.truth[:, 1], 'C3', label='ground_truth')
    left.set_xlabel('x [m]')
    left.set_ylabel('y [m]')
    left.axis('equal')
    left.grid(True)
    left.legend(loc='best', fontsize='small')
    for (a, b), label, color in (((run.odom, run.reference), 'odom - reference', 'C0'),
                                 ((run.truth, run.reference), 'ground_truth - reference', 'C3'),
                                 ((run.odom, run.truth), 'odom - ground_truth (drift)', 'C2')):
        right.plot(run.t - run.t[0], 1e3 * np.hypot(*(a[:, :2] - b[:, :2]).T), color,
                   label=label)
    right.set_xlabel('t [s]')
    right.set_ylabel('position error [mm]')
    right.grid(True)
    right.legend(loc='best', fontsize='small')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100, metadata=metadata)
    plt.close(fig)
