"""
The simulator's services and action of the ROS 2 simulation standard (simulation_interfaces).

Under the node, as Gazebo's are under its own: ``/simulator/spawn_entity``, ...,
``/simulator/simulate_steps``. Each callback turns the request into a call of the core
``World`` (through the SimulatorNode's method of that request, which adds the ROS I/O and the
time) and its ``Reply`` into the standard's ``Result``, and does nothing else.
``step_simulation`` answers when its ticks are done without blocking the node: its response is
sent later (``DeferredResponse``), as rclcpp's deferred service responses are; so does
``load_world``, whose map is read in a thread (``world_loading``). No exception escapes a callback
(``callbacks.guarded_service``).
"""

import os
import re

from mobile_robot_kinematics.core import maps, resources
from mobile_robot_kinematics.resources import load_prepared, package_worlds, resolve, world_files
from mobile_robot_kinematics.ros.callbacks import DeferredResponse, describe, guarded_service
from mobile_robot_kinematics.ros.conversions import ns_to_stamp, yaw_to_quaternion
from mobile_robot_kinematics.ros.world_loading import BackgroundLoad

try:
    from simulation_interfaces import action as sim_action, msg as sim_msg, srv as sim_srv
except ImportError:
    sim_msg = None

SERVICES = ('get_simulator_features', 'spawn_entity', 'spawn_entities', 'delete_entity',
            'get_entities', 'get_entity_state', 'get_entities_states', 'set_entity_state',
            'get_entity_info', 'get_spawnables', 'get_simulation_state', 'set_simulation_state',
            'step_simulation', 'reset_simulation', 'get_available_worlds', 'get_current_world',
            'load_world', 'unload_world')
FEATURES = ('SPAWNING', 'DELETING', 'ENTITY_CATEGORIES', 'SPAWNING_RESOURCE_STRING',
            'ENTITY_STATE_GETTING', 'ENTITY_STATE_SETTING', 'ENTITY_INFO_GETTING', 'SPAWNABLES',
            'SIMULATION_RESET', 'SIMULATION_RESET_TIME', 'SIMULATION_RESET_STATE',
            'SIMULATION_RESET_SPAWNED', 'SIMULATION_STATE_GETTING', 'SIMULATION_STATE_SETTING',
            'SIMULATION_STATE_PAUSE', 'STEP_SIMULATION_SINGLE', 'STEP_SIMULATION_MULTIPLE',
            'STEP_SIMULATION_ACTION', 'SPAWNING_ENTITIES', 'WORLD_LOADING',
            'WORLD_RESOURCE_STRING', 'WORLD_UNLOADING', 'WORLD_INFO_GETTING', 'AVAILABLE_WORLDS')
MAX_SOURCES = 16  # additional_sources searched by one request


def _result(result, code, message='', holder=None):
    """Fill a Result from a ``world.Code`` or its name: Result's number, or holder's."""
    code = getattr(code, 'value', code)
    value = getattr(sim_msg.Result, 'RESULT_' + code, None)
    if value is None:
        value = getattr(getattr(holder, 'Response', holder), code)
    result.result = value
    result.error_message = message
    return result


def _position(pose):
    return (pose.position.x, pose.position.y, pose.position.z)


def _orientation(pose):
    q = pose.orientation
    return (q.x, q.y, q.z, q.w)


class SimulationServices:
    """The services and the action of a SimulatorNode."""

    @classmethod
    def create(cls, node):
        """Return the services of ``node``, or None when simulation_interfaces is missing."""
        if sim_msg is None:
            node.get_logger().info('simulation_interfaces is not installed: the world-control '
                                   'services (spawn, pause, step, ...) are off')
            return None
        return cls(node)

    def __init__(self, node):
        """Create every service and the action under the node (~/)."""
        self._node, self._world = node, node.world
        self._loads = BackgroundLoad(node)
        for name in SERVICES:
            srv_type = getattr(sim_srv, ''.join(p.title() for p in name.split('_')))
            guarded_service(node, srv_type, '~/' + name, getattr(self, '_on_' + name))
        from rclpy.action import ActionServer, CancelResponse
        self._cancel = CancelResponse.ACCEPT
        self._action = ActionServer(node, sim_action.SimulateSteps, '~/simulate_steps',
                                    execute_callback=self._on_simulate_steps,
                                    cancel_callback=self._on_cancel)

    # Features, spawnables ---------------------------------------------------------------------

    def _on_get_simulator_features(self, request, response):
        features = [f for f in FEATURES if f != 'SIMULATION_RESET_TIME'
                    or self._world.start_ns is not None]
        response.features.features = [getattr(sim_msg.SimulatorFeatures, f) for f in features]
        response.features.spawn_formats = list(resources.SPAWN_FORMATS)
        response.features.custom_info = (
            'mobile_robot_kinematics: kinematic robots (eta_dot = J(psi) zeta); spawn a '
            f'{resources.URI_PREFIX}<drive> uri, or a YAML map of per-robot parameters ('
            + ', '.join(resources.PER_ROBOT) + ') or a URDF of robot_description as '
            'resource_string')
        return response

    def _on_get_spawnables(self, request, response):
        for uri, description in resources.spawnables():
            response.spawnables.append(sim_msg.Spawnable(uri=uri, description=description))
        unknown = list(request.sources)
        _result(response.result, 'OK', ('sources not searched (only built-in drives): '
                                        + ', '.join(unknown)) if unknown else '')
        return response

    # Worlds -----------------------------------------------------------------------------------

    def _world_resource(self, grid, holder=None):
        holder = holder or sim_msg.WorldResource()
        holder.name = grid.name
        holder.world_resource.uri = grid.uri
        holder.world_resource.resource_string = grid.resource_string
        holder.description = (f'occupancy grid {grid.width} x {grid.height} cells of '
                              f'{grid.resolution:g} m, origin {list(grid.origin)}')
        return holder

    def _on_get_available_worlds(self, request, response):
        if request.filter.tags:
            _result(response.result, 'FEATURE_UNSUPPORTED', 'worlds have no tags (WORLD_TAGS '
                    'is not a feature of this simulator)')
            return response
        sources = list(request.additional_sources)
        if len(sources) > MAX_SOURCES:
            _result(response.result, 'OPERATION_FAILED', f'{len(sources)} additional_sources: '
                    f'at most {MAX_SOURCES} are searched in one request')
            return response
        folders, failed, cut = [], [], []
        default = package_worlds()
        if default is not None:
            folders.append(default)
        for source in sources:
            try:
                folder = resolve(source)
            except maps.MapError:
                folder = source
            if os.path.isdir(folder):
                folders.append(folder)
            else:
                failed.append(maps.shown_path(folder))
        if failed and not request.continue_on_error:
            _result(response.result, 'NOT_FOUND', 'not a folder: ' + ', '.join(failed))
            return response
        for folder in folders:
            found, skipped = world_files(folder)
            cut += skipped
            for name, path in found:
                world = sim_msg.WorldResource(name=name, description=f'map {path}')
                world.world_resource.uri = path
                response.worlds.append(world)
        notes = (['skipped (not folders): ' + ', '.join(failed)] if failed else []) + cut
        _result(response.result, 'OK', '; '.join(notes))
        return response

    def _on_get_current_world(self, request, response):
        grid = self._world.grid
        if grid is None:
            _result(response.result, 'NO_WORLD_LOADED', 'no world is loaded: the endless plane',
                    sim_srv.GetCurrentWorld)
            return response
        self._world_resource(grid, response.world)
        _result(response.result, 'OK')
        return response

    def _on_load_world(self, request, response):
        if self._loads.busy:
            _result(response.result, 'OPERATION_FAILED', f'a world is loading '
                    f'({self._loads.what}): load_world takes one at a time; call again when '
                    'it has answered', sim_srv.LoadWorld)
            return response
        deferred = DeferredResponse()

        def done(grid, error):
            if error is None:
                try:
                    reply = self._node.load_world(grid)
                    _result(response.result, reply.code, reply.message, sim_srv.LoadWorld)
                    self._world_resource(grid, response.world)
                except Exception as late:  # noqa: B902 - on a timer: answered, never raised
                    error = late
            if isinstance(error, maps.MapError):
                _result(response.result, error.code, str(error), sim_srv.LoadWorld)
            elif error is not None:
                message = f'load_world: unexpected {describe(error)}'
                self._node.get_logger().error(message)
                _result(response.result, 'OPERATION_FAILED', message, sim_srv.LoadWorld)
            deferred.send(response)
        uri, text = request.uri, request.resource_string
        self._loads.start(maps.shown_path(uri) if uri else 'resource_string',
                          lambda: load_prepared(uri, text), done)
        return deferred

    def _on_unload_world(self, request, response):
        reply = self._node.unload_world()
        _result(response.result, reply.code, reply.message, sim_srv.UnloadWorld)
        return response

    # Spawn and delete -------------------------------------------------------------------------

    def _spawn(self, request, resource):
        pose = request.initial_pose
        reply = self._node.spawn_entity(
            request.name, _position(pose.pose), _orientation(pose.pose),
            frame=pose.header.frame_id, allow_renaming=request.allow_renaming, uri=resource.uri,
            resource_string=resource.resource_string, namespace=request.entity_namespace)
        return reply.code, reply.message, reply.entity.name if reply.ok else ''

    def _on_spawn_entity(self, request, response):
        code, message, response.entity_name = self._spawn(request, request)
        _result(response.result, code, message, sim_srv.SpawnEntity)
        return response

    def _on_spawn_entities(self, request, response):
        failed = 0
        for spawn in request.spawn_requests:
            code, message, name = self._spawn(spawn, spawn.entity_resource)
            result = sim_msg.SpawnResult(entity_name=name)
            _result(result.result, code, message, sim_msg.SpawnResult)
            response.results.append(result)
            failed += code.value != 'OK'
        response.result.result = (sim_msg.Result.RESULT_OK if not failed
                                  else sim_srv.SpawnEntities.Response.ENTITIES_SPAWN_FAILED)
        if failed:
            response.result.error_message = (f'{failed} of {len(request.spawn_requests)} '
                                             'spawn requests failed: see results')
        return response

    def _on_delete_entity(self, request, response):
        reply = self._node.delete_entity(request.entity)
        _result(response.result, reply.code, reply.message)
        return response

    # Entities ---------------------------------------------------------------------------------

    def _matching(self, filters, result):
        """Return the robots the filters select, or None (and result says why)."""
        if filters.tags.tags:
            _result(result, 'FEATURE_UNSUPPORTED', 'entity tags are not supported')
            return None
        if filters.bounds.type != sim_msg.Bounds.TYPE_EMPTY:
            _result(result, 'FEATURE_UNSUPPORTED', 'bounds filters are not supported')
            return None
        try:
            pattern = re.compile(filters.filter)
        except (re.error, RecursionError, OverflowError) as error:
            _result(result, 'OPERATION_FAILED', f'filter {filters.filter[:100]!r}: '
                    f'{str(error) or type(error).__name__}')
            return None
        robots = list(self._world.entities.values())
        categories = [c.category for c in filters.categories]
        if categories and sim_msg.EntityCategory.CATEGORY_ROBOT not in categories:
            robots = []
        _result(result, 'OK')
        return [robot for robot in robots if pattern.search(robot.name)]

    def _on_get_entities(self, request, response):
        robots = self._matching(request.filters, response.result)
        response.entities = [robot.name for robot in robots or ()]
        return response

    def _state(self, name):
        """Return (the Reply of the world's entity_state, the EntityState message or None)."""
        reply = self._world.entity_state(name)
        if not reply.ok:
            return reply, None
        stamp, (x, y, psi), (vx, vy, r) = reply.state
        state = sim_msg.EntityState()
        state.header.frame_id = 'world'
        state.header.stamp = ns_to_stamp(stamp)
        state.pose.position.x, state.pose.position.y = x, y
        state.pose.orientation = yaw_to_quaternion(psi)
        state.twist.linear.x, state.twist.linear.y, state.twist.angular.z = vx, vy, r
        return reply, state

    def _on_get_entities_states(self, request, response):
        robots = self._matching(request.filters, response.result) or ()
        response.entities = [robot.name for robot in robots]
        response.states = [self._state(robot.name)[1] for robot in robots]
        return response

    def _on_get_entity_state(self, request, response):
        reply, state = self._state(request.entity)
        if state is not None:
            response.state = state
        _result(response.result, reply.code, reply.message)
        return response

    def _on_set_entity_state(self, request, response):
        state = request.state
        twist = (state.twist.linear.x, state.twist.linear.y, state.twist.angular.z)
        reply = self._node.set_entity_state(request.entity, _position(state.pose),
                                            _orientation(state.pose),
                                            frame=state.header.frame_id, twist=twist)
        _result(response.result, reply.code, reply.message, sim_srv.SetEntityState)
        return response

    def _on_get_entity_info(self, request, response):
        found = self._world.entity_state(request.entity)  # its NOT_FOUND, or the entity
        robot = found.entity
        _result(response.result, found.code, found.message)
        if robot is not None:
            cfg, frames = robot.group.config, robot.frames
            response.info.category.category = sim_msg.EntityCategory.CATEGORY_ROBOT
            response.info.description = (
                f"drive {cfg.drive}; topics {robot.scope or '(the plain names)'} cmd_vel, "
                f'odom; frames {frames[0]} -> {frames[1]}'
                + ('; spawned' if robot.spawned else ''))
        return response

    # Simulation state, step, reset ------------------------------------------------------------

    def _on_get_simulation_state(self, request, response):
        response.state.state = int(self._world.state)
        _result(response.result, 'OK')
        return response

    def _on_set_simulation_state(self, request, response):
        reply = self._node.set_simulation_state(request.state.state)
        _result(response.result, reply.code, reply.message, sim_srv.SetSimulationState)
        return response

    def _on_step_simulation(self, request, response):
        deferred = DeferredResponse()

        def done(canceled):
            _result(response.result, 'OPERATION_FAILED' if canceled else 'OK',
                    'stepping ended early: the simulation state changed' if canceled else '')
            deferred.send(response)
        reply = self._node.step_simulation(request.steps, None, done)
        if not reply.ok:
            _result(response.result, reply.code, reply.message)
            return response
        return deferred

    def _on_reset_simulation(self, request, response):
        reply = self._node.reset_simulation(request.scope)
        _result(response.result, reply.code, reply.message)
        return response

    def _on_cancel(self, goal_handle):
        self._node.cancel_steps()
        return self._cancel

    async def _on_simulate_steps(self, goal_handle):
        from rclpy.task import Future
        action = sim_action.SimulateSteps
        result, finished = action.Result(), Future()

        def progress(completed, remaining):
            goal_handle.publish_feedback(action.Feedback(completed_steps=completed,
                                                         remaining_steps=remaining))
        try:
            reply = self._node.step_simulation(goal_handle.request.steps, progress,
                                               lambda canceled: finished.set_result(canceled))
        except Exception as error:  # noqa: B902 - any goal may be hostile: abort it, go on
            message = f'simulate_steps: unexpected {describe(error)}'
            self._node.get_logger().error(message, throttle_duration_sec=1.0)
            _result(result.result, 'OPERATION_FAILED', message)
            goal_handle.abort()
            return result
        if not reply.ok:
            _result(result.result, reply.code, reply.message)
            goal_handle.abort()
            return result
        canceled = await finished
        if canceled and goal_handle.is_cancel_requested:
            _result(result.result, 'OK', 'canceled')
            goal_handle.canceled()
        elif canceled:
            _result(result.result, 'OPERATION_FAILED',
                    'stepping ended early: the simulation state changed')
            goal_handle.abort()
        else:
            _result(result.result, 'OK')
            goal_handle.succeed()
        return result
