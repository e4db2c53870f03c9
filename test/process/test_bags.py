"""rosbag2 bags: simulate --bag, the kit's record_bag and the record executable, read back."""

import math
import os

from helpers import run_main, spin_until, start, stop
from mobile_robot_kinematics.ros import bags
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from nav_msgs.msg import Odometry
import pytest
import yaml


def metadata(path):
    """Return the bag's metadata.yaml as a dict."""
    with open(os.path.join(path, 'metadata.yaml')) as stream:
        return yaml.safe_load(stream)['rosbag2_bagfile_information']


def deserialized(messages, msg_type):
    """Return the rclpy messages of the (topic, type, stamp, data) rows of one type."""
    from rclpy.serialization import deserialize_message
    return [(stamp, deserialize_message(data, msg_type)) for _, _, stamp, data in messages]


def hashes(probe, *msg_types):
    """Return {type name: RIHS01 hash} of rclpy's own type descriptions."""
    found = {}
    for k, msg_type in enumerate(msg_types):
        topic = f'/hash_probe_{k}'
        probe.create_publisher(msg_type, topic, 1)
        info = probe.get_publishers_info_by_topic(topic)[0]
        found[bags.type_name(msg_type)] = str(info.topic_type_hash)
    return found


def test_simulate_writes_the_run_as_a_bag(tmp_path, probe):
    """The simulate tool's bag: /odom, /tf, /cmd_vel, /clock at every step, equal to the run."""
    from geometry_msgs.msg import Twist
    from mobile_robot_kinematics.core.simulation import simulate
    from mobile_robot_kinematics.tools.simulate_cli import main
    from rosgraph_msgs.msg import Clock
    path = str(tmp_path / 'lecture')
    assert run_main(main, '--bag', path, '--quiet') == 0
    run = simulate((0.1, 0.05, 0.0), (0.0, 0.0, 0.7853981633974483), 0.1, 10.0)
    info = metadata(path)
    assert info['storage_identifier'] == 'mcap' and info['version'] == 9
    assert info['relative_file_paths'] == ['lecture.mcap'] and info['message_count'] == 4 * 101
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert sorted(topics) == ['/clock', '/cmd_vel', '/odom', '/tf']
    assert all(t['message_count'] == 101 for t in topics.values())
    expected = hashes(probe, Odometry, Twist, Clock)
    for topic in ('/odom', '/cmd_vel', '/clock'):
        meta = topics[topic]['topic_metadata']
        assert meta['type_description_hash'] == expected[meta['type']]
        assert meta['serialization_format'] == 'cdr'
    messages = bags.read(path)
    odom = deserialized([m for m in messages if m[0] == '/odom'], Odometry)
    assert [stamp for stamp, _ in odom] == [int(round(t * 1e9)) for t in run.t]
    for (stamp, msg), eta, zeta in zip(odom, run.eta, run.zeta):
        assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == tuple(eta[:2])
        assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y) == tuple(zeta[:2])
        assert msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec == stamp
        assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
    cmd = deserialized([m for m in messages if m[0] == '/cmd_vel'], Twist)
    assert [c.linear.y for _, c in cmd] == run.zeta[:, 1].tolist()
    store = bags.typestore()
    tf = [store.deserialize_cdr(data, 'tf2_msgs/msg/TFMessage')
          for topic, _, _, data in messages if topic == '/tf']
    assert [m.transforms[0].transform.translation.x for m in tf] == run.eta[:, 0].tolist()
    assert tf[0].transforms[0].child_frame_id == 'base_link'
    clock = deserialized([m for m in messages if m[0] == '/clock'], Clock)
    assert [c.clock.sec * 10 ** 9 + c.clock.nanosec for _, c in clock] == [s for s, _ in odom]


def test_simulate_refuses_a_bag_it_cannot_write(tmp_path, capsys):
    """An existing directory or an unwritable place: one line, exit 2, nothing written."""
    from mobile_robot_kinematics.tools.simulate_cli import main
    existing = tmp_path / 'old'
    existing.mkdir()
    assert run_main(main, '--bag', str(existing), '--quiet') == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'exists already' in err and 'Traceback' not in err
    assert run_main(main, '--bag', '/proc/no_bag_here', '--quiet') == 2
    err = capsys.readouterr().err
    assert 'cannot create /proc/no_bag_here' in err and err.count('\n') == 1
    assert list(existing.iterdir()) == []


def kit_run(world, path, topics=None):
    """One second of a simulator and a controller in the kit, then its bag; return the counts."""
    world.add_robot(dt=0.02, integration_method='exact')
    world.add_node(ControllerNode, dt=0.02, trajectory='circle', period=4.0, start_delay=0.0)
    world.advance(1.0)
    return world.record_bag(path, topics)


def test_kit_bags_are_deterministic_and_faithful(context, tmp_path):
    """Two identical runs give the same bag byte for byte; every message is what was sent."""
    from mobile_robot_kinematics.testing import SimWorld
    from rclpy.serialization import deserialize_message
    paths = [str(tmp_path / name / 'run') for name in ('a', 'b')]
    worlds = []
    for path in paths:
        os.mkdir(os.path.dirname(path))
        world = SimWorld(context)
        worlds.append(world)
        counts = kit_run(world, path)
        assert counts['/odom'] == 51 and counts['/cmd_vel'] >= 45  # start tick + 50 ticks
    for name in ('metadata.yaml', 'run.mcap'):
        with open(os.path.join(paths[0], name), 'rb') as a, \
                open(os.path.join(paths[1], name), 'rb') as b:
            assert a.read() == b.read(), name
    sent = worlds[0]._sent
    got = bags.read(paths[0])
    assert len(got) == len(sent)
    for (topic, msgtype, stamp, data), (t_ns, sent_topic, msg_type, sent_data) in zip(got, sent):
        assert (topic, stamp, msgtype) == (sent_topic, t_ns, bags.type_name(msg_type))
        assert deserialize_message(data, msg_type) == deserialize_message(sent_data, msg_type)
    worlds.append(SimWorld(context))
    only = kit_run(worlds[-1], str(tmp_path / 'odom_only'), topics=['odom'])
    assert list(only) == ['/odom']
    with pytest.raises(bags.BagError, match='exists already'):
        worlds[0].record_bag(paths[0])
    for world in worlds:  # all of them: a /simulator left on the graph misleads `record` next
        world.close()


def recording(probe, executor, path):
    """Start a 50 Hz simulator and a record of it into ``path``; return both once it records."""
    simulator = start('simulator', '--ros-args', '-p', 'dt:=0.02')
    recorder = start('record', '--ros-args', '-p', f'output:={path}')

    def subscribed():
        return any(i.node_name == 'record' for i in probe.get_subscriptions_info_by_topic(
            '/odom'))
    if not spin_until(executor, subscribed, timeout=30.0):
        err = stop(recorder)[1][-2000:]
        stop(simulator)
        raise AssertionError(f'record never subscribed to /odom: {err}')
    return simulator, recorder


def test_record_executable_records_the_simulator(tmp_path, probe, executor):
    """record: the simulator's topics found on the graph; SIGINT finishes the bag, exit 0."""
    path = str(tmp_path / 'live')
    seen = []
    probe.create_subscription(Odometry, '/odom', seen.append, 1000)
    simulator, recorder = recording(probe, executor, path)
    try:
        count = len(seen)
        assert spin_until(executor, lambda: len(seen) > count + 25, timeout=30.0)
        code, err = stop(recorder)
        assert code == 0, err
        assert 'record: wrote' in err and 'Traceback' not in err
    finally:
        if recorder.poll() is None:
            stop(recorder)
        stop(simulator)
    info = metadata(path)
    assert info['storage_identifier'] == 'mcap'
    topics = {t['topic_metadata']['name'] for t in info['topics_with_message_count']}
    assert {'/odom', '/cmd_vel', '/initialpose'} <= topics
    recorded = deserialized([m for m in bags.read(path) if m[0] == '/odom'], Odometry)
    assert len(recorded) >= 20

    def stamp(m):
        return m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
    by_stamp = {stamp(m): m for m in seen}
    low, high = min(by_stamp), max(by_stamp)
    overlap = [m for _, m in recorded if low <= stamp(m) <= high]  # both were listening
    assert len(overlap) > 25 and all(by_stamp.get(stamp(m)) == m for m in overlap)
    receive = [stamp for stamp, _ in recorded]
    assert receive == sorted(receive)


def streamed(path):
    """
    Return [(topic, log time ns)] of every message an MCAP file holds, read record by record.

    The MCAP project's own StreamReader, as ``mcap recover`` reads a file whose writer died: it
    stops at the first record cut short.
    """
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader
    topics, found = {}, []
    with open(path, 'rb') as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    found.append((topics[record.channel_id], record.log_time))
        except Exception:  # noqa: B902 - a record cut short by the kill ends the file
            pass
    return found


def test_a_recording_killed_outright_keeps_all_but_its_last_second(tmp_path, probe, executor):
    """A record killed by SIGKILL: its .mcap reads by records to within a second of the kill."""
    import time
    path = tmp_path / 'killed'
    seen = []
    probe.create_subscription(Odometry, '/odom', lambda m: seen.append(time.time_ns()), 1000)
    simulator, recorder = recording(probe, executor, path)
    try:
        count = len(seen)
        assert spin_until(executor, lambda: len(seen) > count + 150, timeout=30.0)
        killed_ns = time.time_ns()
        recorder.kill()
        recorder.communicate(timeout=20.0)
    finally:
        if recorder.poll() is None:
            recorder.kill()
        stop(simulator)
    assert not (path / 'metadata.yaml').exists()  # it had no time to finish: only the .mcap
    odom = [stamp for topic, stamp in streamed(path / 'killed.mcap') if topic == '/odom']
    assert odom, 'nothing of /odom could be read'
    assert odom[-1] >= killed_ns - 1.0e9, (killed_ns - odom[-1]) * 1e-9
    # nothing missing before: every message the probe had by then is there (50 Hz, both heard)
    span = [t for t in seen if odom[0] <= t <= odom[-1]]
    assert len(odom) >= len(span) - 5 and len(span) > 50, (len(odom), len(span))


def test_record_refuses_bad_output_and_types(tmp_path):
    """An existing or unwritable output, an unknown type: one line, exit 2."""
    from helpers import run_installed
    existing = tmp_path / 'old'
    existing.mkdir()
    code, _, err = run_installed('record', '--ros-args', '-p', f'output:={existing}')
    assert code == 2 and 'exists already' in err and err.count('\n') == 1, err
    code, _, err = run_installed('record', '--ros-args', '-p', 'output:=/proc/bag')
    assert code == 2 and 'cannot create /proc/bag' in err and 'Traceback' not in err
    code, _, err = run_installed('record', '--ros-args', '-p', '"output:=\'\'"')
    assert code == 2 and "'output': must name" in err, err
    code, _, err = run_installed('record', '--ros-args', '-p', 'output:=')
    assert code == 2 and 'bad ROS arguments' in err and 'Traceback' not in err
    simulator = start('simulator')
    try:
        code, _, err = run_installed(
            'record', '--ros-args', '-p', f'output:={tmp_path / "action"}',
            '-p', "topics:=['/simulator/simulate_steps/_action/feedback']", timeout=60)
    finally:
        stop(simulator)
    assert code == 2 and 'SimulateSteps_FeedbackMessage' in err and 'Traceback' not in err


def test_record_follows_topics_as_they_appear(make_node, executor, tmp_path):
    """The record node: a robot spawned later is recorded too; the bag closes on destroy."""
    from mobile_robot_kinematics.ros.recorder_node import RecorderNode
    from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
    # A namespace of its own: another test's simulator process may linger on the graph.
    sim = make_node(SimulatorNode, namespace='grow', dt=0.02)
    path = str(tmp_path / 'growing')
    recorder = make_node(RecorderNode, output=path, simulator='/grow/simulator')
    assert spin_until(executor, lambda: '/grow/odom' in recorder._recorded, timeout=20.0)
    reply = sim.spawn_entity('scout', (1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                             uri='model://mobile_robot_kinematics/body')
    assert reply.code.value == 'OK'
    assert spin_until(executor, lambda: recorder.bag.counts.get('/grow/scout/odom', 0) >= 5,
                      timeout=20.0)
    executor.remove_node(recorder)
    recorder.destroy_node()
    scout = deserialized([m for m in bags.read(path) if m[0] == '/grow/scout/odom'], Odometry)
    assert len(scout) >= 5 and scout[0][1].header.frame_id == 'scout/odom'
    assert scout[0][1].pose.pose.position.x == 1.0


def test_simulate_in_a_world_writes_its_map_and_scans(tmp_path):
    """The simulate tool in a world: /map once, a /scan every 0.1 s as the simulator casts."""
    import numpy as np
    from mobile_robot_kinematics.core.scan import beam_angles, cast_grid
    from mobile_robot_kinematics.core.simulation import simulate
    from mobile_robot_kinematics.resources import load
    from mobile_robot_kinematics.tools.simulate_cli import main
    from nav_msgs.msg import OccupancyGrid
    from sensor_msgs.msg import LaserScan
    world = 'package://mobile_robot_kinematics/worlds/room.yaml'
    path = str(tmp_path / 'room_run')
    assert run_main(main, '--zeta', '0.4', '0', '0.3', '--eta0', '0', '0', '0', '--dt', '0.05',
                    '--t-final', '3', '--world', world, '--bag', path, '--quiet') == 0
    messages = bags.read(path)
    (grid_msg,) = deserialized([m for m in messages if m[0] == '/map'], OccupancyGrid)
    grid = load(world)
    assert grid_msg[1].info.width == grid.width and list(grid_msg[1].data) == \
        grid.data.ravel().tolist()
    scans = deserialized([m for m in messages if m[0] == '/scan'], LaserScan)
    assert [stamp for stamp, _ in scans] == [k * 10 ** 8 for k in range(31)]
    run = simulate((0.4, 0.0, 0.3), (0.0, 0.0, 0.0), 0.05, 3.0)
    beams = beam_angles(-math.pi, math.pi, 0.0261)
    for (stamp, scan), eta in zip(scans, run.eta[::2]):
        expected = cast_grid(grid, [eta[0]], [eta[1]], ([eta[2]], beams), 30.0)[0]
        assert np.array_equal(np.asarray(scan.ranges), expected.astype(np.float32))
        assert scan.header.frame_id == 'base_scan' and len(scan.ranges) == 241
    assert run_main(main, '--world', str(tmp_path / 'none.yaml'), '--bag',
                    str(tmp_path / 'b2')) == 2


def test_the_kits_bag_holds_the_scans(context, tmp_path):
    """record_bag in a world: every scan the robot cast, as its kit handle read it."""
    import numpy as np
    from mobile_robot_kinematics.testing import SimWorld
    from sensor_msgs.msg import LaserScan
    world = SimWorld(context)
    world.load_world('package://mobile_robot_kinematics/worlds/room.yaml')
    robot = world.add_robot(cmd_timeout=0.0)
    robot.node.plant.command(0, (0.3, 0.0, 0.2), None)
    world.advance(2.0)
    last = robot.scan.copy()
    world.record_bag(str(tmp_path / 'kit_world'))
    world.close()
    scans = deserialized([m for m in bags.read(str(tmp_path / 'kit_world')) if m[0] == '/scan'],
                         LaserScan)
    assert len(scans) >= 20
    assert np.array_equal(np.asarray(scans[-1][1].ranges, np.float32), last)


def test_record_takes_the_scans_of_a_world(tmp_path, probe, executor):
    """The record executable beside a simulator in a world: its scans (sensor QoS) and map."""
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import LaserScan
    simulator = start('simulator', '--ros-args', '-p', 'dt:=0.05', '-p',
                      'world:=package://mobile_robot_kinematics/worlds/room.yaml')
    path = str(tmp_path / 'world_bag')
    recorder = start('record', '--ros-args', '-p', f'output:={path}')
    try:
        def recording():
            return any(i.node_name == 'record' for i in probe.get_subscriptions_info_by_topic(
                '/scan'))
        if not spin_until(executor, recording, timeout=30.0):
            raise AssertionError(f'record never subscribed to /odom: {stop(recorder)[1][-2000:]}')
        seen = []
        probe.create_subscription(LaserScan, '/scan', seen.append, qos_profile_sensor_data)
        assert spin_until(executor, lambda: len(seen) > 5, timeout=30.0)
        code, err = stop(recorder)
        assert code == 0, err
    finally:
        if recorder.poll() is None:
            stop(recorder)
        stop(simulator)
    topics = {t['topic_metadata']['name'] for t in metadata(path)['topics_with_message_count']}
    assert {'/scan', '/map', '/odom'} <= topics
    scans = deserialized([m for m in bags.read(path) if m[0] == '/scan'], LaserScan)
    assert len(scans) >= 5 and len(scans[-1][1].ranges) == 241
