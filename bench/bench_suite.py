"""
Benchmark 11: the quick loop, ``make test-core`` (the modules that declare pytestmark core).

Its wall time and test count, the median of three runs; no baseline: this is the time a
developer waits, said with the machine it was measured on.
"""

import os
import re
import statistics
import subprocess
import sys
import time

from common import ros_environment, table

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def core_rows(repeats=3):
    """Run pytest -m core ``repeats`` times; one row: tests passed, median wall time."""
    walls, passed = [], None  # -P: the installed package, not the one in the folder
    for _ in range(repeats):
        start = time.monotonic()
        done = subprocess.run([sys.executable, '-P', '-m', 'pytest', 'test', '-m', 'core', '-q',
                               '-p', 'no:cacheprovider'], cwd=REPO, env=ros_environment(),
                              capture_output=True, text=True, timeout=600)
        walls.append(time.monotonic() - start)
        if done.returncode:
            raise RuntimeError('make test-core failed:\n' + done.stdout[-3000:])
        passed = int(re.search(r'(\d+) passed', done.stdout).group(1))
        print(f'  pytest -m core: {passed} passed in {walls[-1]:.1f} s', file=sys.stderr)
    return table(['what', 'tests', 'wall time [s] (median)', 'rclpy loaded'],
                 [['make test-core (pytest test -m core)', str(passed),
                   f'{statistics.median(walls):.1f}', 'no (the session fails if it is)']])


if __name__ == '__main__':
    print(core_rows())
