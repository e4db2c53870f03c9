"""A client of the simulator's simulation_interfaces services, for the tests of any folder."""

import math

from helpers import spin_until
from mobile_robot_kinematics.core.resources import URI_PREFIX
from simulation_interfaces import msg as sim_msg, srv as sim_srv

R = sim_msg.Result
STATE = sim_msg.SimulationState


class Client:
    """The simulator's services from a probe node, one client each, answers awaited."""

    def __init__(self, probe, executor, prefix='/simulator/'):
        """Make clients on ``probe`` (spun by ``executor``) for the services under prefix."""
        self.probe, self.executor, self.prefix, self._clients = probe, executor, prefix, {}

    def future(self, service, srv_type, **fields):
        """Send a request; return its future."""
        client = self._clients.get(service)
        if client is None:
            client = self._clients[service] = self.probe.create_client(
                srv_type, self.prefix + service)
            assert client.wait_for_service(timeout_sec=20.0), f'{service} never appeared'
        return client.call_async(srv_type.Request(**fields))

    def wait(self, future, timeout=20.0):
        """Spin until the future is done; return its result."""
        assert spin_until(self.executor, future.done, timeout=timeout), 'no answer'
        return future.result()

    def __call__(self, service, srv_type, **fields):
        """Call and return the response."""
        return self.wait(self.future(service, srv_type, **fields))

    def spawn(self, name='', uri=URI_PREFIX + 'differential', resource='', namespace='',
              pose=(0.0, 0.0, 0.0), frame='', renaming=False, quaternion=None):
        """Spawn one robot; return the response."""
        return self('spawn_entity', sim_srv.SpawnEntity, **spawn_fields(
            name, uri, resource, namespace, pose, frame, renaming, quaternion))

    def entities(self, pattern=''):
        """Return the names of the entities matching pattern."""
        response = self('get_entities', sim_srv.GetEntities,
                        filters=sim_msg.EntityFilters(filter=pattern))
        assert response.result.result == R.RESULT_OK, response.result.error_message
        return list(response.entities)

    def state(self):
        """Return the simulation state."""
        return self('get_simulation_state', sim_srv.GetSimulationState).state.state

    def set_state(self, state):
        """Set the simulation state; return the result."""
        return self('set_simulation_state', sim_srv.SetSimulationState,
                    state=STATE(state=state)).result

    def step(self, steps):
        """Step; return the result."""
        return self('step_simulation', sim_srv.StepSimulation, steps=steps).result

    def entity_state(self, name):
        """Return the response of get_entity_state."""
        return self('get_entity_state', sim_srv.GetEntityState, entity=name)


def spawn_fields(name='', uri=URI_PREFIX + 'differential', resource='', namespace='',
                 pose=(0.0, 0.0, 0.0), frame='', renaming=False, quaternion=None):
    """Return the fields of a SpawnEntity request."""
    from geometry_msgs.msg import PoseStamped
    stamped = PoseStamped()
    stamped.header.frame_id = frame
    stamped.pose.position.x, stamped.pose.position.y = pose[0], pose[1]
    q = quaternion or (0.0, 0.0, math.sin(pose[2] / 2), math.cos(pose[2] / 2))
    o = stamped.pose.orientation
    o.x, o.y, o.z, o.w = q
    return {'name': name, 'allow_renaming': renaming, 'uri': uri, 'resource_string': resource,
            'entity_namespace': namespace, 'initial_pose': stamped}


def spawn_msg(*args, **kwargs):
    """Return a SpawnEntity message (SpawnEntities' request item)."""
    fields = spawn_fields(*args, **kwargs)
    resource = sim_msg.Resource(uri=fields.pop('uri'), resource_string=fields.pop(
        'resource_string'))
    return sim_msg.SpawnEntity(entity_resource=resource, **fields)
