"""
A pytest kit: test your own nodes against simulated robots in plain pytest, the same every run.

Load it from your conftest (opt-in; installing the package changes no other test run)::

    pytest_plugins = ['mobile_robot_kinematics.testing']

Loading it keeps DDS on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST), gives the run a
ROS domain of its own (two runs at once do not see each other), and fails a test that touches
rclpy's default context. Fixtures: ``ros_context`` (a private, initialised Context) and ``sim``
(a ``SimWorld`` on it). ``--mrk-executor events`` runs the world on rclpy's EventsExecutor.

The world owns simulated time. Each tick it sets the clock of every node in the world (in
process: their /clock subscriptions are not needed and are dropped; /clock is still published
when something outside the world listens) and, once everything that caused is done, it ticks
the robots, then again delivers everything their odometry causes. "Done" is read from rclpy's
public API only: the executor's own wait set has nothing ready (an rclpy ``Executor``), or, on
the EventsExecutor, a round of a marker message through the world's own subscription passes
with nothing published or taken, after one that sent your nodes nothing (the world watches
every topic your nodes publish on with a subscription of its own, which also keeps what
``record_bag`` writes). So a node that commands on each odometry, and one that commands from a
timer whose period is a multiple of dt, see the same inputs at the same simulated times on
every run.
"""

import fcntl
import math
import os
import random
import time

import pytest

CLOCK_START = 100.0  # s; above 0, which sim-time nodes read as "no clock yet" (see the README)
_LOCKS = []


def _reserve_domain():
    """Hold a lock on one of the domains 1..100 so that concurrent runs never share one."""
    domains = list(range(1, 101))
    random.shuffle(domains)
    for domain in domains:
        stream = open(f'/tmp/mobile_robot_kinematics-ros-domain-{domain}.lock', 'w')
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            stream.close()
            continue
        _LOCKS.append(stream)
        return domain
    raise RuntimeError('all ROS domains 1..100 are taken by other test runs')


# At load, before any test initialises a Context; inherited by every process a test starts.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(_reserve_domain())
os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')


def pytest_addoption(parser):
    """Add --mrk-executor: single_threaded (default) or events."""
    parser.addoption('--mrk-executor', choices=('single_threaded', 'events'),
                     default=os.environ.get('MRK_TEST_EXECUTOR', 'single_threaded'),
                     help='executor of the sim world and the test nodes (default: '
                          'single_threaded, or MRK_TEST_EXECUTOR)')


@pytest.fixture(autouse=True)
def _no_default_context():
    """Fail a test that initialised rclpy's default (global) context instead of its own."""
    yield
    import sys
    if 'rclpy' in sys.modules:
        import rclpy.utilities
        default = rclpy.utilities.get_default_context()
        if default.ok():
            default.try_shutdown()
            pytest.fail('a test used the default rclpy context; give nodes a private Context')


@pytest.fixture
def ros_context():
    """Return a private, initialised rclpy Context, shut down after the test."""
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    yield context
    context.try_shutdown()


@pytest.fixture
def sim(ros_context, request):
    """Return a SimWorld on the test's private context; its nodes are destroyed after."""
    world = SimWorld(ros_context, request.config.getoption('--mrk-executor'))
    yield world
    world.close()


class History:
    """What a robot did, one row per tick: ``t`` (N,) in s and ``eta`` (N, 3)."""

    def __init__(self, rows):
        """Make the arrays from the recorded (t, x, y, psi) rows."""
        import numpy as np
        table = np.array(rows, dtype=float).reshape(-1, 4)
        self.t, self.eta = table[:, 0], table[:, 1:]


class Robot:
    """A simulated robot in the world: its ``node`` (a SimulatorNode), its row, its state."""

    def __init__(self, name, node, index=0):
        """Wrap row ``index`` of ``node``; rows of the history are added each tick."""
        self.name, self.node, self.index, self._rows = name, node, index, []
        self._entity = node.launched()[index]  # its row moves when one before it goes

    @property
    def deleted(self):
        """Return True once the robot was deleted through the simulation services."""
        return self._entity.group is None  # the world's entity left its group

    @property
    def pose(self):
        """Return eta = (x, y, psi) now."""
        entity = self._entity
        return entity.group.plant.pose(entity.row)

    @property
    def twist(self):
        """Return zeta = (u, v, r) being applied now."""
        return self._entity.twist

    @property
    def history(self):
        """Return the History of every tick so far."""
        return History(self._rows)

    @property
    def scan(self):
        """Return the ranges (float32 array, m) of its latest scan, or None before one."""
        latest = self.node.latest_scan(self._entity.name)
        return None if latest is None else latest[1]

    @property
    def scan_time(self):
        """Return the simulated time (s) its latest scan was cast at, or None."""
        latest = self.node.latest_scan(self._entity.name)
        return None if latest is None else latest[0] * 1e-9

    @property
    def scan_angles(self):
        """Return the angles (rad, from the robot's x axis) of its scan's beams."""
        from mobile_robot_kinematics.core.scan import beam_angles
        cfg = self._entity.group.config
        return beam_angles(cfg.scan_angle_min, cfg.scan_angle_max, cfg.scan_angle_increment)

    @property
    def contact(self):
        """Return what it stands in contact with: 'map', another robot's name, or None."""
        return self._entity.touching

    def record(self, t):
        """Add the row of time ``t`` (s) to the history (the world does, each tick)."""
        if not self.deleted:
            self._rows.append((t, *self.pose))


class _Tap:
    """What a simulator of the world tells it (``SimulatorNode.set_tap``)."""

    def __init__(self, on_publish, on_receive, on_change):
        """Take the world's three handlers."""
        self.on_publish, self.on_receive, self.on_change = on_publish, on_receive, on_change


class SimWorld:
    """Simulated robots and your nodes on one executor, with simulated time the world owns."""

    def __init__(self, context, executor='single_threaded', dt=None):
        """Create the executor and the world's own node (its clock, records and publishers)."""
        import rclpy
        from mobile_robot_kinematics.ros.node_common import publisher
        from mobile_robot_kinematics.ros.node_main import make_executor
        from rclpy.serialization import serialize_message
        from rclpy.time import Time
        from rosgraph_msgs.msg import Clock
        self._context, self._serialize = context, serialize_message
        self._executor = make_executor(executor, context=context)
        self._node = rclpy.create_node(f'sim_world_{id(self):x}', context=context,
                                       start_parameter_services=False)
        self._executor.add_node(self._node)
        from std_msgs.msg import Empty
        self._clock_type, self._time_type = Clock, Time
        self._clock_pub = publisher(self._node, Clock, '/clock', 10)
        self._marks = self._activity = self._sends = 0  # marker rounds; messages sent or taken
        self._user_sends = 0  # messages seen sent to a topic one of your nodes takes
        self._user_at_rest = -1  # that count when the last delivery ended
        self._marker = Empty()
        self._node.create_subscription(Empty, '~/_delivered', self._on_marker, 10)
        self._marker_pub = publisher(self._node, Empty, '~/_delivered', 10)
        self._drains = hasattr(self._executor, 'wait_for_ready_callbacks')
        self._publishers = {}
        self._sent = []  # (simulated ns, topic, message type, message or bytes) of every publish
        self._nodes = [self._node]
        self._clocks = []  # every world node's clock, set each tick
        self._stale = True  # an endpoint or timer was made or dropped since _instrument
        self._endpoints = None  # what the nodes other than the simulators had then
        self._own_nodes, self._user_topics = set(), set()
        self._timers = []
        self._robots = []
        self._simulators = []
        self._receivers = {}
        self._witnessed = set()  # the topics of your nodes' publishers the world subscribes to
        self._settled = False
        self._tap = _Tap(self._on_publish, self._on_receive, self._on_change)
        self._named = {}  # publisher: (topic, message type)
        self.dt = dt
        self._t_ns = int(CLOCK_START * 1e9)
        self._started = False
        self.world = ''  # the map every robot added from now on stands in ('' = none)

    @property
    def time(self):
        """Return the simulated time in seconds."""
        return self._t_ns * 1e-9

    # Building the world -----------------------------------------------------------------------

    @property
    def robots(self):
        """Return every robot of the world (a fleet's robots each), in the order added."""
        return list(self._robots)

    def add_robot(self, name=None, **simulator_parameters):
        """
        Add a SimulatorNode (namespaced by ``name``) with use_sim_time; return its Robot.

        With ``robot_count`` > 1 (a fleet in one node) return the list of its robots' handles.
        The simulation standard's services are off unless ``simulation_services=True``: the
        world itself adds, ticks and loads, and some twenty idle services cost every spin.
        """
        from mobile_robot_kinematics.ros.simulator_node import SimulatorNode

        def driven(node):  # the world gives its time and ticks it, in a fixed order
            node.set_clock(self._t_ns)
            node.set_tap(self._tap)
        if self.world:
            simulator_parameters.setdefault('world', self.world)
        simulator_parameters.setdefault('simulation_services', False)
        node = self._construct(SimulatorNode, name, simulator_parameters, driven)
        dt = node.config.dt
        if self.dt is None:
            self.dt = dt
        elif not math.isclose(dt, self.dt, rel_tol=0.0, abs_tol=1e-12):
            self._executor.remove_node(node)
            self._nodes.remove(node)
            self._clocks.pop()
            node.destroy_node()
            self._stale = True
            raise ValueError(f'add_robot: dt {dt:g} s differs from the world dt {self.dt:g} s '
                             '(every robot of a world ticks together)')
        self._simulators.append(node)
        robots = [Robot(robot or name or node.get_name(), node, i)
                  for i, robot in enumerate(node.names)]
        self._robots += robots
        return robots[0] if len(robots) == 1 else robots

    def load_world(self, uri):
        """
        Put the robots added from now on in the map ``uri`` (a map YAML path or package://).

        The map is checked now (ValueError says why it cannot load); robots that should see
        and touch each other belong to one simulator (``add_robot(robot_count=N)``).
        """
        from mobile_robot_kinematics.core.maps import MapError
        from mobile_robot_kinematics.resources import load
        if self._simulators:
            raise ValueError('load_world: call it before add_robot (a loaded world starts '
                             'empty; its robots are added into it)')
        try:
            load(uri)
        except MapError as error:
            raise ValueError(f'load_world: {error}') from None
        self.world = uri

    def add_node(self, node_class, namespace=None, **parameters):
        """Construct node_class(context=, namespace=, parameter_overrides=) into the world."""
        from rclpy.node import Node
        if not (isinstance(node_class, type) and issubclass(node_class, Node)):
            raise TypeError(f'add_node: {node_class!r} is not an rclpy Node class (a class '
                            'whose __init__ passes **kwargs on to Node)')
        return self._construct(node_class, namespace, parameters)

    def _construct(self, node_class, namespace, parameters, prepare=None):
        from mobile_robot_kinematics.ros.node_common import drop_clock_subscription
        from rclpy.parameter import Parameter
        from rclpy.time import Time
        overrides = [Parameter('use_sim_time', value=True)]
        overrides += [Parameter(key, value=value) for key, value in parameters.items()]
        node = node_class(context=self._context, namespace=namespace,
                          parameter_overrides=overrides)
        drop_clock_subscription(node)  # the world sets this node's clock itself, each tick
        clock = node.get_clock()
        if self._started:
            clock.set_ros_time_override(Time(nanoseconds=self._t_ns))
        self._clocks.append(clock)
        if prepare is not None:
            prepare(node)  # a simulator: it tells the world what it sends, takes and makes
        self._executor.add_node(node)
        self._nodes.append(node)
        self._settled = False
        self._stale = True
        return node

    def record_bag(self, path, topics=None):
        """
        Write what the world published since it was made as a rosbag2 bag (MCAP) at ``path``.

        Every message (or those on ``topics``), stamped with simulated time; returns the counts
        by topic. The same run gives the same bag, byte for byte (CDR padding written as zeros).
        ``bags.BagError`` when path exists or a type is not a ROS 2 Jazzy type.
        """
        from mobile_robot_kinematics.ros.bags import Bag, type_name
        wanted = None
        if topics is not None:
            wanted = {t if t.startswith('/') else '/' + t for t in topics}
        with Bag(path, canonical=True) as bag:
            for t_ns, topic, msg_type, data in self._sent:
                if wanted is None or topic in wanted:
                    bag.write(topic, type_name(msg_type), t_ns, data)
            return dict(bag.counts)

    def record(self, topic, msg_type, depth=1000):
        """Return a list that fills with every message on ``topic``."""
        messages = []
        self._node.create_subscription(msg_type, topic, messages.append, depth)
        self._settled, self._stale = False, True
        return messages

    def publish(self, topic, msg):
        """Publish ``msg`` on ``topic`` now, and deliver what it causes at the current time."""
        if topic not in self._publishers:
            from mobile_robot_kinematics.ros.node_common import publisher
            self._publishers[topic] = publisher(self._node, type(msg), topic, 10)
            self._settled, self._stale = False, True
        self._settle()
        sender = self._publishers[topic]
        data = self._serialize(msg)
        sender.publish(data)
        self._on_publish(sender, data)
        self._deliver()

    def call(self, client, request, timeout=2.0):
        """
        Send ``request`` on ``client`` (a client of a node in the world); return the response.

        Answered at the current simulated time, as ``publish`` delivers: the world spins until
        the service is there and has answered (AssertionError after ``timeout`` s of wall
        time), then delivers what the answer caused.
        """
        self._settle()
        deadline = time.monotonic() + timeout
        name = client.service_name
        self._spin_until(client.service_is_ready, deadline, lambda: f'service {name} is not '
                         f'offered in the domain after {timeout:g} s of wall time')
        future = client.call_async(request)
        self._spin_until(future.done, deadline, lambda: f'service {name} did not answer '
                         f'after {timeout:g} s of wall time')
        self._deliver()
        return future.result()

    # Time -------------------------------------------------------------------------------------

    def advance(self, seconds):
        """
        Advance simulated time by whole ticks (rounded), delivering all each tick causes.

        The first call first ticks the start itself, at CLOCK_START.
        """
        if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds >= 0):
            raise ValueError(f'advance: seconds must be a finite number >= 0 (got {seconds!r})')
        if not self._started:
            self._tick()
        for _ in range(int(round(seconds / self._dt()))):
            self._tick()

    def run_until(self, predicate, timeout):
        """Advance tick by tick until predicate() is true; AssertionError after ``timeout`` s."""
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise ValueError(f'run_until: timeout must be a finite number > 0 (got {timeout!r})')
        end = self._t_ns + int(round(timeout * 1e9))
        if not self._started:
            self._tick()
        while not predicate():
            if self._t_ns >= end:
                where = '; '.join(f'{r.name} at x={r.pose[0]:.4f} y={r.pose[1]:.4f} '
                                  f'psi={r.pose[2]:.4f}' for r in self._robots) or 'no robots'
                raise AssertionError(
                    f'run_until: {getattr(predicate, "__name__", predicate)} still false after '
                    f'{timeout:g} s of simulated time (t = {self.time:.3f} s); {where}')
            self._tick()

    def _dt(self):
        if self.dt is None:
            self.dt = 0.1  # the simulator's default, for a world without robots
        return self.dt

    def _tick(self):
        self._settle()
        if self._started:
            self._t_ns += int(round(self._dt() * 1e9))
        self._started = True
        for node in self._simulators:  # a command from a timer due now applies now
            node.set_clock(self._t_ns)
        now = self._time_type(nanoseconds=self._t_ns)
        for clock in self._clocks:
            clock.set_ros_time_override(now)
        if self._clock_pub.get_subscription_count():  # a listener outside the world
            data = self._serialize(self._clock_type(clock=now.to_msg()))
            self._clock_pub.publish(data)
            self._on_publish(self._clock_pub, data)
        self._deliver()   # the timers due now fire, and all they cause
        for node in self._simulators:
            node.tick(self._t_ns)
        for robot in self._robots:
            robot.record(self.time)
        self._deliver()   # the odometry and all it causes

    # Delivery ---------------------------------------------------------------------------------

    def _instrument(self):
        """Take stock of the world's endpoints and timers: its subscriptions, what to watch."""
        others = [node for node in self._nodes[1:] if node not in self._simulators]
        endpoints = [(tuple(node.publishers), tuple(node.subscriptions), tuple(node.timers))
                     for node in others]  # a simulator says itself (its tap's on_change)
        if not self._stale and endpoints == self._endpoints:
            return
        self._stale, self._endpoints = False, endpoints
        self._own_nodes = {self._node, *self._simulators}  # their callbacks send via the tap
        for node in others:
            for sender in node.publishers:
                if sender.topic_name not in self._witnessed:
                    self._witness(sender)
        self._timers = [timer for node in self._nodes for timer in node.timers]
        self._receivers, self._user_topics = {}, set()
        for node in self._nodes:
            for subscription in node.subscriptions:
                topic = subscription.topic_name
                self._receivers[topic] = self._receivers.get(topic, 0) + 1
                if node not in self._own_nodes:
                    self._user_topics.add(topic)  # a callback of yours takes it

    def _witness(self, sender):
        """Subscribe the world to the topic of ``sender`` (a publisher of one of your nodes)."""
        from rclpy.qos import DurabilityPolicy, QoSProfile
        topic, msg_type, qos = sender.topic_name, sender.msg_type, sender.qos_profile
        self._witnessed.add(topic)
        self._node.create_subscription(
            msg_type, topic, lambda data: self._on_witnessed(topic, msg_type, data),
            QoSProfile(depth=max(qos.depth, 100), reliability=qos.reliability,
                       durability=DurabilityPolicy.VOLATILE), raw=True)
        self._settled = False

    def _on_witnessed(self, topic, msg_type, data):
        self._activity += 1
        if topic in self._user_topics:
            self._user_sends += 1
        self._sent.append((self._t_ns, topic, msg_type, data))

    def _on_publish(self, publisher, msg):
        """Count and keep what ``publisher`` sent (a simulator's tap, the world's own)."""
        self._activity += 1
        self._sends += 1
        named = self._named.get(publisher)
        if named is None:  # rclpy asks rcl for the name each time: once a publisher here
            named = self._named[publisher] = (publisher.topic_name, publisher.msg_type)
        if named[0] in self._user_topics:
            self._user_sends += 1
        if named[0] in self._witnessed:  # the world's subscription keeps it
            return
        # Kept as bytes: a node may reuse and change the message object it published.
        self._sent.append((self._t_ns, *named,
                           msg if isinstance(msg, bytes) else self._serialize(msg)))

    def _on_receive(self):
        self._activity += 1

    def _on_change(self):
        self._stale = True

    def _on_marker(self, msg):
        self._marks += 1

    def _spin_until(self, done, deadline, failure):
        """Spin until ``done()``; past ``deadline`` (monotonic s) raise what ``failure()`` says."""
        while not done():
            if time.monotonic() > deadline:
                raise AssertionError(f'the sim world: {failure()}')
            self._executor.spin_once(timeout_sec=0.01)

    def _deliver(self, timeout=2.0):
        """Spin until everything the world's nodes were sent is taken and no timer is due."""
        self._instrument()
        deadline = time.monotonic() + timeout
        if self._drains:
            self._drain(deadline)
        else:
            self._marker_rounds(deadline)

    def _drain(self, deadline):
        """
        Run what the executor's wait set has ready until it has nothing (rclpy Executors).

        A wait hands out what was ready at once; one more wait is needed unless all that ran
        was subscriptions of the world's and the simulators' (these send through the tap).
        """
        from rclpy.executors import TimeoutException
        from rclpy.subscription import Subscription
        executor, ran, own = self._executor, False, self._own_nodes
        while True:
            sends = self._sends
            try:
                handler, entity, node = executor.wait_for_ready_callbacks(timeout_sec=0)
            except TimeoutException:  # also once a wait's ready work is all handed out
                if not ran and not any(t.is_ready() for t in self._timers):
                    return
                ran = False
            else:
                handler()
                if handler.exception() is not None:
                    raise handler.exception()
                ran = ran or self._sends != sends or node not in own or not isinstance(
                    entity, Subscription)
            if time.monotonic() > deadline:
                raise AssertionError(f'the sim world: {self._undelivered()}')

    def _marker_rounds(self, deadline):
        """
        Spin marker rounds until one passes quiet after one that sent your nodes nothing.

        A round ends when the world's own marker message arrives: what was sent before it has
        been taken. A round is quiet when nothing was published or taken in it and no timer
        was due at its start (a timer's callback may run late in the round). A callback of
        yours can run in a round only for a timer or for a message sent to a topic one of
        yours takes before the round began, which the round before (or the time since the last
        delivery, for the first) shows; what it sends shows in its own round or the next.
        """
        calm = self._user_sends == self._user_at_rest  # none sent to yours since the last
        while True:
            timer_due = any(t.is_ready() for t in self._timers)
            activity, sent, marks = self._activity, self._user_sends, self._marks
            self._marker_pub.publish(self._marker)
            self._spin_until(lambda: self._marks > marks, deadline, self._undelivered)
            if self._activity == activity and not timer_due and calm:
                break
            calm = self._user_sends == sent and not timer_due
            if time.monotonic() > deadline:
                raise AssertionError(f'the sim world: {self._undelivered()}')
        self._user_at_rest = self._user_sends

    @staticmethod
    def _undelivered():
        return ('messages were still undelivered or timers due past the wall-time limit (a '
                'full queue? a node that blocks, or one that answers each message it takes?)')

    def _settle(self, timeout=5.0):
        """Before a tick: wait until publishers see the subscriptions of their topics."""
        if self._settled:
            return
        self._instrument()

        def unmatched():
            return [publisher.topic_name for node in self._nodes
                    for publisher in node.publishers if publisher.get_subscription_count()
                    < self._receivers.get(publisher.topic_name, 0)]
        self._spin_until(lambda: not unmatched(), time.monotonic() + timeout, lambda: (
            f'after {timeout:g} s of wall time the publishers of {sorted(set(unmatched()))} '
            'still do not see every subscription of the world on their topics (incompatible '
            'QoS? another message type?)'))
        self._settled = True

    def close(self):
        """Shut the executor down, then destroy the nodes: no callback runs during teardown."""
        if self._executor is None:
            return
        self._executor.shutdown()
        self._executor = None
        for node in self._nodes:
            node.destroy_node()
        self._nodes, self._clocks, self._timers = [], [], []
