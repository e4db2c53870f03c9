"""A run's tracking errors per robot (RMS, max, final) and its summary: one format for 1 and N."""

import math

import numpy as np


class ErrorStats:
    """Each robot's position error over a run (or a lap): sum of squares, samples, max, final."""

    def __init__(self, count):
        """Start empty for ``count`` robots."""
        self.sum_sq, self.samples = np.zeros(count), np.zeros(count, dtype=np.int64)
        self.max, self.final = np.zeros(count), np.full(count, math.nan)
        self.tau = 0.0  # the latest trajectory time measured (s)

    def add(self, i, error, tau):
        """Take robot i's body-frame error (x, y, yaw) at trajectory time tau (plain math)."""
        size = math.hypot(error[0], error[1])
        self.sum_sq[i] += size * size
        self.samples[i] += 1
        self.max[i] = max(self.max.item(i), size)
        self.final[i] = size
        self.tau = max(self.tau, tau)

    def add_rows(self, rows, errors, tau):
        """Take the errors (K, 3) of robots ``rows`` (K,) at trajectory times tau (K,), numpy."""
        size = np.hypot(errors[:, 0], errors[:, 1])
        np.add.at(self.sum_sq, rows, size * size)
        np.add.at(self.samples, rows, 1)
        np.maximum.at(self.max, rows, size)
        self.final[rows] = size  # numpy assigns the last of repeated rows
        self.tau = max(self.tau, float(tau.max()))

    def summary(self, goal, goal_error, lost):
        """Return the statistics per robot and for the fleet, with each robot's goal."""
        per_robot = []
        for i in range(len(self.samples)):
            samples = int(self.samples[i])
            per_robot.append({
                'rms': math.sqrt(self.sum_sq[i] / samples) if samples else math.nan,
                'max': float(self.max[i]), 'final': float(self.final[i]),
                'samples': samples, 'goal': goal[i],
                'goal_error': tuple(goal_error[i].tolist())})
        samples = int(self.samples.sum())
        rms = [r['rms'] if r['samples'] else -1.0 for r in per_robot]
        worst = int(np.argmax(rms))
        live = [g for g, gone in zip(goal, lost) if not gone]
        fleet_goal = ('timed out' if 'timed out' in live else
                      'reached' if live and all(g == 'reached' for g in live) else None)
        finals = self.final[~np.isnan(self.final)]
        return {'duration': self.tau, 'robots': len(per_robot), 'samples': samples,
                'rms': math.sqrt(self.sum_sq.sum() / samples) if samples else math.nan,
                'max': float(self.max.max()),
                'final': float(finals.max()) if finals.size else math.nan,
                'goal': fleet_goal, 'goal_error': tuple(np.nanmax(goal_error, axis=0).tolist())
                if not np.isnan(goal_error).all() else (math.nan, math.nan),
                'worst_robot': worst, 'worst_rms': per_robot[worst]['rms'],
                'reached': sum(g == 'reached' for g in goal),
                'lost': np.flatnonzero(lost).tolist(), 'per_robot': per_robot}
