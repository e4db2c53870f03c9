"""
The robustness campaign (``make robustness``): fuzzing, parameters, time and process faults.

Every test records what it tried and what held in RESULTS; the session writes them to
test/robustness/RESULTS.md, which the README's Reliability section quotes.
"""

import json
import math
import os
import random
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time

from closed_form import constant_twist_pose
from geometry_msgs.msg import Twist, Vector3
from helpers import installed, overrides, REPO, spin_for, spin_until
import hostile
from mobile_robot_kinematics.core.plant import Plant, PlantConfig
from mobile_robot_kinematics.ros import controller_node, simulator_node
from mobile_robot_kinematics.ros.controller_node import ControllerNode
from mobile_robot_kinematics.ros.parameters import ParameterError
from mobile_robot_kinematics.ros.simulator_node import SimulatorNode
from nav_msgs.msg import Odometry
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from simulation_interfaces import srv as sim_srv
from std_srvs.srv import Trigger

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = {}


@pytest.fixture(scope='session', autouse=True)
def _write_results():
    """Write what the campaign tried and what held, after the session."""
    yield
    if not RESULTS:
        return
    lines = ['# Robustness campaign results', '',
             f"Run {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} with `make robustness`.",
             '', '| check | tried | held |', '|---|---|---|']
    lines += [f'| {name} | {tried} | {held} |' for name, (tried, held) in RESULTS.items()]
    # A partial run (-k ...) must not overwrite the committed results of a whole campaign.
    name = 'RESULTS.md' if len(RESULTS) >= 13 else 'RESULTS.partial.md'
    with open(os.path.join(HERE, name), 'w') as stream:
        stream.write('\n'.join(lines) + '\n')


def all_finite(msg):
    """Return True when every number of an Odometry or Twist is finite."""
    if isinstance(msg, Odometry):
        p, t = msg.pose.pose, msg.twist.twist
        values = [p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
                  p.orientation.z, p.orientation.w, t.linear.x, t.linear.y, t.angular.z]
        values += list(msg.pose.covariance) + list(msg.twist.covariance)
    else:
        values = [msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.x, msg.angular.y,
                  msg.angular.z]
    return all(math.isfinite(v) for v in values)


class Watch:
    """Subscribes to what the nodes publish and counts non-finite numbers."""

    def __init__(self, node, topics):
        """Subscribe (Odometry or Twist by topic name)."""
        self.counts = dict.fromkeys(topics, 0)
        self.bad = 0
        for topic in topics:
            msg_type = Twist if topic.endswith('cmd') else Odometry
            node.create_subscription(msg_type, topic, lambda m, t=topic: self._on(t, m), 100)

    def _on(self, topic, msg):
        if getattr(msg, 'child_frame_id', '') == 'fuzz':
            return  # the fuzzer's own odometry
        self.counts[topic] += 1
        if not all_finite(msg):
            self.bad += 1


def run_fuzzer(count, seed=1):
    """Start the fuzzer process (it waits for subscribers, then floods)."""
    return subprocess.Popen([sys.executable, os.path.join(HERE, 'fuzzer.py'), str(count),
                             str(seed)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=os.environ.copy())


def test_fuzz_in_process_nodes(make_node, probe, executor):
    """10,000 random and malformed messages at full speed into in-process nodes."""
    sim = make_node(SimulatorNode, dt=0.02, integration_method='exact')
    stamped = make_node(SimulatorNode, namespace='stamped', dt=0.02, cmd_vel_stamped=True)
    # The controller commands a topic of its own: cmd_vel itself carries the fuzzer's Twists.
    ctl = ControllerNode(context=probe.context, cli_args=['--ros-args', '-r', 'cmd_vel:=ctl_cmd'],
                         parameter_overrides=overrides(dt=0.02, loop=True))
    executor.add_node(ctl)
    watch = Watch(probe, ['odom', 'stamped/odom', 'ctl_cmd'])
    fuzzer = run_fuzzer(10000)
    start_ticks, start = sim.ticks, time.monotonic()
    while fuzzer.poll() is None and time.monotonic() - start < 120:
        executor.spin_once(timeout_sec=0.01)
    elapsed = time.monotonic() - start
    ticks = sim.ticks - start_ticks
    out, err = fuzzer.communicate()
    sent = json.loads(out.strip().splitlines()[-1])
    spin_for(executor, 0.5)
    client = probe.create_client(Trigger, '/simulator/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert spin_until(executor, future.done) and future.result().success
    refused = (sim.refused_commands + sim.refused_poses + stamped.refused_commands +
               ctl.refused_odometry + ctl.refused_paths + ctl.refused_commands)
    rate = ticks / (elapsed / 0.02)
    RESULTS['in-process fuzzing (simulator, stamped simulator, controller)'] = (
        f'{sum(sent.values())} messages ({", ".join(f"{k} {v}" for k, v in sent.items())})',
        f'{refused} refused and counted; tick rate {100 * rate:.1f} % of 50 Hz during the '
        f'flood; {watch.bad} non-finite numbers published in '
        f'{sum(watch.counts.values())} messages; nodes up')
    assert sum(sent.values()) == 10000
    assert watch.bad == 0
    assert all(math.isfinite(c) for c in sim.eta + stamped.eta)
    assert rate > 0.9
    assert sim.refused_commands > 0 and ctl.refused_odometry > 0 and ctl.refused_paths > 0


def test_fuzz_installed_executables(probe, executor):
    """The same flood against the installed simulator and controller processes."""
    command = 'source install/setup.bash && exec {} --ros-args -p dt:=0.02 {}'
    logs = [tempfile.TemporaryFile('w+') for _ in range(3)]  # a full pipe would block a node
    procs = [subprocess.Popen(['bash', '-c', command.format(installed(name), extra)], cwd=REPO,
                              stdout=subprocess.DEVNULL, stderr=log, text=True)
             for (name, extra), log in zip((
                 ('simulator', ''), ('controller', '-p loop:=true -r cmd_vel:=ctl_cmd'),
                 ('simulator', '-r __ns:=/stamped -p cmd_vel_stamped:=true')), logs)]
    try:
        watch = Watch(probe, ['odom', 'ctl_cmd'])
        assert spin_until(executor, lambda: watch.counts['odom'] > 10, timeout=30)
        fuzzer = run_fuzzer(10000, seed=2)
        while fuzzer.poll() is None:
            executor.spin_once(timeout_sec=0.01)
        sent = json.loads(fuzzer.communicate()[0].strip().splitlines()[-1])
        before = watch.counts['odom']
        spin_for(executor, 2.0)
        after_rate = (watch.counts['odom'] - before) / 2.0
        alive = [p.poll() is None for p in procs]
    finally:
        codes = []
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p, log in zip(procs, logs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            log.seek(0)
            codes.append((p.returncode, 'Traceback' in log.read()))
    RESULTS['fuzzing the installed executables'] = (
        f'{sum(sent.values())} messages into 3 processes',
        f'all alive: {all(alive)}; odom at {after_rate:.0f} Hz after the flood (50 expected); '
        f'{watch.bad} non-finite numbers; exits {[c for c, _ in codes]}')
    assert all(alive)
    assert watch.bad == 0
    assert 45 <= after_rate <= 55
    assert codes == [(0, False)] * 3


def bad_values(spec):
    """Return wrong values for a parameter: type, NaN, inf, range, empty and long arrays."""
    d = spec.default
    if isinstance(d, bool):
        return ['maybe', 1.0, 1, [True]]
    if isinstance(d, float):
        values = ['fast', True, 1, [1.0], math.nan, math.inf, -math.inf]
        if spec.low is not None:
            values += [spec.low - 1.0, spec.high * 10.0 + 1.0]
        return values
    if isinstance(d, int):
        return ['many', 1.5, True, [1], spec.low - 1, spec.high + 1]
    if spec.dynamic:  # a list that may be empty (initial_poses): any type reaches our check
        return ['abc', 1.0, [True] * 3, [math.nan] * 3, [math.inf] * 3]
    if isinstance(d, str):
        values = [5, 1.5, True]
        if spec.reason('#invalid#') is not None:
            values.append('#invalid#')
        if spec.name.endswith('frame_id'):
            values += ['', '/odom']
        return values
    n = len(d)
    lengths = [[0.0] * k for k in (n - 1, n + 1) if spec.reason([0.0] * k) is not None]
    return [[], *lengths, [1] * n, [math.nan] * n, [math.inf] * n, 'abc', 1.0]


def yaml_text(value):
    """Return a value as ``-p name:=VALUE`` text."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return {math.inf: '.inf', -math.inf: '-.inf'}.get(value, '.nan' if math.isnan(value)
                                                          else repr(value))
    if isinstance(value, list):
        return '[' + ', '.join(yaml_text(v) for v in value) + ']'
    if isinstance(value, str):
        return f"'{value}'" if value == '' or value.startswith('#') else value
    return str(value)


NODES = {'simulator': (simulator_node.SPECS, SimulatorNode),
         'controller': (controller_node.SPECS, ControllerNode)}


def test_every_parameter_refused_at_start_up():
    """Each wrong value, given as --ros-args -p, stops construction with the name, one line."""
    import rclpy
    from rclpy.context import Context
    tried = 0
    for node, (specs, node_class) in NODES.items():
        for spec in specs:
            for value in bad_values(spec):
                context = Context()
                rclpy.init(context=context, args=['x', '--ros-args', '-p',
                                                  f'{spec.name}:={yaml_text(value)}'],
                           signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
                try:
                    with pytest.raises(ParameterError) as error:
                        node_class(context=context).destroy_node()
                    message = str(error.value)
                    assert message.startswith(f"parameter '{spec.name}'"), message
                    assert '\n' not in message
                    tried += 1
                finally:
                    context.try_shutdown()
    RESULTS['wrong start-up parameters (in-process, through rcl)'] = (
        f'{tried} values over every parameter of both nodes',
        'each refused with the parameter named, in one line')


@pytest.mark.parametrize('name, value', [('dt', 'abc'), ('dt', '.nan'), ('dt', '-.inf'),
                                         ('initial_pose', '[]'), ('gains', '[1.0]')])
def test_wrong_start_up_parameter_in_a_process(name, value):
    """The installed executables: exit 2, one line naming the parameter, no traceback."""
    executable = 'controller' if name == 'gains' else 'simulator'
    done = subprocess.run(['bash', '-c', f'source install/setup.bash && exec '
                           f'{installed(executable)} --ros-args -p "{name}:={value}"'],
                          cwd=REPO, capture_output=True, text=True, timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"{executable}: parameter '{name}'")
    RESULTS.setdefault('wrong start-up parameters (processes)', [0, 'exit 2, one line'])
    RESULTS['wrong start-up parameters (processes)'][0] += 1


def test_every_parameter_refused_at_run_time(make_node, probe, executor):
    """Each wrong value through the parameter service: refused, node alive, old value kept."""
    tried = 0
    for node, (specs, node_class) in NODES.items():
        instance = make_node(node_class)
        client = probe.create_client(SetParameters, f'/{node}/set_parameters')
        assert client.wait_for_service(timeout_sec=5.0)
        for spec in specs:
            old = instance.get_parameter(spec.name).value
            for value in bad_values(spec):
                if value == []:
                    continue  # an empty list has no type: rcl cannot even send it as a value
                request = SetParameters.Request(
                    parameters=[Parameter(spec.name, value=value).to_parameter_msg()])
                future = client.call_async(request)
                assert spin_until(executor, future.done)
                result = future.result().results[0]
                assert not result.successful, (spec.name, value)
                assert instance.get_parameter(spec.name).value == old
                tried += 1
    RESULTS['wrong run-time parameters (parameter service)'] = (
        f'{tried} values', 'each refused with a reason, old value kept, node alive')


def test_random_clock_faults(make_node, probe, executor):
    """Sim time that jumps back, stalls and leaps: no NaN, no step beyond max_catchup."""
    sim = make_node(SimulatorNode, use_sim_time=True, cmd_timeout=0.0, max_catchup=1.0,
                    integration_method='exact')
    pub = probe.create_publisher(Clock, '/clock', 10)
    cmd = probe.create_publisher(Twist, 'cmd_vel', 10)
    rng = random.Random(4)
    t = 100.0
    worst = 0.0
    events = 0
    for _ in range(300):
        kind = rng.choice(['tick', 'tick', 'tick', 'stall', 'back', 'leap', 'command'])
        if kind == 'command':
            cmd.publish(Twist(linear=Vector3(x=rng.uniform(-2, 2), y=rng.uniform(-2, 2)),
                              angular=Vector3(z=rng.uniform(-3, 3))))
            spin_for(executor, 0.01)
            continue
        t = {'tick': t + 0.1, 'stall': t, 'back': max(1.0, t - rng.uniform(0.1, 50)),
             'leap': t + rng.uniform(1.0, 100.0)}[kind]
        before = sim.eta
        pub.publish(Clock(clock=Time(seconds=t).to_msg()))
        spin_until(executor, lambda: abs(sim.get_clock().now().nanoseconds * 1e-9 - t) < 1e-6,
                   timeout=2.0)
        spin_for(executor, 0.01)
        moved = math.hypot(sim.eta[0] - before[0], sim.eta[1] - before[1])
        worst = max(worst, moved)
        events += 1
        assert all(math.isfinite(c) for c in sim.eta)
        assert moved <= 2.0 * math.sqrt(2) * 1.0 + 1e-9  # speed x max_catchup
    RESULTS['sim time faults (ticks, stalls, jumps back, leaps)'] = (
        f'{events} clock events with random commands',
        f'pose finite; largest move in one event {worst:.3f} m (bound: speed x max_catchup '
        '= 2.83 m)')


def test_one_simulated_hour_exact():
    """360,000 ticks of 10 ms (one hour at 100 Hz) of the plant: within 1e-6 m, psi wrapped."""
    plant = Plant(PlantConfig(integration_method='exact', dt=0.01, cmd_timeout=0.0))
    zeta = (0.5, 0.1, 0.2)
    plant.command(0, zeta, 0)
    start = time.monotonic()
    for k in range(1, 360001):
        plant.advance(k * 10_000_000)
        assert -math.pi < plant.eta[0, 2] <= math.pi
    wall = time.monotonic() - start
    exact = constant_twist_pose((0.0, 0.0, 0.0), zeta, [3600.0])[0]
    error = math.hypot(plant.eta[0, 0] - exact[0], plant.eta[0, 1] - exact[1])
    RESULTS['one simulated hour at 100 Hz (exact)'] = (
        '360,000 steps', f'final position error {error:.1e} m, heading always in (-pi, pi] '
        f'({wall:.0f} s wall)')
    assert error < 1e-6


def _rss_kb():
    with open('/proc/self/status') as stream:
        return next(int(line.split()[1]) for line in stream if line.startswith('VmRSS:'))


def test_memory_flat_over_100k_ticks(make_node, probe, executor):
    """The running node at 1 kHz: RSS after 100,000 more ticks within 2 MB of before."""
    sim = make_node(SimulatorNode, dt=0.001, cmd_timeout=0.0)
    cmd = probe.create_publisher(Twist, 'cmd_vel', 10)
    cmd.publish(Twist(linear=Vector3(x=0.1), angular=Vector3(z=0.1)))
    assert spin_until(executor, lambda: sim.ticks > 10000, timeout=60)
    before, ticks = _rss_kb(), sim.ticks
    assert spin_until(executor, lambda: sim.ticks > ticks + 100000, timeout=200)
    after = _rss_kb()
    RESULTS['memory over 100,000 ticks of the running simulator'] = (
        '100,000 ticks at dt = 0.001 s', f'RSS {before / 1024:.1f} MB -> {after / 1024:.1f} MB')
    assert after - before < 2048
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss > 0


@pytest.mark.parametrize('executable', ['simulator', 'controller'])
def test_signals_at_random_moments_of_start_up(executable):
    """
    SIGINT / SIGTERM at random times 0.15 to 2 s after launch: documented codes only.

    Not earlier: in the first tens of milliseconds the interpreter itself is still importing
    its site module, and a SIGINT there makes CPython print its own fatal error.
    """
    rng = random.Random(executable)
    outcomes = {}
    for trial in range(12):
        sig = rng.choice([signal.SIGINT, signal.SIGTERM])
        process = subprocess.Popen([installed(executable), '--ros-args', '-p', 'dt:=0.02'],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                   text=True, env=os.environ.copy())
        time.sleep(rng.uniform(0.15, 2.0))
        process.send_signal(sig)
        _, err = process.communicate(timeout=20)
        assert 'Traceback' not in err, err
        # 0: clean shutdown; 130: Ctrl-C while still importing; -15: SIGTERM before rclpy's
        # handler was installed (the default action).
        assert process.returncode in (0, 130, -signal.SIGTERM), (sig, process.returncode, err)
        key = f'{signal.Signals(sig).name}->{process.returncode}'
        outcomes[key] = outcomes.get(key, 0) + 1
    RESULTS[f'signals during {executable} start-up'] = (
        '12 random SIGINT/SIGTERM 0.15-2 s after launch',
        'no traceback; exits ' + ', '.join(f'{k} x{v}' for k, v in sorted(outcomes.items())))


def test_signals_during_the_demo():
    """SIGINT / SIGTERM to the demo at random moments: no traceback, no node left behind."""
    rng = random.Random(9)
    outcomes = []
    for trial in range(4):
        sig = rng.choice([signal.SIGINT, signal.SIGTERM])
        process = subprocess.Popen(
            [installed('demo'), '--skip-lecture', '--period', '30', '--output',
             os.path.join('/tmp', f'mrk-demo-{os.getpid()}-{trial}')],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ.copy())
        time.sleep(rng.uniform(1.0, 6.0))
        process.send_signal(sig)
        out, err = process.communicate(timeout=30)
        assert 'Traceback' not in err, err
        pids = [int(pid) for pid in re.findall(r'started \w+ \(pid (\d+)\)', out)]
        time.sleep(0.5)
        left = [pid for pid in pids if os.path.exists(f'/proc/{pid}') and
                open(f'/proc/{pid}/stat').read().split()[2] != 'Z']
        assert not left, f'nodes left behind: {left}'
        outcomes.append(f'{signal.Signals(sig).name}->{process.returncode}')
    RESULTS['signals during the demo'] = ('4 random SIGINT/SIGTERM while the nodes run',
                                          'no node left behind, no traceback; exits '
                                          + ', '.join(outcomes))


def test_controller_survives_a_simulator_restart(probe, executor):
    """Kill the simulator process: zero commands during the outage, tracking after restart."""
    lib = [installed('simulator'), '--ros-args', '-p', 'dt:=0.02']
    sim = subprocess.Popen(lib, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctl = subprocess.Popen([installed('controller'), '--ros-args', '-p', 'dt:=0.02', '-p',
                            'loop:=true'], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True)
    commands = []
    probe.create_subscription(Twist, 'cmd_vel', commands.append, 100)
    try:
        assert spin_until(executor, lambda: any(c.linear.x > 0.1 for c in commands), 30)
        sim.kill()
        sim.wait()
        commands.clear()
        spin_for(executor, 1.5)
        zeros = [c for c in commands if c.linear.x == 0.0 and c.angular.z == 0.0]
        assert zeros and commands[-1].linear.x == 0.0
        sim = subprocess.Popen(lib, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        commands.clear()
        assert spin_until(executor, lambda: any(abs(c.linear.x) > 0.05 for c in commands), 30)
    finally:
        sim.send_signal(signal.SIGINT)
        sim.wait(timeout=20)
        ctl.send_signal(signal.SIGINT)
        _, err = ctl.communicate(timeout=20)
    assert ctl.returncode == 0 and 'Traceback' not in err
    assert 'no odometry for' in err and 'odometry is back' in err
    RESULTS['controller through a simulator kill -9 and restart'] = (
        '1 outage', 'zero commands during it, one warning, tracking resumed, clean exit')


def test_two_suites_at_once():
    """Two runs of the simulator tests side by side on one machine both pass."""
    command = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
               os.path.join(REPO, 'test', 'ros', 'test_simulator_node.py'), '-k', 'not stalled']
    env = os.environ.copy()
    env.pop('ROS_DOMAIN_ID', None)
    runs = [subprocess.Popen(command, cwd=os.path.join(REPO, 'test'), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, env=env) for _ in range(2)]
    outputs = [run.communicate(timeout=600)[0] for run in runs]
    codes = [run.returncode for run in runs]
    RESULTS['two test runs at once'] = ('2 concurrent runs of test_simulator_node.py',
                                        f'exit codes {codes} (each in a domain of its own)')
    assert codes == [0, 0], outputs


def _start_simulator(*params):
    """Start the installed simulator (exec'd by bash, so its pid is the simulator's)."""
    args = ' '.join(f'-p {p}' for p in params)
    return subprocess.Popen(['bash', '-c', f'source install/setup.bash && exec '
                             f'{installed("simulator")} --ros-args {args}'], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _start_up(world):
    """Return (exit code, stderr, wall s, peak RSS MB) of a simulator start on ``world``."""
    began = time.monotonic()
    process = _start_simulator(f'world:={world}')
    err = process.stderr.read()
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    return process.returncode, err, time.monotonic() - began, usage.ru_maxrss / 1024


def test_hostile_worlds_at_start_up(tmp_path):
    """Every hostile world as world:=, alternated with a start on a missing file."""
    cases = hostile.files(str(tmp_path))
    plain, worst_time, worst_rss = [], (0.0, ''), (0.0, '')
    for case in cases:
        code, err, took, rss = _start_up(str(tmp_path / 'missing.yaml'))
        assert code == 2 and 'cannot be read' in err, err
        plain.append((took, rss))
        code, err, took, rss = _start_up(case.uri)
        assert code == 2 and err.count('\n') == 1 and case.words in err, (case.name, err)
        worst_time = max(worst_time, (took - plain[-1][0], case.name))
        worst_rss = max(worst_rss, (rss - plain[-1][1], case.name))
    plain_time = sorted(t for t, _ in plain)[len(plain) // 2]
    plain_rss = sorted(r for _, r in plain)[len(plain) // 2]
    RESULTS['hostile worlds at start-up (world:=)'] = (
        f'{len(cases)} cases ({", ".join(c.name for c in cases)}), each after a start on a '
        'missing file',
        f'each one line and exit 2; a missing file: {plain_time:.2f} s, peak RSS '
        f'{plain_rss:.0f} MB (medians); the slowest case {worst_time[0]:+.2f} s '
        f'({worst_time[1]}), the most memory {worst_rss[0]:+.1f} MB ({worst_rss[1]})')
    assert worst_time[0] < 1.0 and worst_rss[0] < 50.0


def _peak_rss_mb(pid):
    with open(f'/proc/{pid}/status') as stream:
        return next(int(line.split()[1]) for line in stream if line.startswith('VmHWM')) / 1024


def test_hostile_requests_back_to_back(tmp_path, probe, executor):
    """20 hostile load_world requests back to back to a 10 Hz simulator: no tick missed."""
    cases = hostile.files(str(tmp_path))[:20]
    process = _start_simulator('dt:=0.1')
    stamps = []
    probe.create_subscription(
        Odometry, 'odom', lambda m: stamps.append(Time.from_msg(m.header.stamp).nanoseconds),
        100)
    client = probe.create_client(sim_srv.LoadWorld, '/simulator/load_world')
    try:
        assert client.wait_for_service(timeout_sec=20.0)
        assert spin_until(executor, lambda: len(stamps) > 10, timeout=20.0)
        base_rss = _peak_rss_mb(process.pid)
        replies = []
        for uri in [str(tmp_path / 'missing.yaml')] * 5:  # a plain refused request
            began = time.monotonic()
            future = client.call_async(sim_srv.LoadWorld.Request(uri=uri))
            assert spin_until(executor, future.done, timeout=20.0)
            replies.append(time.monotonic() - began)
        plain = sorted(replies)[2]
        first = len(stamps)
        began = time.monotonic()
        futures = []
        for case in cases:  # each sent as the one before is answered
            futures.append(client.call_async(sim_srv.LoadWorld.Request(uri=case.uri)))
            assert spin_until(executor, futures[-1].done, timeout=20.0), case.name
        took = time.monotonic() - began
        spin_for(executor, 1.0)
        window = stamps[first:]
        results = [f.result().result for f in futures]
        peak_rss = _peak_rss_mb(process.pid)
    finally:
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=20)
    gaps = [(b - a) / 1e8 for a, b in zip(window, window[1:])]
    missed = sum(round(g) - 1 for g in gaps if round(g) > 1)
    refused = sum(1 for result, case in zip(results, cases)
                  if result.result == getattr(sim_srv.LoadWorld.Response, case.code))
    RESULTS['hostile load_world requests back to back (a 10 Hz simulator)'] = (
        f"{len(cases)} requests, each sent when the one before was answered; the simulator's "
        'odometry heard throughout',
        f'{refused} refused with their codes; all answered in {took:.2f} s '
        f'({took / len(cases):.3f} s a request; a plain refused request {plain:.3f} s); '
        f'{missed} ticks missed of '
        f'{len(window) + missed}; peak RSS {base_rss:.0f} -> {peak_rss:.0f} MB')
    assert refused == len(cases) and missed == 0 and 'Traceback' not in err
    assert took / len(cases) < plain + 1.0 and peak_rss - base_rss < 50.0
