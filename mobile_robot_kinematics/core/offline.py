"""
The closed loop of one plant robot and a tracker without ROS, stepped in integer nanoseconds.

What the simulator and controller nodes do over DDS, in one loop: each period the plant
advances, the tracker gets the robot's odometry (``odom_eta``, noisy when noise is on) and its
command applies at once. Used by the tests, the demo's drift figure and the bench.
"""

from dataclasses import dataclass

from mobile_robot_kinematics.core.tracker import State
import numpy as np


@dataclass
class Run:
    """A closed-loop run: times (s), true poses, odometry poses, references (N, 3) each."""

    t: np.ndarray
    truth: np.ndarray
    odom: np.ndarray
    reference: np.ndarray

    def rms(self, which):
        """Return the RMS position error (m) of ``truth`` or ``odom`` against the reference."""
        error = getattr(self, which)[:, :2] - self.reference[:, :2]
        return float(np.sqrt(np.mean(np.sum(error * error, axis=1))))


def closed_loop(plant, tracker, period_ns, t0_ns, seconds, robot=0):
    """
    Run a one-robot ``tracker`` on robot ``robot`` of ``plant`` every period_ns until it ends.

    Raises TimeoutError, saying where the tracker is, when it has not finished in ``seconds``.
    """
    rows = []
    t, end = t0_ns, t0_ns + int(round(seconds * 1e9))
    while tracker.state is not State.FINISHED:
        if t > end:
            raise TimeoutError(f'closed_loop: the tracker is still {tracker.state.value} after '
                               f'{seconds:g} s (pose {plant.pose(robot)})')
        plant.advance(t)
        odom = tuple(plant.odom_eta[robot].tolist())
        tracker.odometry(odom, tuple(plant.odom_zeta[robot].tolist()), t, t)
        out = tracker.tick(t, 1)
        if out.command is not None:
            plant.command(robot, out.command[0].tolist(), t)
        if tracker.start_time is not None:
            reference, _ = tracker.reference_one(0, tracker.trajectory_time(t))
            rows.append((t * 1e-9, *plant.eta[robot].tolist(), *odom, *reference))
        t += period_ns
    data = np.array(rows, dtype=float).reshape(-1, 10)
    return Run(data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10])
