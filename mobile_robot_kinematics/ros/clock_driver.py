"""
The simulator's /clock: a wall-clock timer and ``sim_clock.SimulatedClock`` behind it.

With ``publish_clock`` the simulator owns simulated time. Each step publishes
rosgraph_msgs/Clock on /clock before the tick's odometry, so every node with use_sim_time reads
the stamp the odometry carries. The wall timer runs every dt / speed_factor on the steady clock;
in lock-step the commands (``answer``) step the clock as soon as every controller answered.
"""

import time

from mobile_robot_kinematics.core.sim_clock import SimulatedClock
from mobile_robot_kinematics.ros.conversions import ns_to_stamp
from mobile_robot_kinematics.ros.node_common import publisher
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock as ClockMessage


class ClockDriver:
    """Publishes /clock for ``node`` and calls ``on_tick(t_ns, stepped)`` at each tick."""

    def __init__(self, node, config, on_tick, on_events, may_step=lambda: True):
        """Create the /clock publisher and the wall timer; nothing is published yet."""
        self._node, self._on_tick, self._on_events = node, on_tick, on_events
        self._may_step = may_step  # False while the simulation is paused
        self._owed = False  # every answer came while paused: step when time runs again
        self._start_ns = int(round(config.clock_start * 1e9))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._clock = SimulatedClock(self._start_ns,
                                     int(round(config.dt * 1e9)), config.lockstep,
                                     int(round(config.lockstep_timeout * 1e9)))
        self._publisher = publisher(node, ClockMessage, '/clock', QoSProfile(depth=10))
        self._timer = None
        self._first = True
        self.configure(config)

    @property
    def time_ns(self):
        """Return the simulated time in nanoseconds."""
        return self._clock.time_ns

    def configure(self, config):
        """Apply a new dt, speed_factor or lockstep_timeout from the next tick on."""
        self._clock.dt_ns = int(round(config.dt * 1e9))
        self._clock.timeout_ns = int(round(config.lockstep_timeout * 1e9))
        period = config.dt / config.speed_factor
        if self._timer is None or self._timer.timer_period_ns != int(round(period * 1e9)):
            if self._timer is not None:
                self._node.destroy_timer(self._timer)
            self._timer = self._node.create_timer(period, self._on_wall_tick, clock=self._steady)

    def answer(self, stamp_ns, expected):
        """Count a command answering the current tick; step at once when all answered."""
        step, events = self._clock.answer(stamp_ns, expected)
        self._on_events(events)
        if step and not self._may_step():
            self._owed = True
        elif step:
            self._step()

    started = property(lambda self: self._clock.started,
                       doc='True once lock-step has had its first answer (always free-running).')

    def resume(self):
        """Time runs again (playing or stepping): a tick answered while paused steps now."""
        self._clock.rearm(self._wall_ns())
        if self._owed and self._may_step():
            self._step()

    def step_now(self):
        """Make one step at once (stepping while paused, when no answers drive the clock)."""
        self._step()

    def restart(self):
        """Put simulated time back to clock_start: the start is published again."""
        self._clock.restart(self._start_ns)
        self._owed = False
        self._publish_and_tick(stepped=False)

    def _wall_ns(self):
        return time.monotonic_ns()  # the steady clock of the timer (CLOCK_MONOTONIC)

    def _on_wall_tick(self):
        if self._first:  # the start itself: publish time clock_start and its odometry
            self._first = False
            self._publish_and_tick(stepped=False)
            return
        if not self._may_step():
            return
        step, events = self._clock.wall_tick(self._wall_ns())
        self._on_events(events)
        if step:
            self._step()
        elif not self._clock.started:
            self._publish_and_tick(stepped=False)  # the start again, for controllers joining

    def _step(self):
        self._owed = False
        self._clock.step(self._wall_ns())
        self._publish_and_tick(stepped=True)

    def _publish_and_tick(self, stepped):
        t_ns = self._clock.time_ns
        if self._publisher.get_subscription_count():  # nobody listening: nothing to tell
            self._publisher.publish(ClockMessage(clock=ns_to_stamp(t_ns)))
        self._on_tick(t_ns, stepped)
