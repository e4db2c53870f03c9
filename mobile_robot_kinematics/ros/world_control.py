"""
The simulator's world at run time: entities spawned and deleted, pause, step, reset.

A mixin of ``SimulatorNode``, in the terms of the ROS 2 simulation standard
(simulation_interfaces): ``simulation_services`` turns its requests and answers into the
standard's messages. Every method returns (result, message): result names the standard's code
('OK', 'NOT_FOUND', 'NAME_NOT_UNIQUE', ...), message says why when it is not 'OK'.

Time while paused: with publish_clock the clock stands (no ticks; an answer that would step
it is kept and steps when time runs again); on the node clock the simulator's time base stands
(its time is the node clock minus every paused span), so paused wall time is never integrated.
"""

from dataclasses import replace
import math

from mobile_robot_kinematics.core.kinematics import body_to_world_cs
from mobile_robot_kinematics.ros import spawning
from mobile_robot_kinematics.ros.conversions import xyzw_yaw

STOPPED, PLAYING, PAUSED, QUITTING, NO_WORLD, LOADING_WORLD = range(6)
STATE_NAMES = ('STOPPED', 'PLAYING', 'PAUSED', 'QUITTING', 'NO_WORLD', 'LOADING_WORLD')
SCOPE_TIME, SCOPE_STATE, SCOPE_SPAWNED, SCOPE_ALL = 1, 2, 4, 255
WORLD_FRAMES = ('', 'world')
QUATERNION_TOLERANCE = 1e-3  # |q| may differ from 1 by this much (hand-written quaternions)


class Stepping:
    """A request to run ``steps`` ticks while paused: progress and end reported to callbacks."""

    def __init__(self, steps, on_progress, on_done):
        """Run ``steps`` ticks; on_progress(completed, remaining) each; on_done(canceled)."""
        self.left, self.completed = steps, 0
        self.on_progress, self.on_done = on_progress, on_done


def yaw_of(q):
    """Return the yaw of quaternion q (x, y, z, w), or None when q is not finite and unit."""
    norm = math.sqrt(sum(c * c for c in q))
    if not math.isfinite(norm) or abs(norm - 1.0) > QUATERNION_TOLERANCE:
        return None
    return xyzw_yaw(*q)


class WorldControl:
    """Spawn, delete, entity state, pause, step and reset of a SimulatorNode."""

    def _init_world_control(self):
        self.sim_state = PLAYING  # so that ``ros2 run`` moves at once (the standard: STOPPED)
        self.quit_requested = False
        self._frozen_ns, self._offset_ns = None, 0
        self._stepping = self._step_timer = None
        from mobile_robot_kinematics.ros.simulation_services import SimulationServices
        self._world_services = (SimulationServices.create(self)
                                if self.config.simulation_services else None)

    # Entities ---------------------------------------------------------------------------------

    def _frame_ok(self, frame):
        """Return True for a frame the world knows: '', 'world' or a robot's odom frame."""
        if frame in WORLD_FRAMES:
            return True
        return any(frame == frames[0] for group in self.groups for frames in group.outputs.frames)

    def _pose_of(self, position, orientation, frame):
        """Return (eta, None) of a pose in the world, or (None, why it is refused)."""
        if not self._frame_ok(frame):
            return None, (f"unknown frame {frame[:100]!r}: poses are in 'world' (or ''), the "
                          "common frame of every robot's odom")
        psi = yaw_of(orientation)
        if psi is None:
            return None, f'orientation {list(orientation)} is not a unit quaternion'
        if not all(math.isfinite(c) for c in position):
            return None, f'position {list(position)} is not finite'
        return (position[0], position[1], psi), None

    def _group_for(self, overrides):
        """Return the group whose configuration these per-robot values give, or None."""
        config = replace(self.config, **overrides)
        key = [getattr(config, name) for name in spawning.PER_ROBOT]
        for group in self.groups:
            if [getattr(group.config, name) for name in spawning.PER_ROBOT] == key:
                return group, config
        return None, config

    def _unique_name(self, wanted):
        base, k = wanted or 'robot', 0
        while f'{base}_{k}' in self.entities:
            k += 1
        return f'{base}_{k}'

    def spawn(self, name, allow_renaming, uri, resource_string, namespace, position,
              orientation, frame):
        """Spawn a robot; return (result, message, its name)."""
        try:
            resource_name, overrides = spawning.parse_resource(uri, resource_string)
        except spawning.SpawnError as error:
            return error.code, str(error), ''
        name = name or resource_name
        if not name and not allow_renaming:
            return 'NAME_INVALID', 'name is empty and allow_renaming is false', ''
        if name and spawning.check_name(name):
            return 'NAME_INVALID', spawning.check_name(name), ''
        if not name or name in self.entities:
            if not allow_renaming:
                return 'NAME_NOT_UNIQUE', f'an entity is already called {name!r}', ''
            name = self._unique_name(name)
        scope = (namespace or name).strip('/')
        why = spawning.check_namespace(namespace) if namespace else None
        taken = [robot.name for robot in self.entities.values() if robot.scope == scope]
        if why or taken:
            return 'NAMESPACE_INVALID', why or (f'namespace {scope!r} is the namespace of '
                                                f'{taken[0]!r}'), ''
        eta, why = self._pose_of(position, orientation, frame)
        if why:
            return 'INVALID_POSE', 'initial_pose: ' + why, ''
        group, config = self._group_for(overrides)
        now = self._time()
        if group is None:
            try:
                config.plant_config()
            except ValueError as error:
                return 'RESOURCE_PARSE_ERROR', str(error), ''
            from mobile_robot_kinematics.ros.simulator_node import Group
            group = Group(self, config, overrides, [scope], [eta], [name])
            self.groups.append(group)
            if now is not None:
                group.plant.advance(now)  # its time starts now
            row = 0
        else:
            row = group.plant.add(eta)
            group.outputs.add(scope)
            group.labels.append(name)
        robot = self._attach(group, name, scope, row, True, list(eta))
        self._expected = None
        self._publish(robot)
        return 'OK', '', name

    def delete(self, name):
        """Delete a robot: its topics go, its TF stops, it leaves every list."""
        robot = self.entities.pop(name, None)
        if robot is None:
            return 'NOT_FOUND', f'no entity {name[:100]!r}'
        for subscription in robot.subscriptions:
            if subscription in self._command_subs:
                self._command_subs.remove(subscription)
            self.destroy_subscription(subscription)
        group, row = robot.group, robot.row
        group.outputs.remove(row)
        group.plant.remove(row)
        group.robots.pop(row)
        group.labels.pop(row)
        for later in group.robots[row:]:
            later.row -= 1
        if not group.robots and group is not self._base:
            self.groups.remove(group)
        if robot is self._first and self._base.robots:
            self._first = self._base.robots[0]
        self._expected = None
        return 'OK', ''

    def find(self, name):
        """Return the robot called name, or None."""
        return self.entities.get(name)

    def entity_state(self, robot):
        """Return (stamp ns, eta, world twist (vx, vy, r)): the ground truth."""
        plant, row = robot.group.plant, robot.row
        x, y, psi = plant.pose(row)
        return plant.time_ns or 0, (x, y, psi), body_to_world_cs(
            math.cos(psi), math.sin(psi), *plant.twist(row))

    def set_entity_state(self, robot, position, orientation, frame, twist):
        """Teleport a robot and hold ``twist`` (world frame) as its command; (result, message)."""
        eta, why = self._pose_of(position, orientation, frame)
        if why:
            return 'INVALID_POSE', why
        if not all(math.isfinite(c) for c in twist):
            return 'OPERATION_FAILED', f'twist {list(twist)} is not finite'
        group, row, now = robot.group, robot.row, self._time()
        self._report(group.plant.set_pose(row, eta, now), group)
        # zeta = J^T(psi) twist: J(-psi) applied to the world velocity
        zeta = body_to_world_cs(math.cos(eta[2]), -math.sin(eta[2]), *twist)
        self._report(group.plant.command(row, zeta, now), group)
        self._publish(robot)
        return 'OK', ('pose set; the twist is held as the command (until cmd_timeout); '
                      'acceleration is ignored (a kinematic model)')

    # Simulation state -------------------------------------------------------------------------

    def _may_tick(self):
        """Return True when time may run: playing, or stepping while paused."""
        return self.sim_state == PLAYING or (self._stepping is not None
                                             and self._stepping.left > 0)

    def _own_time(self):
        """Return True when the simulator's time is its own (not given by the test kit)."""
        return self._external_ns is None

    def _freeze(self):
        """Stop the time base at the latest time the robots were given (no tick owed)."""
        if self._driver is None and self._frozen_ns is None:
            now = self._time()
            latest = [g.plant.time_ns for g in self.groups if g.plant.time_ns is not None]
            self._frozen_ns = max(latest) if latest else (now or 0)
            self._next_tick = None

    def _run(self):
        """Let time run again after a pause (the time base continues where it stood)."""
        if self._driver is not None:
            self._driver.resume()
        elif self._frozen_ns is not None:
            self._offset_ns = self.get_clock().now().nanoseconds - self._frozen_ns
            self._next_tick = self._frozen_ns + self._dt_ns  # the grid goes on from there
            self._frozen_ns = None

    def set_state(self, state):
        """Go to simulation ``state`` (the standard's numbers); return (result, message)."""
        if state not in (STOPPED, PLAYING, PAUSED, QUITTING):
            if state in (NO_WORLD, LOADING_WORLD):
                return 'FEATURE_UNSUPPORTED', (f'{STATE_NAMES[state]}: this simulator has one '
                                               'world and never unloads it')
            return 'OPERATION_FAILED', (f'unknown state {state} (one of 0 STOPPED, 1 PLAYING, '
                                        '2 PAUSED, 3 QUITTING)')
        if state == self.sim_state:
            return 'ALREADY_IN_TARGET_STATE', f'already {STATE_NAMES[state]}'
        if not self._own_time() and state != QUITTING:
            return 'STATE_TRANSITION_ERROR', 'the test kit gives this simulator its time'
        if state != PAUSED:
            self._end_stepping(canceled=True)
        if state == PLAYING:
            self.sim_state = PLAYING
            self._run()
            return 'OK', ''
        self._freeze()
        previous, self.sim_state = self.sim_state, state
        if state == STOPPED:
            self.reset(SCOPE_ALL)
        if state == QUITTING:
            self.quit_requested = True
        return 'OK', f'from {STATE_NAMES[previous]}'

    # Stepping ---------------------------------------------------------------------------------

    def step(self, steps, on_progress=None, on_done=None):
        """Run ``steps`` ticks while paused, without blocking; (result, message) of the start."""
        if self.sim_state not in (PAUSED, STOPPED):
            return 'OPERATION_FAILED', (f'the simulation is {STATE_NAMES[self.sim_state]}: '
                                        'steps are taken only while paused')
        if steps < 1:
            return 'OPERATION_FAILED', f'steps must be at least 1 (got {steps})'
        if self._stepping is not None:
            return 'OPERATION_FAILED', 'already stepping (one step request at a time)'
        if not self._own_time():
            return 'OPERATION_FAILED', 'the test kit gives this simulator its time'
        self.sim_state = PAUSED
        self._stepping = Stepping(steps, on_progress or (lambda done, left: None),
                                  on_done or (lambda canceled: None))
        if self._driver is not None:
            self._driver.resume()
        if not self._answers_step():
            self._step_timer = self.create_timer(0.0, self._on_step_timer)
        return 'OK', ''

    def _answers_step(self):
        """
        Return True when the controllers' answers step the clock while stepping (lock-step).

        As when playing: once a controller answered, or while one that could is on cmd_vel
        (the start is published until it answers). With nobody to answer, steps run at once.
        """
        if self._driver is None or not self.config.lockstep:
            return False
        return self._driver.started or any(sub.get_publisher_count()
                                           for sub in self._command_subs)

    def cancel_steps(self):
        """Stop stepping after the tick in progress."""
        self._end_stepping(canceled=True)

    def _on_step_timer(self):
        if self._stepping is None:
            return
        if self._driver is not None:
            self._driver.step_now()
        else:
            self._frozen_ns += self._dt_ns
            self._on_clock_tick(self._frozen_ns, True)

    def _drop_step_timer(self):
        if self._step_timer is not None:
            self.destroy_timer(self._step_timer)
            self._step_timer = None

    def _stepped(self):
        """Count a tick run while stepping; end the stepping after the last."""
        stepping = self._stepping
        stepping.left -= 1
        stepping.completed += 1
        stepping.on_progress(stepping.completed, stepping.left)
        if stepping.left <= 0:
            self._end_stepping(canceled=False)

    def _end_stepping(self, canceled):
        stepping, self._stepping = self._stepping, None
        self._drop_step_timer()
        if stepping is not None:
            stepping.on_done(canceled)

    # Reset ------------------------------------------------------------------------------------

    def reset_state(self, now):
        """Every robot to its start pose, stopped, drift and covariance cleared."""
        for group in self.groups:
            group.plant.reset(now)

    def _relaunch(self):
        """Bring back the launched robots that were deleted (at the end of the base rows)."""
        base = self._base
        for name, scope, start in self._launched:
            if name not in self.entities:
                row = base.plant.add(start)
                base.outputs.add(scope)
                base.labels.append(scope)
                self._attach(base, name, scope, row, False, list(start))
        self._first = base.robots[0]  # the robot a bare _on_cmd_vel(data) drives
        self._expected = None

    def reset(self, scope):
        """Reset the scopes of the bit field ``scope`` (0 = all); return (result, message)."""
        scope = scope or SCOPE_ALL
        known = SCOPE_TIME | SCOPE_STATE | SCOPE_SPAWNED
        if scope != SCOPE_ALL and scope & ~known:
            return 'FEATURE_UNSUPPORTED', f'unknown scope bits in {scope}'
        time_too = bool(scope & SCOPE_TIME)
        if time_too and (self._driver is None or not self._own_time()):
            if scope == SCOPE_TIME:
                return 'FEATURE_UNSUPPORTED', ('SCOPE_TIME: the time is the node clock '
                                               '(publish_clock is false)')
            time_too = False
        self._end_stepping(canceled=True)
        if scope & SCOPE_SPAWNED:
            for robot in [r for r in self.entities.values() if r.spawned]:
                self.delete(robot.name)
        if scope == SCOPE_ALL:  # as if launched again: a deleted robot of the launch is back
            self._relaunch()
        start = int(round(self.config.clock_start * 1e9)) if time_too else None
        if scope & SCOPE_STATE:
            self.reset_state(start if time_too else self._time())
        elif time_too:
            for group in self.groups:
                group.plant.rebase(start)
        if time_too:
            self._driver.restart()  # publishes the start tick
        else:
            self._publish()
        note = '' if time_too or not scope & SCOPE_TIME else 'time not reset: the node clock'
        return 'OK', note
