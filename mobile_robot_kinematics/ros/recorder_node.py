"""
The ``record`` node: a live graph's topics into a rosbag2 bag (MCAP), as ``ros2 bag record``.

For the pip route, which has no ``ros2 bag``. Each message is written as it arrives (serialized,
as received) with its receive time on the node clock. ``topics`` names the topics; empty, the
simulator's topics (what it publishes and takes), found on the graph and followed as they
appear (a spawned robot's too). SIGINT or SIGTERM finishes the bag (metadata.yaml written) and
exits 0; an existing or unwritable ``output`` and a named topic of a type that cannot be
recorded get one line and exit 2. What arrived is on disk within ``FLUSH_PERIOD`` of wall time
(one MCAP chunk each time), so a recorder killed outright (SIGKILL, the OOM killer) leaves a
file that reads up to then.
"""

import importlib
import sys

from mobile_robot_kinematics.core.specs import make_config, Spec
from mobile_robot_kinematics.ros import bags
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.parameters import ParameterError, ParameterTable
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

SKIPPED = ('/rosout', '/parameter_events')
DISCOVERY_PERIOD = 0.2  # s of wall time between looks at the graph
FLUSH_PERIOD = 0.5  # s of wall time between chunks written to disk (at most this much is lost)


def _output(value):
    return 'must name the bag directory to write (got an empty string)' if not value else None


def _topics(value):
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) and v
                                                       for v in value):
        return f'must be a list of topic names (got {value!r})'
    return None


RECORDER_SPECS = (
    Spec('topics', [''], "Topics to record, e.g. ['odom', 'tf']; [''] or empty: the "
         "simulator's topics, as they appear on the graph.", read_only=True, words='topic names',
         check=lambda value: None if list(value) in ([], ['']) else _topics(value)),
    Spec('output', '', 'Directory of the bag to write (must not exist yet).', read_only=True,
         check=_output),
    Spec('simulator', '/simulator', 'Fully qualified name of the node whose topics are '
         'recorded when topics is empty.', read_only=True),
)
RecorderConfig = make_config('RecorderConfig', RECORDER_SPECS)


def message_class(type_name):
    """Return the rclpy class of 'pkg/msg/Name', or None when it is not installed."""
    package, _, name = type_name.partition('/msg/')
    try:
        return getattr(importlib.import_module(f'{package}.msg'), name)
    except (ImportError, AttributeError, ValueError):
        return None


class RecorderNode(Node):
    """Writes every message of its topics into one bag, with its receive time."""

    def __init__(self, **kwargs):
        """Check the output, open the bag and start looking for the topics."""
        super().__init__('record', **kwargs)
        cfg = self.config = RecorderConfig(**ParameterTable(self, RECORDER_SPECS).values())
        self.exit_code, self.quit_requested = 0, False
        self.executor_name = 'events'  # main()'s default: a third of the CPU (make bench)
        self._wanted = [self.resolve_topic_name(t) for t in cfg.topics if t]
        why = bags.check_output(cfg.output)
        if why:
            raise ParameterError(f"parameter 'output': {why}")
        self.bag = bags.Bag(cfg.output)
        self._recorded, self._skipped = {}, set()
        self._timer = self.create_timer(DISCOVERY_PERIOD, self._on_discovery_timer)
        self._flush_timer = self.create_timer(FLUSH_PERIOD, self.bag.flush,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        what = ', '.join(self._wanted) or f'the topics of {cfg.simulator}'
        self.get_logger().info(f'recording {what} into {self.bag.path}')
        self._on_discovery_timer()

    def _candidates(self):
        """Return {topic: type name} to record now."""
        types = dict(self.get_topic_names_and_types())
        if self._wanted:
            return {topic: types[topic][0] for topic in self._wanted if topic in types}
        namespace, _, name = self.config.simulator.rpartition('/')
        namespace = namespace or '/'
        found = {}
        try:
            for lister in (self.get_publisher_names_and_types_by_node,
                           self.get_subscriber_names_and_types_by_node):
                for topic, names in lister(name, namespace):
                    if topic not in SKIPPED:
                        found[topic] = names[0]
        except Exception:  # noqa: B902 - rclpy raises a bare RCLError for a node not (yet) there
            return {}
        return found

    def _on_discovery_timer(self):
        for topic, type_name in self._candidates().items():
            if topic in self._recorded or topic in self._skipped:
                continue
            why = self._why_not(type_name)
            if why and self._wanted:
                self.get_logger().error(f'{topic}: {why}')
                self.exit_code, self.quit_requested = 2, True
                return
            if why:
                self._skipped.add(topic)
                self.get_logger().info(f'not recording {topic}: {why}')
                continue
            self.bag.add_topic(topic, type_name)
            self._recorded[topic] = self.create_subscription(
                message_class(type_name), topic,
                lambda data, topic=topic, type_name=type_name: self._on_message(
                    data, topic, type_name), self._qos_for(topic), raw=True)
            self.get_logger().info(f'recording {topic} ({type_name})')

    def _qos_for(self, topic):
        """
        Return a QoS that every publisher of ``topic`` matches, as rosbag2 adapts its own.

        Reliable unless a publisher is best effort (sensor data, scans); transient local when
        every publisher is (a latched /map is recorded too).
        """
        offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = bool(offered) and all(
            q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        return QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE if reliable
                          else ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                          else DurabilityPolicy.VOLATILE)

    def _why_not(self, type_name):
        if message_class(type_name) is None:
            return f'its type {type_name} is not installed'
        if type_name not in bags.typestore().types:
            return f'its type {type_name} is not a ROS 2 Jazzy type the bag library knows'
        return None

    def _on_message(self, data, topic, type_name):
        self.bag.write(topic, type_name, self.get_clock().now().nanoseconds, data)

    def destroy_node(self):
        """Finish the bag (metadata.yaml), then destroy the node."""
        bag = getattr(self, 'bag', None)
        if bag is not None:
            bag.close()
            counts = ', '.join(f'{topic} {n}' for topic, n in bag.counts.items()) or 'nothing'
            if not self.exit_code:
                print(f'record: wrote {bag.path}: {counts}', file=sys.stderr, flush=True)
        super().destroy_node()


def main(args=None):
    """Record until Ctrl-C or SIGTERM; exit 2 on a bad output or topic."""
    sys.exit(run(RecorderNode, 'record', args))


if __name__ == '__main__':
    main()
