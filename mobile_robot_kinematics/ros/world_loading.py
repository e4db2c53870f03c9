"""
Worlds from files for the simulator's services: loaded off the executor, listed within bounds.

A large map takes seconds to read and prepare (its cells, their clearance, the cast's grid), and
the tick must not wait for it: ``BackgroundLoad`` reads it in a thread and hands the result back
on the executor (a steady-clock timer looks for it), so the clock, odometry and other services
go on meanwhile. ``world_files`` lists the map YAMLs of a folder, reading at most a few of them,
each only in part: any folder may be named, whatever it holds.
"""

import os
import threading

from mobile_robot_kinematics.core import scan
from mobile_robot_kinematics.tools import map_files
from rclpy.clock import Clock, ClockType

POLL_PERIOD = 0.01      # s of wall time between looks for a finished load
MAX_ENTRIES = 10000     # directory entries a folder's listing looks at
MAX_LISTED = 64         # map YAMLs read from one folder
MAX_LISTED_BYTES = 16384  # a YAML longer than this is not listed as a world (map_saver's: 150)
MAX_SOURCES = 16        # additional_sources searched by one request


def load_prepared(uri, resource_string):
    """Return the GridMap of a world with what its first tick needs made (MapError: why not)."""
    grid = map_files.load(uri, resource_string)
    grid.clearance()
    scan.prepare(grid)
    return grid


class BackgroundLoad:
    """One load at a time, in a thread; its ``done(result, error)`` runs on the executor."""

    def __init__(self, node):
        """Nothing loading yet."""
        self._node = node
        self._timer = self._outcome = self._done = None
        self.what = None  # what is loading (for the refusal of a second load), None: nothing

    @property
    def busy(self):
        """Return True while a load is under way."""
        return self.what is not None

    def start(self, what, work, done):
        """Run ``work()`` in a thread; then ``done(its result, None)`` or ``done(None, error)``."""
        self.what, self._done, self._outcome = what, done, None

        def run():
            try:
                outcome = (work(), None)
            except Exception as error:  # noqa: B902 - handed back to the executor's thread
                outcome = (None, error)
            self._outcome = outcome
        threading.Thread(target=run, name='world load', daemon=True).start()
        self._timer = self._node.create_timer(POLL_PERIOD, self._on_poll_timer,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_poll_timer(self):
        outcome = self._outcome
        if outcome is None:
            return
        self._node.destroy_timer(self._timer)
        done = self._done
        self._timer = self._done = self._outcome = self.what = None
        done(*outcome)


def world_files(folder):
    """Return [(name, path)] of the map YAMLs in ``folder``, sorted by name, and what was cut."""
    found, cut = [], []
    names = []
    try:
        with os.scandir(folder) as entries:
            for count, entry in enumerate(entries):
                if count >= MAX_ENTRIES:
                    cut.append(f'{folder}: only its first {MAX_ENTRIES} entries were looked at')
                    break
                if entry.name.endswith('.yaml'):
                    names.append(entry.name)
    except OSError:
        return found, cut
    names.sort()
    if len(names) > MAX_LISTED:
        cut.append(f'{folder}: {len(names)} YAML files, the first {MAX_LISTED} read')
    for name in names[:MAX_LISTED]:
        path = os.path.join(folder, name)
        try:
            doc = map_files.read_yaml(map_files.read_text(path, MAX_LISTED_BYTES))
        except Exception:  # noqa: B902 - unreadable, too long, or not YAML: not a world
            continue
        if isinstance(doc, dict) and 'image' in doc and 'resolution' in doc:
            found.append((name[:-len('.yaml')], path))
    return found, cut
