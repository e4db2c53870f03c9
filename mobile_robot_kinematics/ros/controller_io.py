"""
The controller's ROS outputs and words: its command publishers, its feedback, its log table.

``Commands`` holds each robot's cmd_vel (and wheel_cmd) publisher and knows which robots are
listening (see ``controller_node``: in real time a robot counts once a command to it was
acknowledged); ``Feedback`` publishes ~/reference and ~/tracking_error; ``MESSAGES`` and
``summary_line`` are what the controller logs.
"""

import time

from geometry_msgs.msg import Vector3Stamped
from mobile_robot_kinematics.core.events import TrackerEvent
from mobile_robot_kinematics.ros import cdr, conversions
from mobile_robot_kinematics.ros.node_common import (
    command_type, INFO, ONCE, publisher, scoped, WARN)
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.duration import Duration
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray

PATH_SAMPLES = 400
MESSAGES = {  # event kind: (level, text) of the events logged as they are
    TrackerEvent.STARTED: (INFO, 'trajectory started'),
    TrackerEvent.RESUMED: (INFO, 'odometry is back: tracking resumed'),
    TrackerEvent.WAITING: (ONCE, 'waiting for a cmd_vel (or wheel_cmd) subscriber to start'),
    TrackerEvent.LOST: (WARN, 'no odometry {value:g} s (odom_timeout) after the others were '
                        'ready: starting without it'),
    TrackerEvent.OUTAGE: (WARN, 'no odometry for {value:g} s (odom_timeout): sending zero '
                          'commands until it returns'),
    TrackerEvent.CLOCK_BACK: (WARN, 'odometry jumped back by {value:.3f} s (a new time base): '
                              'the trajectory starts again'),
    TrackerEvent.REFUSED_ODOMETRY: (WARN, 'ignored odometry with a non-finite value or a bad '
                                    'stamp'),
    TrackerEvent.REFUSED_COMMAND: (WARN, 'the tracking error is beyond floating-point range: '
                                   'sending zero'),
}
SUMMARIES = (TrackerEvent.LAP, TrackerEvent.FINISHED, TrackerEvent.STOPPED)
ACK_WAIT = 0.02  # s a tick may wait, all robots together, for acknowledgements at the start


def summary_line(what, s, names):
    """Return the log line of a run's summary: the robot's, or the fleet's with its worst."""
    goal = '' if s['goal'] is None else (
        f'; goal {s["goal"]}: {1e3 * s["goal_error"][0]:.1f} mm, '
        f'{s["goal_error"][1]:.3f} rad off')
    if s['robots'] == 1:
        return (f'{what}: {s["duration"]:.2f} s tracked, position error RMS '
                f'{1e3 * s["rms"]:.3f} mm, max {1e3 * s["max"]:.3f} mm, final '
                f'{1e3 * s["final"]:.3f} mm ({s["samples"]} odometry samples){goal}')
    lost = [names[i] for i in s['lost']]
    lost = f'; no odometry from {_first_names(lost)}' if lost else ''
    return (f'{what}: {s["robots"]} robots, {s["duration"]:.2f} s tracked, position error RMS '
            f'{1e3 * s["rms"]:.3f} mm over the fleet, max {1e3 * s["max"]:.3f} mm, worst '
            f'{names[s["worst_robot"]]} (RMS {1e3 * s["worst_rms"]:.3f} mm); {s["reached"]} of '
            f'{s["robots"]} within goal_tolerance{lost}')


def robot_lines(s, names, limit):
    """
    Return one line per robot of a fleet's summary, for the first ``limit`` robots.

    Each: RMS, max and final position error, and its goal (reached, timed out, lost; none
    while looping); a last line says how many more robots the data holds.
    """
    if s['robots'] == 1:
        return []
    lost, lines = set(s['lost']), []
    for i, r in enumerate(s['per_robot'][:limit]):
        goal = 'lost' if i in lost else r['goal']
        figures = (f'RMS {1e3 * r["rms"]:.3f} mm, max {1e3 * r["max"]:.3f} mm, final '
                   f'{1e3 * r["final"]:.3f} mm ({r["samples"]} samples)' if r['samples']
                   else 'no samples')
        lines.append(f'  {names[i]}: {figures}' + (f'; goal {goal}' if goal else ''))
    if s['robots'] > limit > 0:
        lines.append(f'  ... and {s["robots"] - limit} more robots (summary_robots '
                     f'{limit}; all in the summary data)')
    return lines


def _first_names(names):
    return ', '.join(names[:5]) + (f' and {len(names) - 5} more' if names[5:] else '')


class Commands:
    """Each robot's command publishers and whether a subscriber acknowledged one."""

    def __init__(self, node, names, cfg, drive):
        """Create cmd_vel (and wheel_cmd for a wheeled drive) publishers for every robot."""
        kind = command_type(cfg.cmd_vel_stamped)
        self.cmd = [publisher(node, kind, scoped(n, 'cmd_vel')) for n in names]
        self.writers = [cdr.CdrWriter('twist_stamped', scoped(n, cfg.base_frame_id))
                        if cfg.cmd_vel_stamped else cdr.CdrWriter('twist')
                        for n in names]
        self.wheels = None
        if drive is not None:
            self.wheels = [publisher(node, Float64MultiArray, scoped(n, 'wheel_cmd'))
                           for n in names]
        self.confirmed = np.zeros(len(names), dtype=bool)  # a subscriber acknowledged one
        self._sent_any, self._all_sent = np.zeros(len(names), dtype=bool), False

    def listeners(self, acknowledged):
        """Return each robot's listening: its subscribers (once one acknowledged a command)."""
        wheels = self.wheels or [None] * len(self.cmd)
        counts = [cmd.get_subscription_count() + (
            wheel.get_subscription_count() if wheel is not None else 0)
            for cmd, wheel in zip(self.cmd, wheels)]
        if not acknowledged:
            return counts
        counts = np.array(counts)
        deadline = time.monotonic() + ACK_WAIT
        for i in np.flatnonzero(~self.confirmed & self._sent_any & (counts > 0)).tolist():
            # Acknowledged: the subscriber has matched us too, so what follows arrives.
            wait = Duration(seconds=max(0.0, deadline - time.monotonic()))
            self.confirmed[i] = all(p.wait_for_all_acked(wait) for p in (self.cmd[i], wheels[i])
                                    if p is not None and p.get_subscription_count())
        self.confirmed &= counts > 0
        self._sent_any &= counts > 0
        self._all_sent = bool(self._sent_any.all())
        return counts * self.confirmed

    def send(self, command, stamp, drive):
        """Publish each robot's row of ``command`` (and its wheel speeds)."""
        for pub, writer, zeta in zip(self.cmd, self.writers, command.tolist()):
            pub.publish(writer.message(zeta, stamp_ns=stamp))
        if self.wheels is not None:
            for pub, speeds in zip(self.wheels, drive.to_wheels(command).tolist()):
                pub.publish(conversions.make_wheel_command(speeds))
        if not self._all_sent:
            self._sent_any[:] = self._all_sent = True


class Feedback:
    """~/reference and ~/tracking_error of each robot (published only to listeners)."""

    def __init__(self, node, names):
        """Create the feedback publishers under the node."""
        self._node, self._names = node, names
        self._pubs = [(publisher(node, Odometry, '~/' + scoped(n, 'reference')),
                       publisher(node, Vector3Stamped, '~/' + scoped(n, 'tracking_error')))
                      for n in names]
        self.listening = []  # robots whose ~/reference has a subscriber (per tick)

    def count_listeners(self):
        """Find the robots whose reference someone listens to (once a tick)."""
        self.listening = [i for i, (pub, _) in enumerate(self._pubs)
                          if pub.get_subscription_count()]
        return self.listening

    def publish(self, out, now_ns):
        """Publish the references and every tracking error of the tracker's output."""
        cfg, names = self._node.config, self._names
        if out.reference is not None:
            eta_d, zeta_d = out.reference
            stamp = Time(nanoseconds=now_ns).to_msg()
            for i in self.listening:
                self._pubs[i][0].publish(conversions.make_odometry(
                    eta_d[i].tolist(), zeta_d[i].tolist(), stamp,
                    scoped(names[i], cfg.odom_frame_id), scoped(names[i], cfg.base_frame_id)))
        for i, stamp_ns, error in zip(*(out.errors or ((), (), ()))):
            pub = self._pubs[i][1]
            if pub.get_subscription_count():
                pub.publish(conversions.make_vector3_stamped(
                    error, conversions.ns_to_stamp(stamp_ns),
                    scoped(names[i], cfg.base_frame_id)))
