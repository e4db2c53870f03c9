"""Trajectory and command CSV files: read within a size, parsed by the core."""

from mobile_robot_kinematics.core.trajectories import parse_time_series, trajectory_from_csv
from mobile_robot_kinematics.resources.files import read_text

MAX_CSV_BYTES = 64 << 20  # an hour at 100 Hz is about 15 MB


def _text(path):
    try:
        return read_text(path, MAX_CSV_BYTES)
    except (OSError, UnicodeError) as error:
        raise ValueError(f'{path}: cannot read: {getattr(error, "strerror", None) or error}'
                         ) from None


def read_time_series(path, columns, min_rows=1):
    """Read a CSV file whose first column is a strictly increasing t; ValueError names the line."""
    return parse_time_series(_text(path), columns, path, min_rows)


def load_trajectory_csv(path):
    """Load a ``t,x,y,psi`` CSV file into a SampledTrajectory; ValueError names file and line."""
    return trajectory_from_csv(_text(path), path)


class TrajectoryFiles:
    """The trajectory_file parameter's files: each read once, when its value is checked."""

    def __init__(self):
        """Nothing read yet."""
        self._last = (None, None)  # (path, its trajectory)

    def reason(self, path):
        """Return why ``path`` is no trajectory file, or None (its trajectory is kept)."""
        if not path:
            return None
        try:
            self._last = (path, load_trajectory_csv(path))
        except ValueError as error:
            return str(error)
        return None

    def load(self, path):
        """Return the trajectory of ``path``: the one read when it was checked, or read now."""
        if self._last[0] != path:
            self._last = (path, load_trajectory_csv(path))
        return self._last[1]
