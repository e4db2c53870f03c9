"""The simulator's own clock: the stepping rules of SimulatedClock, in integer nanoseconds."""

from helpers import kinds
from mobile_robot_kinematics.core.events import ClockEvent
from mobile_robot_kinematics.core.sim_clock import SimulatedClock

S = 1_000_000_000
MS = 1_000_000
START = 100 * S


def test_free_running_steps_every_wall_tick():
    """Without lock-step each wall tick steps by dt; answers change nothing."""
    clock = SimulatedClock(START, 20 * MS)
    assert clock.wall_tick(0) == (True, [])
    assert clock.step(0) == START + 20 * MS
    assert clock.answer(None, 1) == (False, [])


def test_lockstep_stands_at_the_start_until_the_first_answer():
    """No timeout before the first answer: the run starts when its controller does."""
    clock = SimulatedClock(START, 20 * MS, lockstep=True, timeout_ns=S)
    for wall in (0, 5 * S, 60 * S):
        step, events = clock.wall_tick(wall)
        assert not step and kinds(events) == [ClockEvent.WAITING]
    assert clock.time_ns == START
    assert clock.answer(START, 1) == (True, [])


def test_lockstep_waits_for_every_controller_and_the_right_stamp():
    """Two publishers: two answers step it; a stamp of another tick is not an answer."""
    clock = SimulatedClock(START, 20 * MS, lockstep=True, timeout_ns=S)
    assert clock.answer(START - 20 * MS, 2) == (False, [])  # an old tick's stamp
    assert clock.answer(START, 2) == (False, [])
    assert clock.answer(None, 2) == (True, [])
    clock.step(10 * MS)
    assert clock.wall_tick(10 * MS + S - 1) == (False, [])


def test_a_first_answer_short_of_all_waits_and_times_out_from_then():
    """One of two controllers answers first: no step yet, and the timeout counts from then."""
    clock = SimulatedClock(0, 10, lockstep=True, timeout_ns=100)
    assert clock.answer(0, 2) == (False, [])
    assert clock.started and clock.wall_tick(1_000) == (False, [])  # the wait starts here
    assert clock.wall_tick(1_099) == (False, [])
    step, events = clock.wall_tick(1_100)
    assert step and [e.kind for e in events] == [ClockEvent.TIMED_OUT]


def test_lockstep_times_out_once_runs_free_and_resumes():
    """No answer within the timeout: one event, free-running, then lock-step again."""
    clock = SimulatedClock(START, 20 * MS, lockstep=True, timeout_ns=S)
    clock.answer(START, 1)
    clock.step(0)
    step, events = clock.wall_tick(S)
    assert step and kinds(events) == [ClockEvent.TIMED_OUT] and events[0].value == 1.0
    clock.step(S)
    for k in range(1, 5):
        assert clock.wall_tick(S + k * MS) == (True, [])  # no new timeout per tick
        clock.step(S + k * MS)
    step, events = clock.answer(clock.time_ns, 1)
    assert step and kinds(events) == [ClockEvent.RESUMED]
    clock.step(2 * S)
    assert clock.wall_tick(2 * S + 1) == (False, [])
