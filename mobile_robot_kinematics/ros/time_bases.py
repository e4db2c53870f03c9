"""
The simulator's time bases: where its time comes from and when its ticks are due.

One interface, one implementation per source, picked at start by ``make_time_base``:

- ``NodeClock``: the node clock (wall time, or another node's /clock); ticks on the timer's
  grid t0 + k dt, catching up late ticks; paused, the time base stands (paused spans are cut).
- ``OwnClock``: the simulator owns time and publishes /clock, a step of dt every
  dt / speed_factor of wall time; paused, the clock stands.
- ``Lockstep``: the own clock stepped as soon as every controller answered the last tick.
- ``ExternalTime``: a caller gives each tick's time (the pytest kit).

A time base never calls the node back. Its methods return the ticks to run now as a list of
(t_ns, stepped), ``stepped`` False for a start tick that publishes without stepping; the node
runs them in order. The node owns the timer (``period`` s on ``timer_clock``) and calls
``on_timer``. Events of the lock-step rules (``core.sim_clock``) are returned beside the ticks.
"""

import time

from mobile_robot_kinematics.core.sim_clock import SimulatedClock
from mobile_robot_kinematics.ros.conversions import ns_to_stamp
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMessage

LATE_TICKS = 25  # at most this many overdue ticks are run at once; older ones are skipped


def ns(seconds):
    """Return seconds as integer nanoseconds."""
    return int(round(seconds * 1e9))


class TimeBase:
    """The interface: now, pause, resume, step and the tick schedule."""

    period = None         # seconds between on_timer calls; None: no timer
    timer_clock = None    # the timer's rclpy Clock; None: the node clock
    resettable = False    # a reset of TIME puts this time back to clock_start
    external = False      # the time is given from outside (pause and step are not ours)

    def now(self):
        """Return the time in ns, or None while there is no clock yet."""
        raise NotImplementedError

    def due(self, now_ns):
        """Return the ticks due by now_ns (run before a command that arrives at now_ns)."""
        return []

    def on_timer(self, until_next=None):
        """Return (ticks, events) at a timer call; until_next(): ns to the timer's next call."""
        return [], []

    def answer(self, stamp_ns, expected):
        """Return (ticks, events) for a command answering the current tick (lock-step)."""
        return [], []

    def answers_step(self, publishers):
        """Return True when answers step the clock while stepping (``publishers`` on cmd_vel)."""
        return False

    def pause(self, at_ns):
        """Stand at ``at_ns`` (the latest tick) until ``resume``."""

    def resume(self):
        """Run again from where the time stood; return the ticks owed."""
        return []

    def step(self):
        """Return the one tick of a step taken now while paused."""
        raise NotImplementedError

    def restart(self):
        """Put the time back to its start; return the start tick."""
        raise NotImplementedError

    def configure(self, config):
        """Take a new dt (and speed_factor, lockstep_timeout) from the next tick on."""

    def on_clock_jump(self):
        """Forget the tick grid after the node clock jumped back."""


class NodeClock(TimeBase):
    """The node clock's time, minus every paused span."""

    def __init__(self, clock, config):
        """Read ``clock`` (the node's rclpy Clock); ticks every dt of it."""
        self._clock = clock
        self._offset_ns, self._frozen_ns, self._next_tick, self._dt_ns = 0, None, None, None
        self.configure(config)

    def configure(self, config):
        """Take a new dt: the node makes a new timer and the grid starts again."""
        if ns(config.dt) != self._dt_ns:
            self._dt_ns, self.period, self._next_tick = ns(config.dt), config.dt, None

    def now(self):
        """Return the node clock's time less the paused spans (None before a clock)."""
        if self._frozen_ns is not None:
            return self._frozen_ns
        return (self._clock.now().nanoseconds - self._offset_ns) or None

    def due(self, now_ns):
        """
        Return the ticks due by ``now_ns`` on the timer's grid, each at its own time.

        Ticks are stamped t0 + k dt. A tick comes from the timer, or first from a callback
        that needs the time (a command): so a late timer (a flood of commands, a busy machine)
        delays ticks but loses none, and a command never moves the plant past a due tick.
        """
        tick = self._next_tick
        if now_ns is None or tick is None or now_ns < tick:
            return []
        dt = self._dt_ns
        count = (now_ns - tick) // dt + 1
        if count > LATE_TICKS:  # a long stall: only the latest tick, the plant integrates the gap
            tick += (count - 1) * dt
            count = 1
        self._next_tick = tick + count * dt
        return [(tick + k * dt, True) for k in range(count)]

    def on_timer(self, until_next=None):
        """Return the ticks due at a timer call; the first call sets the grid's origin."""
        now = self.now()
        if now is None or self._frozen_ns is not None:
            return [], []
        if self._next_tick is None:  # the time this call was due: the grid's origin
            until = until_next() if until_next is not None else None
            self._next_tick = now if until is None else min(now, now + until - self._dt_ns)
        return self.due(now), []

    def pause(self, at_ns):
        """Stand at at_ns: the node clock runs on, this time does not."""
        if self._frozen_ns is None:
            self._frozen_ns, self._next_tick = at_ns or 0, None

    def resume(self):
        """Continue where the time stood: the grid goes on from there."""
        if self._frozen_ns is not None:
            self._offset_ns = self._clock.now().nanoseconds - self._frozen_ns
            self._next_tick = self._frozen_ns + self._dt_ns
            self._frozen_ns = None
        return []

    def step(self):
        """Return the tick dt after where the time stands."""
        self._frozen_ns += self._dt_ns
        return [(self._frozen_ns, True)]

    def on_clock_jump(self):
        """Forget the grid: the next timer call starts it again."""
        self._next_tick = None


class OwnClock(TimeBase):
    """Simulated time the simulator owns, published on /clock before each tick's odometry."""

    resettable = True

    def __init__(self, config, clock_publisher, lockstep=False):
        """Stand at clock_start; the first timer call publishes it and its start tick."""
        self._publisher = clock_publisher
        self._start_ns = ns(config.clock_start)
        self._clock = SimulatedClock(self._start_ns, ns(config.dt), lockstep,
                                     ns(config.lockstep_timeout))
        self._first, self._owed, self._running = True, False, True
        self.timer_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.configure(config)

    def configure(self, config):
        """Apply a new dt, speed_factor or lockstep_timeout from the next tick on."""
        self._clock.dt_ns = ns(config.dt)
        self._clock.timeout_ns = ns(config.lockstep_timeout)
        self.period = config.dt / config.speed_factor

    def now(self):
        """Return the simulated time in ns."""
        return self._clock.time_ns

    def on_timer(self, until_next=None):
        """Return (ticks, events) of a wall tick: a step, or the start published again."""
        if self._first:  # the start itself: publish time clock_start and its odometry
            self._first = False
            return self._tick(False), []
        if not self._running:
            return [], []
        step, events = self._clock.wall_tick(time.monotonic_ns())
        if step:
            return self._step(), events
        if not self._clock.started:
            return self._tick(False), events  # the start again, for controllers joining
        return [], events

    def answer(self, stamp_ns, expected):
        """Count a command answering the current tick; step at once when all answered."""
        step, events = self._clock.answer(stamp_ns, expected)
        if step and not self._running:
            self._owed = True  # answered while paused: steps when time runs again
        elif step:
            return self._step(), events
        return [], events

    def pause(self, at_ns):
        """Stand: wall ticks and answers no longer step."""
        self._running = False

    def resume(self):
        """Run again: a tick answered while paused steps now (the pause is no timeout)."""
        self._running = True
        self._clock.rearm(time.monotonic_ns())  # the steady clock of the timer
        return self._step() if self._owed else []

    def step(self):
        """Make one step at once (stepping while paused, when no answers drive the clock)."""
        return self._step()

    def restart(self):
        """Put simulated time back to clock_start: the start is published again."""
        self._clock.restart(self._start_ns)
        self._owed = False
        return self._tick(False)

    def _step(self):
        self._owed = False
        self._clock.step(time.monotonic_ns())
        return self._tick(True)

    def _tick(self, stepped):
        t_ns = self._clock.time_ns
        if self._publisher.get_subscription_count():  # nobody listening: nothing to tell
            self._publisher.publish(ClockMessage(clock=ns_to_stamp(t_ns)))
        return [(t_ns, stepped)]


class Lockstep(OwnClock):
    """The own clock, stepped when every controller answered (or after lockstep_timeout)."""

    def __init__(self, config, clock_publisher):
        """Stand at clock_start until a controller answers the start."""
        super().__init__(config, clock_publisher, lockstep=True)

    def answers_step(self, publishers):
        """Return True once a controller answered, or while one is on cmd_vel."""
        return self._clock.started or publishers > 0


class ExternalTime(TimeBase):
    """The time a caller gives (``set``); it runs the ticks itself."""

    external = True

    def __init__(self, t_ns):
        """Start at t_ns."""
        self.t_ns = t_ns

    def now(self):
        """Return the time last given."""
        return self.t_ns


def make_time_base(config, clock, clock_publisher):
    """Return the time base of a SimulatorConfig: the node clock, our own /clock or lock-step."""
    if not config.publish_clock:
        return NodeClock(clock, config)
    return (Lockstep if config.lockstep else OwnClock)(config, clock_publisher)
