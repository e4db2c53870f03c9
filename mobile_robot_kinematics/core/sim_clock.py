"""
The simulator's own clock: when simulated time steps by dt, free-running or in lock-step.

Free-running (``lockstep`` false): every wall tick (dt / speed_factor of wall time) steps.
Lock-step: the clock steps as soon as the current tick's odometry has been answered by every
controller taking part (``expected`` answers: the publishers matched to the command topics),
or, failing that, ``timeout`` wall seconds after the tick; then it free-runs on the wall ticks
until the answers come back. Before the first answer it stands still with no timeout, so a run
starts when its controller does. An answer is a command received while the clock stands at a
tick: a stamped one counts only for the tick of its stamp.

Times are integer nanoseconds given by the caller; nothing here reads a clock or logs.
"""

from mobile_robot_kinematics.core.events import ClockEvent, Event


class SimulatedClock:
    """Simulated time from ``start_ns`` in steps of ``dt_ns``; see the module docstring."""

    def __init__(self, start_ns, dt_ns, lockstep=False, timeout_ns=1_000_000_000):
        """Stand at start_ns; the first tick (``step``) publishes time start_ns itself."""
        self.time_ns = start_ns
        self.dt_ns = dt_ns
        self.lockstep = lockstep
        self.timeout_ns = timeout_ns
        self.started = not lockstep
        self.free_running = False
        self.answers = 0
        self._deadline = None

    def step(self, wall_ns):
        """Advance by dt (call when ``wall_tick`` or ``answer`` says so); return the new time."""
        self.time_ns += self.dt_ns
        self.answers = 0
        self._deadline = wall_ns + self.timeout_ns
        return self.time_ns

    def wall_tick(self, wall_ns):
        """Return (whether to step now, events) at a wall tick."""
        if not self.lockstep or self.free_running:
            return True, []
        if not self.started:
            return False, [Event(ClockEvent.WAITING)]
        if self._deadline is None:  # started by a first answer that did not step: wait from now
            self._deadline = wall_ns + self.timeout_ns
            return False, []
        if wall_ns >= self._deadline:
            self.free_running = True
            return True, [Event(ClockEvent.TIMED_OUT, value=self.timeout_ns * 1e-9)]
        return False, []

    def answer(self, stamp_ns, expected):
        """Count a command (stamp_ns None when unstamped); return (step now, events)."""
        if not self.lockstep or (stamp_ns is not None and stamp_ns != self.time_ns):
            return False, []
        self.answers += 1
        self.started = True
        if self.answers < max(1, expected):
            return False, []
        if self.free_running:
            self.free_running = False
            return True, [Event(ClockEvent.RESUMED)]
        return True, []

    def rearm(self, wall_ns):
        """Restart the wait for answers at wall_ns (after a pause: the pause is no timeout)."""
        self._deadline = wall_ns + self.timeout_ns

    def restart(self, start_ns):
        """Stand at start_ns again as at construction (a reset of simulated time)."""
        self.time_ns = start_ns
        self.started = not self.lockstep
        self.free_running = False
        self.answers = 0
        self._deadline = None
