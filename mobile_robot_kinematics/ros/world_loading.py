"""
Worlds loaded off the executor: the tick never waits for a map to be read.

A large map takes seconds to read and prepare (its cells, their clearance, the cast's grid):
``BackgroundLoad`` reads it in a thread and hands the result back on the executor (a
steady-clock timer looks for it), so the clock, odometry and other services go on meanwhile.
"""

import threading

from rclpy.clock import Clock, ClockType

POLL_PERIOD = 0.01      # s of wall time between looks for a finished load


class BackgroundLoad:
    """One load at a time, in a thread; its ``done(result, error)`` runs on the executor."""

    def __init__(self, node):
        """Nothing loading yet."""
        self._node = node
        self._timer = self._outcome = self._done = None
        self.what = None  # what is loading (for the refusal of a second load), None: nothing

    @property
    def busy(self):
        """Return True while a load is under way."""
        return self.what is not None

    def start(self, what, work, done):
        """Run ``work()`` in a thread; then ``done(its result, None)`` or ``done(None, error)``."""
        self.what, self._done, self._outcome = what, done, None

        def run():
            try:
                outcome = (work(), None)
            except Exception as error:  # noqa: B902 - handed back to the executor's thread
                outcome = (None, error)
            self._outcome = outcome
        threading.Thread(target=run, name='world load', daemon=True).start()
        self._timer = self._node.create_timer(POLL_PERIOD, self._on_poll_timer,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_poll_timer(self):
        outcome = self._outcome
        if outcome is None:
            return
        self._node.destroy_timer(self._timer)
        done = self._done
        self._timer = self._done = self._outcome = self.what = None
        done(*outcome)
