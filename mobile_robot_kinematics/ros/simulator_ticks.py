"""
The simulator's clockwork: runs the world's ticks as its time base gives them.

``TickRunner`` owns the node's timers (the time base's period, and a step timer while stepping with
nobody to answer), asks the time base which ticks are due, runs each in the core ``World`` and
has the node publish it; in lock-step it counts the commands as answers. The time base never
calls back: every tick passes through ``run``, in order.
"""

from mobile_robot_kinematics.core.world import SimState, Time
from mobile_robot_kinematics.ros.node_common import on_clock_jump_back
from mobile_robot_kinematics.ros.time_bases import ExternalTime, ns


class TickRunner:
    """The ticks of ``world`` from ``time_base``, each core ``Tick`` given to ``publish(tick)``."""

    def __init__(self, node, world, time_base, publish, report, commands):
        """
        Make the timer; ``report(events, group=None)`` logs what the world returns.

        ``commands()`` returns the robots' command subscriptions (whose publishers answer).
        """
        self._node, self._world, self.time_base = node, world, time_base
        self._publish, self._report, self._commands = publish, report, commands
        self._timer = self._step_timer = self._expected = None
        self.count = 0  # ticks that stepped time
        self._replace_timer()
        if not node.config.publish_clock:  # re-arm the timer on a new time base
            self._jump_handle = on_clock_jump_back(node, self._on_clock_jump)

    def now(self):
        """Return the time in ns (or None before a clock), after running every tick due."""
        now = self.time_base.now()
        self.run(self.time_base.due(now))
        return now

    def configure(self, config):
        """Take a new dt or speed_factor (a new timer when the period changed)."""
        if not self.time_base.external:
            self.time_base.configure(config)
            self._replace_timer()

    def give_time(self, t_ns):
        """Take the time from the caller from now on: our timers go."""
        if not self.time_base.external:
            for timer in (self._timer, self._step_timer):
                if timer is not None:
                    self._node.destroy_timer(timer)
            self._timer = self._step_timer = None
            self.time_base = ExternalTime(t_ns)
            self._world.time_source(None, pausable=False)
        self.time_base.t_ns = t_ns

    def changed(self):
        """Robots came or went: count the answers of the next tick again."""
        self._expected = None

    def run(self, ticks):
        """Run ticks [(t_ns, stepped)]: the world, then every robot's outputs, then the step."""
        world = self._world
        for t_ns, stepped in ticks:
            tick = world.tick(t_ns)
            for group, events in tick.events:
                self._report(events, group)
            self._expected = None
            self._publish(tick)
            if stepped:
                self.count += 1
                if world.stepping is not None:
                    world.count_step()
                    if world.stepping is None:  # that was the last step
                        self.stepping_ended()

    def stepping_ended(self):
        """End the stepping (done or cancelled): unless playing, the time stands again."""
        self._drop_step_timer()
        if self._world.state != SimState.PLAYING:
            self.time_base.pause(self._world.time_ns)

    def apply_time_action(self, action):
        """Do what a World reply asks of the time base."""
        if action is Time.PAUSE:
            self.time_base.pause(self._world.time_ns)
        elif action is Time.RESUME:
            self.run(self.time_base.resume())
        elif action is Time.RESTART:
            self.run(self.time_base.restart())
        elif self.time_base.answers_step(self._command_publishers()):  # STEP: answers step it
            self.run(self.time_base.resume())
        else:  # STEP with nobody to answer: one tick per executor wake
            self._step_timer = self._node.create_timer(0.0, self._on_step_timer)

    def answered(self, stamp_ns):
        """In lock-step, count a command as an answer of the tick (see sim_clock)."""
        if self._node.config.lockstep and not self.time_base.external:
            if self._expected is None:  # counted once a tick: a fleet has many subscriptions
                self._expected = self._command_publishers()
            ticks, events = self.time_base.answer(stamp_ns, self._expected)
            if events:
                self._report(events)
            self.run(ticks)

    def _command_publishers(self):
        return sum(sub.get_publisher_count() for sub in self._commands())

    def _replace_timer(self):
        period = self.time_base.period
        if self._timer is not None and self._timer.timer_period_ns == ns(period):
            return
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        self._timer = self._node.create_timer(period, self._on_timer,
                                              clock=self.time_base.timer_clock)

    def _drop_step_timer(self):
        if self._step_timer is not None:
            self._node.destroy_timer(self._step_timer)
            self._step_timer = None

    def _on_timer(self):
        ticks, events = self.time_base.on_timer(self._timer.time_until_next_call)
        if events:
            self._report(events)
        self.run(ticks)

    def _on_step_timer(self):
        if self._world.stepping is not None:
            self.run(self.time_base.step())

    def _on_clock_jump(self, jump):
        now = self.time_base.now()
        if now is not None:
            for group, events in self._world.advance(now):
                self._report(events, group)
        self.time_base.on_clock_jump()
        if self._timer is not None:
            self._timer.reset()
