"""Helpers shared by the benchmarks: alternating timing, medians, machine facts, tables."""

import datetime
import os
import platform
import resource
import statistics
import subprocess
import sys
import time


def alternate(candidate, baseline, repeats):
    """Time candidate() and baseline() alternately ``repeats`` times; return the two medians."""
    a, b = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        candidate()
        a.append(time.perf_counter() - start)
        start = time.perf_counter()
        baseline()
        b.append(time.perf_counter() - start)
    return statistics.median(a), statistics.median(b)


def percentile(values, q):
    """Return the q-th percentile, q in 0..100, of a sequence (nearest rank)."""
    ordered = sorted(values)
    if not ordered:
        return float('nan')
    rank = max(0, min(len(ordered) - 1, int(round(q / 100.0 * (len(ordered) - 1)))))
    return ordered[rank]


def machine():
    """Return a dict of the facts a figure depends on."""
    cpu = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as stream:
            for line in stream:
                if line.startswith('model name'):
                    cpu = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    import numpy
    try:
        version = subprocess.run(
            [sys.executable, '-m', 'pip', 'show', 'ros-jazzy-rclpy'], capture_output=True,
            text=True, timeout=60).stdout
        rclpy_version = next((line.split(':', 1)[1].strip() for line in version.splitlines()
                              if line.startswith('Version')), 'system (apt)')
    except (OSError, subprocess.SubprocessError):
        rclpy_version = 'unknown'
    return {
        'date': datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC'),
        'cpu': cpu,
        'cores': os.cpu_count(),
        'python': platform.python_version(),
        'numpy': numpy.__version__,
        'rclpy': rclpy_version,
    }


def table(header, rows):
    """Return a Markdown table."""
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(str(cell) for cell in row) + ' |' for row in rows]
    return '\n'.join(lines)


def ros_environment():
    """Return the environment for benchmark processes: loopback only, a domain of its own."""
    env = os.environ.copy()
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
    return env


def spin_measured(executor, warmup, seconds, reset, step=0.05):
    """Spin ``warmup`` s, call reset(), spin ``seconds`` s; return (CPU fraction, wall s)."""
    end = time.monotonic() + warmup
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=step)
    reset()
    usage0, wall0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
    end = wall0 + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=step)
    usage1, wall1 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
    cpu = usage1.ru_utime - usage0.ru_utime + usage1.ru_stime - usage0.ru_stime
    return cpu / (wall1 - wall0), wall1 - wall0
