"""
The ``foxglove`` node: the graph's topics live in Foxglove, over the Foxglove WebSocket protocol.

Built on ``foxglove-sdk`` (the protocol foxglove_bridge speaks). Every topic of a type rclpy
and the bag library know is a channel with a ``ros2msg`` schema and ``cdr`` messages, forwarded
as received; topics that appear later (a spawned robot) are advertised when they appear.
/clock is sent as the server's time, and every frame is stamped on that one time base: the
latest /clock received once there is one (simulated time), the node clock before. Clients may
publish on any ``cmd_vel`` (Foxglove's Teleop panel: geometry_msgs/Twist or TwistStamped,
cdr). Without tf2_msgs (the pip route) there is no /tf: every Odometry topic's frames then go
to Foxglove as its FrameTransforms on ``/tf``, so the 3D panel shows the robots either way.
Listens on 127.0.0.1:8765 unless told otherwise.
"""

import queue
import sys

import foxglove
from foxglove.messages import FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3
from foxglove.websocket import Capability
from mobile_robot_kinematics.core.specs import make_config, Spec
from mobile_robot_kinematics.ros import bags, cdr, conversions
from mobile_robot_kinematics.ros.node_main import run
from mobile_robot_kinematics.ros.parameters import ParameterTable
from mobile_robot_kinematics.ros.recorder_node import message_class, SKIPPED
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message

CLIENT_TYPES = ('geometry_msgs/msg/Twist', 'geometry_msgs/msg/TwistStamped')
DISCOVERY_PERIOD = 0.5  # s of wall time between looks at the graph

FOXGLOVE_SPECS = (
    Spec('address', '127.0.0.1', 'Address the WebSocket server listens on (127.0.0.1: this '
         'machine only).', read_only=True),
    Spec('port', 8765, 'TCP port of the WebSocket server (0: any free port).', 0, 65535,
         read_only=True),
)
FoxgloveConfig = make_config('FoxgloveConfig', FOXGLOVE_SPECS)


def has_tf2_msgs():
    """Return True when tf2_msgs is installed (a ROS install): /tf is then a plain topic."""
    return message_class('tf2_msgs/msg/TFMessage') is not None


class Listener:
    """The server's callbacks (on the SDK's thread): queued for the node's executor."""

    def __init__(self, node):
        """Queue into ``node``'s inbox and wake its executor."""
        self._node = node

    def on_subscribe(self, client, channel):
        """Nothing to do: every channel is logged from the start."""

    def on_unsubscribe(self, client, channel):
        """Nothing to do."""

    def on_client_advertise(self, client, channel):
        """Queue a client's channel: the node makes its publisher."""
        self._node.inbox.put(('advertise', client.id, channel.id, channel.topic,
                              channel.schema_name, channel.encoding))
        self._node.wake.trigger()

    def on_client_unadvertise(self, client, client_channel_id):
        """Queue the end of a client's channel."""
        self._node.inbox.put(('unadvertise', client.id, client_channel_id))
        self._node.wake.trigger()

    def on_message_data(self, client, client_channel_id, data):
        """Queue a message a client published on one of its channels."""
        self._node.inbox.put(('data', client.id, client_channel_id, bytes(data)))
        self._node.wake.trigger()


class FoxgloveNode(Node):
    """A Foxglove WebSocket server showing this ROS graph (see the module docstring)."""

    executors = ('single_threaded',)  # the server's thread wakes it by a guard condition

    def __init__(self, **kwargs):
        """Start the server; the topics are found on the graph as they appear."""
        super().__init__('foxglove', **kwargs)
        cfg = self.config = FoxgloveConfig(**ParameterTable(self, FOXGLOVE_SPECS).values())
        self.inbox = queue.SimpleQueue()
        self.wake = self.create_guard_condition(self._on_inbox)
        self._channels, self._skipped, self._frames = {}, set(), {}
        self._client_pubs = {}  # (client id, client channel id): (publisher, type) or None
        self._clock_ns = None  # the latest /clock received: the frames' time once it runs
        self.refused_client_messages = 0
        self._view_context = foxglove.Context()  # this node's channels go to this node's server
        self._tf = None if has_tf2_msgs() else foxglove.channels.FrameTransformsChannel(
            '/tf', context=self._view_context)
        self.server = foxglove.start_server(
            name='mobile_robot_kinematics', host=cfg.address, port=cfg.port,
            capabilities=[Capability.ClientPublish, Capability.Time],
            supported_encodings=['cdr'], server_listener=Listener(self),
            context=self._view_context)
        self.port = self.server.port
        self.get_logger().info(f'Foxglove WebSocket server on ws://{cfg.address}:{self.port} '
                               '(open it in Foxglove: Open connection, Foxglove WebSocket)')
        self._timer = self.create_timer(DISCOVERY_PERIOD, self._on_discovery_timer)
        self._on_discovery_timer()

    # ROS -> Foxglove --------------------------------------------------------------------------

    def _on_discovery_timer(self):
        store = bags.typestore()
        for topic, names in self.get_topic_names_and_types():
            type_name = names[0]
            if topic in self._channels or topic in self._skipped or topic in SKIPPED:
                continue
            msg_class = message_class(type_name)
            if msg_class is None or type_name not in store.types:
                self._skipped.add(topic)
                continue
            self._advertise(topic, type_name, msg_class, store)

    def _advertise(self, topic, type_name, msg_class, store):
        definition, _ = store.generate_msgdef(type_name, ros_version=2)
        schema = foxglove.Schema(name=type_name, encoding='ros2msg', data=definition.encode())
        channel = foxglove.Channel(topic, schema=schema, message_encoding='cdr',
                                   context=self._view_context)
        self._channels[topic] = channel
        odometry = type_name == 'nav_msgs/msg/Odometry' and self._tf is not None
        clock = topic == '/clock'
        self.create_subscription(
            msg_class, topic,
            lambda data: self._on_message(data, channel, topic, odometry, clock),
            QoSProfile(depth=100), raw=True)

    def _on_message(self, data, channel, topic, odometry, clock):
        if clock:  # the protocol's one time source: frames and time messages alike
            sec, nanosec = int.from_bytes(data[4:8], 'little', signed=True), \
                int.from_bytes(data[8:12], 'little')
            self._clock_ns = sec * 10 ** 9 + nanosec
            self.server.broadcast_time(self._clock_ns)
        now = self._clock_ns if self._clock_ns is not None else self.get_clock().now().nanoseconds
        channel.log(bytes(data), log_time=now)
        if odometry:
            self._frame_transform(data, topic, now)

    def _frame_transform(self, data, topic, now):
        """Send an Odometry's pose as a FrameTransform odom -> base (no /tf here)."""
        frames = self._frames.get(topic)
        if frames is None:
            msg = deserialize_message(bytes(data), Odometry)
            frames = self._frames[topic] = (msg.header.frame_id, msg.child_frame_id)
        eta, _, stamp = cdr.odometry_from_cdr(bytes(data))
        x, y, psi = eta
        stamp = stamp if stamp is not None else now
        qx, qy, qz, qw = conversions.yaw_xyzw(psi)
        transform = FrameTransform(
            timestamp=Timestamp(stamp // 10 ** 9, stamp % 10 ** 9), parent_frame_id=frames[0],
            child_frame_id=frames[1], translation=Vector3(x=x, y=y, z=0.0),
            rotation=Quaternion(x=qx, y=qy, z=qz, w=qw))
        self._tf.log(FrameTransforms(transforms=[transform]), log_time=now)

    # Foxglove -> ROS --------------------------------------------------------------------------

    def _on_inbox(self):
        while True:
            try:
                item = self.inbox.get_nowait()
            except queue.Empty:
                return
            getattr(self, '_client_' + item[0])(*item[1:])

    def _client_advertise(self, client, channel, topic, schema_name, encoding):
        key = (client, channel)
        if topic.rsplit('/', 1)[-1] != 'cmd_vel' or schema_name not in CLIENT_TYPES \
                or encoding != 'cdr':
            self._client_pubs[key] = None
            self.get_logger().warning(
                f'client {client}: refused to publish {schema_name!r} ({encoding}) on '
                f'{topic!r}: clients may publish geometry_msgs/msg/Twist or TwistStamped, cdr, '
                'on a cmd_vel topic', throttle_duration_sec=1.0)
            return
        msg_class = message_class(schema_name)
        self._client_pubs[key] = (self.create_publisher(msg_class, topic, 10), msg_class)
        self.get_logger().info(f'client {client} publishes {schema_name} on {topic}')

    def _client_unadvertise(self, client, channel):
        entry = self._client_pubs.pop((client, channel), None)
        if entry is not None:
            self.destroy_publisher(entry[0])

    def _client_data(self, client, channel, data):
        entry = self._client_pubs.get((client, channel))
        if entry is None:
            self.refused_client_messages += 1
            return
        publisher, msg_class = entry
        try:  # published as read back: a malformed message never reaches a robot
            publisher.publish(deserialize_message(data, msg_class))
        except Exception:  # noqa: B902 - rclpy raises a bare RCLError on bad CDR
            self.refused_client_messages += 1
            self.get_logger().warning(f'client {client}: refused a malformed '
                                      f'{msg_class.__name__} ({len(data)} bytes)',
                                      throttle_duration_sec=1.0)

    def destroy_node(self):
        """Stop the server, then destroy the node."""
        server = getattr(self, 'server', None)
        if server is not None:
            server.stop()
            self.server = None
        super().destroy_node()


def main(args=None):
    """Serve until Ctrl-C or SIGTERM."""
    sys.exit(run(FoxgloveNode, 'foxglove', args))


if __name__ == '__main__':
    main()
