"""
Benchmark 9: the simulation standard's services (world control) beside their floors.

9a: spawning one robot (the wall time from the request to its first odometry at a subscriber
that waited for it) and deleting it, beside the floor of a service round trip (an empty
get_simulation_state) on the same executor, alternately. 9b: a StepSimulation of 1000 ticks
(alone, and with a lock-step controller answering every tick) beside 1000 ticks of the same
lock-step loop played, alternately. All in one process on the EventsExecutor.
"""

import statistics
import time

from common import table

TICKS = 1000


class World:
    """A simulator (and optionally a lock-step controller) and a client node on one executor."""

    def __init__(self, namespace, controller=False, **params):
        """Make the nodes on a private context."""
        import rclpy
        from mobile_robot_kinematics.ros.controller_node import ControllerNode
        from mobile_robot_kinematics.ros.node_main import make_executor
        from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
        from rclpy.context import Context
        from rclpy.parameter import Parameter
        self.context = Context()
        rclpy.init(context=self.context)
        self.sim = SimulatorNode(context=self.context, namespace=namespace, parameter_overrides=[
            Parameter(k, value=v) for k, v in params.items()])
        self.nodes = [self.sim]
        if controller:
            self.nodes.append(ControllerNode(
                context=self.context, namespace=namespace, parameter_overrides=[
                    Parameter('dt', value=params['dt']), Parameter('use_sim_time', value=True),
                    Parameter('trigger', value='odometry'), Parameter('loop', value=True),
                    Parameter('start_delay', value=0.0)]))
        self.client = rclpy.create_node('bench_client', namespace=namespace,
                                        context=self.context)
        self.nodes.append(self.client)
        self.executor = make_executor('events', context=self.context)
        for node in self.nodes:
            self.executor.add_node(node)
        self._clients = {}
        self.prefix = namespace + '/simulator/'

    def spin_until(self, done, timeout=60.0):
        """Spin until done(); raise after timeout."""
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise RuntimeError(f'benchmark step never finished: {done}')
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, service, srv_type, **fields):
        """Call a service of the simulator and wait for its answer."""
        client = self._clients.get(service)
        if client is None:
            client = self._clients[service] = self.client.create_client(
                srv_type, self.prefix + service)
            if not client.wait_for_service(timeout_sec=20.0):
                raise RuntimeError(f'{service} never appeared')
        future = client.call_async(srv_type.Request(**fields))
        self.spin_until(future.done)
        return future.result()

    def close(self):
        """Destroy the nodes and the context."""
        self.executor.shutdown()
        for node in self.nodes:
            node.destroy_node()
        self.context.try_shutdown()


def spawn_rows(repeats=20):
    """Spawn to first odometry and delete of one robot, beside a service round trip."""
    from nav_msgs.msg import Odometry
    from simulation_interfaces import srv
    world = World('/bench_spawn', dt=0.02)
    try:
        world.call('get_simulation_state', srv.GetSimulationState)
        spawn, delete, floor = [], [], []
        for k in range(repeats):
            name = f'spawned_{k}'
            got = []
            subscription = world.client.create_subscription(
                Odometry, f'/bench_spawn/{name}/odom', got.append, 10)
            start = time.perf_counter()
            world.call('spawn_entity', srv.SpawnEntity, name=name,
                       uri='model://mobile_robot_kinematics/differential')
            world.spin_until(lambda: got)
            spawn.append(time.perf_counter() - start)
            start = time.perf_counter()
            world.call('get_simulation_state', srv.GetSimulationState)
            floor.append(time.perf_counter() - start)
            start = time.perf_counter()
            world.call('delete_entity', srv.DeleteEntity, entity=name)
            delete.append(time.perf_counter() - start)
            world.client.destroy_subscription(subscription)
    finally:
        world.close()
    spawn, delete, floor = (statistics.median(v) for v in (spawn, delete, floor))
    return table(['operation (one robot, EventsExecutor)', 'median wall time [ms]',
                  'beside the floor'],
                 [['spawn_entity to its first odometry at a subscriber', f'{1e3 * spawn:.2f}',
                   f'**{spawn / floor:.1f}x**'],
                  ['delete_entity (answered)', f'{1e3 * delete:.2f}', f'{delete / floor:.1f}x'],
                  ['floor: get_simulation_state round trip', f'{1e3 * floor:.2f}', '1x']])


def _stepped(world):
    from simulation_interfaces import srv
    start = time.perf_counter()
    world.call('step_simulation', srv.StepSimulation, steps=TICKS)
    return time.perf_counter() - start


def _played(world):
    from simulation_interfaces import msg, srv
    ticks = world.sim.ticks
    start = time.perf_counter()
    world.call('set_simulation_state', srv.SetSimulationState,
               state=msg.SimulationState(state=msg.SimulationState.STATE_PLAYING))
    world.spin_until(lambda: world.sim.ticks >= ticks + TICKS)
    wall = time.perf_counter() - start
    world.call('set_simulation_state', srv.SetSimulationState,
               state=msg.SimulationState(state=msg.SimulationState.STATE_PAUSED))
    return wall


def step_rows(repeats=3):
    """Time a StepSimulation of 1000 ticks (alone, and in lock-step) beside 1000 played."""
    from simulation_interfaces import msg, srv
    alone = World('/bench_step_alone', dt=0.02, publish_clock=True)
    loop = World('/bench_step_loop', controller=True, dt=0.02, publish_clock=True,
                 lockstep=True, lockstep_timeout=30.0)
    paused = msg.SimulationState(state=msg.SimulationState.STATE_PAUSED)
    results = {'alone': [], 'stepped': [], 'played': []}
    try:
        for world in (alone, loop):
            world.call('set_simulation_state', srv.SetSimulationState, state=paused)
        for _ in range(100):  # step until the controller has started its trajectory
            if loop.nodes[1].start_time is not None:
                break
            loop.call('step_simulation', srv.StepSimulation, steps=1)
        for _ in range(repeats):
            results['alone'].append(_stepped(alone))
            results['stepped'].append(_stepped(loop))
            results['played'].append(_played(loop))
    finally:
        alone.close()
        loop.close()
    alone_s, stepped_s, played_s = (statistics.median(results[k])
                                    for k in ('alone', 'stepped', 'played'))
    return table(
        ['1000 ticks at dt 0.02 (one process, EventsExecutor)', 'median wall time [s]',
         'per tick [us]', 'beside 1000 lock-step ticks played'],
        [['StepSimulation(1000), no controller', f'{alone_s:.3f}', f'{1e6 * alone_s / TICKS:.0f}',
          f'**{alone_s / played_s:.2f}x**'],
         ['StepSimulation(1000), a lock-step controller answering each tick', f'{stepped_s:.3f}',
          f'{1e6 * stepped_s / TICKS:.0f}', f'**{stepped_s / played_s:.2f}x**'],
         ['1000 lock-step ticks played (baseline)', f'{played_s:.3f}',
          f'{1e6 * played_s / TICKS:.0f}', '1x']])
