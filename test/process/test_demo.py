"""The demo, as `make demo` runs it: two node processes, one lap, a summary, no leftovers."""

import os
import subprocess

from helpers import installed, REPO
from PIL import Image


def test_demo_closed_loop_one_short_lap(tmp_path):
    """A 10 s circle lap: exit 0, a summary under 1 cm RMS, the plot, both nodes exit 0."""
    out = tmp_path / 'demo'
    command = (f'source install/setup.bash && exec {installed("demo")} --skip-lecture '
               f'--skip-fleet --skip-world --trajectory circle --period 10 --output {out}')
    done = subprocess.run(['bash', '-c', command], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'nodes stopped with exit codes [0, 0, 0]' in done.stdout  # and the recorder
    from mobile_robot_kinematics.ros.bags import read
    from rclpy.serialization import deserialize_message
    from nav_msgs.msg import Odometry
    odom = [deserialize_message(data, Odometry)
            for topic, _, _, data in read(str(out / 'closed_loop_bag')) if topic == '/odom']
    assert len(odom) > 50 and odom[-1].header.frame_id == 'odom'  # the lap at dt 0.1 s
    summary = next(line for line in done.stdout.splitlines() if line.startswith('one lap'))
    rms_mm = float(summary.split('RMS ')[1].split(' mm')[0])
    assert rms_mm < 10.0, summary
    with Image.open(out / 'closed_loop.png') as image:
        assert image.format == 'PNG'
    pids = [line.split('pids ')[1].split(')')[0].split(', ')
            for line in done.stdout.splitlines() if 'pids ' in line][0]
    for pid in pids:
        assert not os.path.exists(f'/proc/{pid}') or open(f'/proc/{pid}/stat').read().split()[2] \
            == 'Z', f'process {pid} left behind'


def test_demo_fleet_run(tmp_path):
    """The demo's fleet part, 9 robots and a 5 s lap: its summary, fleet.png, fleet.gif."""
    from mobile_robot_kinematics.ros.node_common import executable_path
    from mobile_robot_kinematics.tools.demo import stop_nodes
    from mobile_robot_kinematics.tools.fleet_demo import fleet_run
    assert fleet_run(str(tmp_path), True, executable_path, stop_nodes, count=9, period=5.0) == 0
    log = (tmp_path / 'fleet_controller.log').read_text()
    summary = next(line for line in log.splitlines() if 'finished: 9 robots' in line)
    # Real time at 1.3 m/s on a shared machine: 3 mm when quiet, up to 4 cm measured while
    # other processes start and stop; robots that did not track would be 0.5 m off. Precision is
    # tested in lock-step and offline (test_fleet_nodes, test_fleet_tracker).
    assert float(summary.split('RMS ')[1].split(' mm')[0]) < 100.0, summary
    with Image.open(tmp_path / 'fleet.png') as image:
        assert image.format == 'PNG'
    with Image.open(tmp_path / 'fleet.gif') as image:
        assert image.n_frames > 10  # 60 drawn; Pillow merges frames that do not change


def test_demo_world_run(tmp_path, capsys):
    """The demo's world part, 6 s: the robots drive by their scans and stop; world.png."""
    from mobile_robot_kinematics.ros.node_common import executable_path
    from mobile_robot_kinematics.tools.demo import stop_nodes
    from mobile_robot_kinematics.tools.world_demo import nodes_run
    assert nodes_run(str(tmp_path), executable_path, stop_nodes, seconds=6.0) == 0
    said = capsys.readouterr().out
    # in 6 s the pair (4.2 s) and the first at a rack (4.9 s) have stopped
    assert int(said.split('on the warehouse, ')[1].split(' stopped')[0]) >= 3, said
    with Image.open(tmp_path / 'world.png') as image:
        assert image.format == 'PNG'
    log = (tmp_path / 'world_simulator.log').read_text()
    assert 'robot1' in log and 'Traceback' not in log
