"""The live view: a real client of the Foxglove WebSocket protocol against the foxglove node."""

import json
import os
import struct
import threading

from geometry_msgs.msg import Twist
from helpers import spin_until
from mobile_robot_kinematics.ros.foxglove_node import FoxgloveNode
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import deserialize_message, serialize_message


SUBPROTOCOL = 'foxglove.sdk.v1'


class Client:
    """A Foxglove WebSocket client (websockets, sync) run beside the spinning executor."""

    def __init__(self, port):
        """Connect, offering the subprotocol foxglove-sdk accepts."""
        from websockets.sync.client import connect
        self.ws = connect(f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL],
                          max_size=None, open_timeout=10)
        self.channels, self.info, self.frames, self.times = {}, None, [], []
        self.closed = False
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self):
        try:
            for message in self.ws:
                if isinstance(message, str):
                    op = json.loads(message)
                    if op['op'] == 'serverInfo':
                        self.info = op
                    elif op['op'] == 'advertise':
                        for channel in op['channels']:
                            self.channels[channel['topic']] = channel
                elif message[0] == 1:  # message data: subscription id, log time, payload
                    sub, stamp = struct.unpack_from('<IQ', message, 1)
                    self.frames.append((sub, stamp, bytes(message[13:])))
                elif message[0] == 2:  # time
                    self.times.append(struct.unpack_from('<Q', message, 1)[0])
        except Exception:  # noqa: B902 - the connection closed under the reader
            pass
        self.closed = True

    def send(self, op):
        """Send a JSON operation."""
        self.ws.send(json.dumps(op))

    def close(self):
        """Close the connection."""
        self.ws.close()


@pytest.fixture
def live(make_node):
    """Return (simulator, foxglove node) on the executor; the server on a free port."""
    sim = make_node(SimulatorNode, dt=0.02, publish_clock=True)
    view = make_node(FoxgloveNode, port=0)
    yield sim, view


def test_channels_subscribe_and_messages(live, probe, executor):
    """serverInfo, advertised channels, a subscription whose frames are the simulator's odom."""
    sim, view = live
    seen = []
    probe.create_subscription(Odometry, '/odom', seen.append, 1000)
    client = Client(view.port)
    try:
        assert spin_until(executor, lambda: client.info and '/odom' in client.channels
                          and '/clock' in client.channels, timeout=20.0)
        assert client.info['supportedEncodings'] == ['cdr']
        assert {'clientPublish', 'time'} <= set(client.info['capabilities'])
        odom = client.channels['/odom']
        assert (odom['encoding'], odom['schemaName'], odom['schemaEncoding']) == (
            'cdr', 'nav_msgs/msg/Odometry', 'ros2msg')
        assert 'MSG: geometry_msgs/PoseWithCovariance' in odom['schema']
        tf = client.channels['/tf']  # the pip route: no tf2_msgs, frames from the odometry
        assert tf['schemaName'] == 'foxglove.FrameTransforms'
        client.send({'op': 'subscribe', 'subscriptions': [{'id': 7, 'channelId': odom['id']}]})
        assert spin_until(executor, lambda: len(client.frames) >= 10, timeout=20.0)
        assert spin_until(executor, lambda: client.times, timeout=20.0)  # /clock as time
        by_stamp = {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in seen}
        for sub, _, payload in client.frames[:10]:
            msg = deserialize_message(payload, Odometry)
            assert sub == 7 and by_stamp[(msg.header.stamp.sec, msg.header.stamp.nanosec)] == msg
    finally:
        client.close()


@pytest.mark.parametrize('own_clock', [True, False])
def test_frames_are_stamped_on_the_servers_time(make_node, executor, own_clock):
    """With /clock every frame's log time is simulated (its odometry's tick); else wall time."""
    import time
    sim = make_node(SimulatorNode, dt=0.02, publish_clock=own_clock, namespace='stamps')
    view = make_node(FoxgloveNode, port=0)
    client = Client(view.port)
    try:
        assert spin_until(executor, lambda: '/stamps/odom' in client.channels, timeout=20.0)
        odom = client.channels['/stamps/odom']
        client.send({'op': 'subscribe', 'subscriptions': [{'id': 5, 'channelId': odom['id']}]})
        assert spin_until(executor, lambda: len(client.frames) >= 20, timeout=20.0)
        wall = time.time_ns()
        for _, log_time, payload in client.frames[5:20]:
            msg = deserialize_message(payload, Odometry)
            stamp = msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec
            if own_clock:  # the /clock of its tick, or of the tick before if odom came first
                assert stamp - 20_000_000 <= log_time <= stamp, (log_time, stamp)
                assert log_time < 10 ** 12  # simulated (clock_start 100 s), not 1.8e9 s of wall
            else:  # the node clock (wall time): received after it was stamped, moments ago
                assert stamp <= log_time <= wall, (log_time, stamp, wall)
        if own_clock:  # /clock is also sent as time messages; without it there are none
            assert spin_until(executor, lambda: client.times, timeout=20.0)
        else:
            assert not client.times
    finally:
        client.close()
        del sim


def test_which_subprotocols_connect(live, executor):
    """foxglove.sdk.v1 connects; a client offering only foxglove.websocket.v1 gets HTTP 400."""
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect
    _, view = live
    url = f'ws://127.0.0.1:{view.port}'
    with connect(url, subprotocols=['foxglove.websocket.v1', SUBPROTOCOL], open_timeout=10) as ws:
        assert ws.subprotocol == SUBPROTOCOL  # a client offering both gets the new one
    with pytest.raises(InvalidStatus) as refused:
        connect(url, subprotocols=['foxglove.websocket.v1'], open_timeout=10)
    assert refused.value.response.status_code == 400


def test_teleop_through_a_client_channel(live, executor):
    """A client-advertised cmd_vel channel carrying a Twist moves the robot."""
    sim, view = live
    client = Client(view.port)
    try:
        assert spin_until(executor, lambda: client.info, timeout=20.0)
        client.send({'op': 'advertise', 'channels': [
            {'id': 3, 'topic': '/cmd_vel', 'encoding': 'cdr',
             'schemaName': 'geometry_msgs/msg/Twist'}]})
        twist = Twist()
        twist.linear.x, twist.angular.z = 0.3, 0.2
        frame = b'\x01' + struct.pack('<I', 3) + serialize_message(twist)

        def moving():
            client.ws.send(frame)
            return sim.zeta == (0.3, 0.0, 0.2)
        assert spin_until(executor, moving, timeout=20.0, step=0.05)
        assert spin_until(executor, lambda: sim.eta[0] > 0.0)
    finally:
        client.close()


def test_bad_clients_leave_the_server_serving(live, executor):
    """Malformed JSON, an unknown channel, a 10 MB frame, a bad Twist, a client gone."""
    sim, view = live
    bad, good = Client(view.port), Client(view.port)
    try:
        assert spin_until(executor, lambda: bad.info and good.info and '/odom' in good.channels,
                          timeout=20.0)
        bad.ws.send('{"op": "subscribe", "subscriptions": [')  # malformed JSON
        bad.ws.send(b'\x01' + struct.pack('<I', 99) + b'\x00' * 8)  # a channel never advertised
        bad.send({'op': 'advertise', 'channels': [
            {'id': 4, 'topic': '/cmd_vel', 'encoding': 'cdr',
             'schemaName': 'geometry_msgs/msg/Twist'},
            {'id': 5, 'topic': '/odom', 'encoding': 'cdr',
             'schemaName': 'nav_msgs/msg/Odometry'}]})
        refused = view.refused_client_messages

        def garbage_refused():
            bad.ws.send(b'\x01' + struct.pack('<I', 4) + b'\x00\x01\x00\x00\xff')  # bad CDR
            bad.ws.send(b'\x01' + struct.pack('<I', 5) + b'\x00' * 16)  # not a cmd_vel
            return view.refused_client_messages >= refused + 2
        assert spin_until(executor, garbage_refused, timeout=20.0, step=0.05)
        try:
            bad.ws.send(b'\x01' + struct.pack('<I', 4) + b'\x00' * (10 << 20))  # 10 MB
        except Exception:  # noqa: B902 - the server may close this client: allowed
            pass
        bad.close()  # gone mid-stream
        odom = good.channels['/odom']
        good.send({'op': 'subscribe', 'subscriptions': [{'id': 1, 'channelId': odom['id']}]})
        assert spin_until(executor, lambda: len(good.frames) >= 5, timeout=20.0)
        assert sim.zeta == (0.0, 0.0, 0.0)  # nothing malformed reached the robot
        later = Client(view.port)  # and a new client is served
        assert spin_until(executor, lambda: later.info and '/odom' in later.channels,
                          timeout=20.0)
        later.close()
    finally:
        good.close()


def test_listens_on_loopback_by_default(make_node):
    """The server listens on 127.0.0.1 unless an address is given."""
    view = make_node(FoxgloveNode, port=0)
    assert view.config.address == '127.0.0.1'
    import socket
    with socket.create_connection(('127.0.0.1', view.port), timeout=5):
        pass


def test_topics_that_appear_later_are_advertised(live, executor):
    """A robot spawned after the client connected: its odom becomes a channel, with frames."""
    sim, view = live
    client = Client(view.port)
    try:
        assert spin_until(executor, lambda: '/odom' in client.channels, timeout=20.0)
        assert '/scout/odom' not in client.channels
        reply = sim.spawn_entity('scout', (1.0, 2.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                                 uri='model://mobile_robot_kinematics/body')
        assert (reply.code.value, reply.entity.name) == ('OK', 'scout')
        assert spin_until(executor, lambda: '/scout/odom' in client.channels, timeout=20.0)
        tf = client.channels['/tf']
        client.send({'op': 'subscribe', 'subscriptions': [{'id': 2, 'channelId': tf['id']}]})
        assert spin_until(executor, lambda: len(client.frames) >= 4, timeout=20.0)
        from mobile_robot_kinematics.ros.foxglove_node import has_tf2_msgs
        assert not has_tf2_msgs()  # the pip route: these frames come from the odometry
    finally:
        client.close()


def test_layout_is_installed():
    """foxglove/simulation.json is installed: a 3D panel on odom, plots, Teleop on /cmd_vel."""
    from ament_index_python.packages import get_package_share_directory
    path = os.path.join(get_package_share_directory('mobile_robot_kinematics'), 'foxglove',
                        'simulation.json')
    with open(path) as stream:
        layout = json.load(stream)
    panels = layout['configById']
    assert panels['3D!robot']['followTf'] == 'odom'
    assert {'/odom', '/map', '/scan'} <= set(panels['3D!robot']['topics'])
    assert panels['Teleop!drive']['topic'] == '/cmd_vel'
    paths = [p['value'] for p in panels['Plot!pose']['paths']]
    assert paths[0] == '/odom.pose.pose.position.x' and len(paths) == 3
