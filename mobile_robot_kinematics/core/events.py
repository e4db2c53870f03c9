"""
What the core's objects report besides their results: ``Event(kind, robot, value)``.

Kinds are Enums, one per source, so a node's log table and a test name them exactly. ``robot``
is the row it concerns (-1: every robot, or none in particular); ``value`` what the kind's
comment says.
"""

from dataclasses import dataclass
import enum


class PlantEvent(enum.Enum):
    """What the plant did besides integrating."""

    TIMEOUT = 'timeout'                    # value: cmd_timeout in s
    CLOCK_BACK = 'clock_back'              # value: how far back, in s
    GAP_SKIPPED = 'gap_skipped'            # value: the gap in s
    REFUSED_COMMAND = 'refused_command'    # value: the non-finite zeta
    REFUSED_WHEELS = 'refused_wheels'      # value: the wheel speeds
    REFUSED_OVERFLOW = 'refused_overflow'  # value: the zeta that would overflow the pose
    REFUSED_POSE = 'refused_pose'          # value: the non-finite pose
    LATERAL_DROPPED = 'lateral_dropped'    # value: the dropped v
    PROJECTED = 'projected'                # value: (asked zeta, the zeta the drive makes)
    CONTACT = 'contact'                    # value: 'map', or the name of the robot touched
    CONTACT_ENDED = 'contact_ended'        # value: what it touched; a command led it away


class ClockEvent(enum.Enum):
    """What the simulated clock's lock-step rules decided."""

    WAITING = 'waiting'        # standing at the start until the first answer
    TIMED_OUT = 'timed_out'    # value: the timeout in s; free-running from now on
    RESUMED = 'resumed'        # answers came back: lock-step again


class TrackerEvent(enum.Enum):
    """What the tracker's state machine did, per robot (robot -1: the whole run)."""

    STARTED = 'started'
    WAITING = 'waiting_for_listener'
    OUTAGE = 'outage'                      # value: odom_timeout in s
    RESUMED = 'resumed'
    LOST = 'lost'                          # value: s silent; never had odometry: not waited for
    LAP = 'lap'                            # value: the lap's summary
    FINISHED = 'finished'                  # value: the run's summary
    STOPPED = 'stopped'                    # value: the run's summary
    REFUSED_ODOMETRY = 'refused_odometry'  # value: (eta, zeta)
    REFUSED_COMMAND = 'refused_command'    # value: the non-finite command
    CLOCK_BACK = 'clock_back'              # value: how far back the odometry jumped, in s


@dataclass(frozen=True)
class Event:
    """Something that happened: its kind, the robot (-1: every robot or none) and a value."""

    kind: enum.Enum
    robot: int = -1
    value: object = None
