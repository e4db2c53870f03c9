"""Run every benchmark, print one report and write it to bench/RESULTS.md (``make bench``)."""

import argparse
import os
import sys
import time

import bench_clock
import bench_closed_loop
import bench_commands
import bench_core
import bench_fleet
import bench_kit
import bench_latency
import bench_nav2
import bench_nodes
import bench_record
import bench_scan
import bench_suite
import bench_tracker
import bench_world
from common import machine

HERE = os.path.dirname(os.path.abspath(__file__))


def replace_sections(path, sections, facts, only):
    """Return the report at path with ``sections`` measured now in place of (or after) theirs."""
    with open(path) as stream:
        text = stream.read()
    for title, run in sections:
        print(f'{title} ...', file=sys.stderr)
        body = (f"## {title}\n\n(measured {facts['date']} with `make bench BENCH_ARGS=--only="
                f'{only}`, after the sections above)\n\n{run()}\n\n')
        head = f'## {title}\n'
        if head in text:
            begin = text.index(head)
            end = text.find('\n## ', begin + len(head))
            end = len(text) if end < 0 else end + 1
            text = text[:begin] + body + text[end:]
        else:
            tail = text.rfind('Total benchmark time')
            text = text[:tail] + body + text[tail:] if tail >= 0 else text + body
    return text


def main():
    """Run the benchmarks in order and write the report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--duration', type=float, default=3.0,
                        help='seconds per node run (the issue asks 20; 3 keeps make bench short)')
    parser.add_argument('--output', default=os.path.join(HERE, 'RESULTS.md'))
    parser.add_argument('--only', default='', help='run only the sections whose numbers start '
                        'with this (e.g. 12), replacing them in the existing report')
    args = parser.parse_args()
    start = time.monotonic()
    facts = machine()
    sections = [
        ("1. Offline simulation: simulate() vs the lecture's per-step loop (Euler, dt = 0.01)",
         bench_core.simulation_rows),
        ('2. One integration step, the scalar path the simulator node calls per tick',
         bench_core.step_rows),
        ("2b. One tick of the time rules: plant.advance beside today's per-tick path",
         bench_core.tick_rows),
        ('2c. One tick of the tracker (one robot, 1000 robots) beside the code before the rework',
         bench_tracker.tracker_rows),
        (f'3. Simulator node vs a bare Odometry-publishing node ({args.duration:g} s per run)',
         lambda: bench_nodes.node_rows(args.duration)),
        ('3b. One command beside one tick: the simulator callbacks, called directly',
         bench_commands.command_rows),
        ('4. Command-to-odometry latency', bench_latency.latency_rows),
        (f'5a. Controller node CPU at dt = 0.01 ({args.duration:g} s)',
         lambda: bench_nodes.controller_rows(args.duration)),
        ('5b. Closed-loop tracking of the figure8 (1 m, 20 s)', bench_closed_loop.tracking_rows),
        (f'6. Scale: N simulators in one process at dt = 0.02 ({args.duration:g} s)',
         lambda: bench_nodes.scale_rows(args.duration)),
        ('7. The simulator as the clock: one figure8 lap, real time beside it',
         bench_clock.clock_rows),
        ('7a. A lock-step tick beside the floor (a bare Odometry-out, Twist-back round trip)',
         bench_clock.floor_rows),
        ('7b. A tick of the pytest kit with a user node from outside, beside its floor (each '
         'alone in a process)', bench_kit.kit_rows),
        ('7c-7e. A lock-step tick, a 1000-robot tick and 1000 robots scanning, beside the code '
         'before issue 35', bench_kit.world_rows),
        ('8. Fleet: many robots in one simulator process (EventsExecutor)',
         bench_fleet.fleet_rows),
        ('9a. Spawn and delete one robot (simulation_interfaces) beside a service round trip',
         bench_world.spawn_rows),
        ('9b. StepSimulation of 1000 ticks beside 1000 lock-step ticks played',
         bench_world.step_rows),
        ('10a. Recording odometry at 100 Hz (the record executable) beside the simulator',
         bench_record.record_rows),
        ('10b. Bag writes: our writer beside the rosbags library', bench_record.write_rows),
        ('10c. The live view (foxglove) with one client at 50 Hz beside the simulator',
         bench_record.live_view_rows),
        ('11. The quick loop: make test-core', bench_suite.core_rows),
        ('12a. The scan cast alone and the contact check (warehouse, 1000 robots)',
         bench_scan.cast_rows),
        ('12b. 100 robots scanning at 10 Hz on the warehouse in real time, beside no scans',
         bench_scan.fleet_rows),
        ('12c. One robot on the room beside nav2_loopback_sim 1.3.13 doing the same',
         bench_scan.peer_rows),
        ('13a. A Nav2 fleet: ten namespaced robots in one process beside one nav2_loopback_sim',
         bench_nav2.ten_rows),
        ('13b. A hundred namespaced robots at 10 Hz in real time', bench_nav2.hundred_rows),
    ]
    report = ['# Benchmark results', '',
              f"Measured {facts['date']} on {facts['cpu']} ({facts['cores']} cores); Python "
              f"{facts['python']}, numpy {facts['numpy']}, rclpy {facts['rclpy']}. "
              'Reproduce with `make bench`. Every speed beside its baseline was measured '
              'alternately in the same run; each time is a median over repeats.', '']
    if args.only:
        chosen = [(title, run) for title, run in sections if title.startswith(args.only)]
        text = replace_sections(args.output, chosen, facts, args.only)
    else:
        for title, run in sections:
            print(f'{title} ...', file=sys.stderr)
            report += [f'## {title}', '', run(), '']
        report.append(f'Total benchmark time: {time.monotonic() - start:.0f} s.')
        text = '\n'.join(report) + '\n'
    with open(args.output, 'w') as stream:
        stream.write(text)
    print(text)


if __name__ == '__main__':
    main()
