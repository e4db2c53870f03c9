"""
The ROS 2 simulation standard's vocabulary, without ROS: states, reset scopes, result codes.

A request of the ``World`` returns a ``Reply``: a ``Code`` by the name the standard gives it
(each service maps the name to its own number) with its message, and what the caller must do
about time (``Time`` actions, in order), I/O and publishing; a tick returns a ``Tick``.
"""

from dataclasses import dataclass, field
import enum
from typing import NamedTuple


class SimState(enum.IntEnum):
    """The standard's SimulationState values."""

    STOPPED = 0
    PLAYING = 1
    PAUSED = 2
    QUITTING = 3
    NO_WORLD = 4
    LOADING_WORLD = 5


class Scope(enum.IntFlag):
    """The standard's ResetSimulation scopes (DEFAULT, 0, means ALL)."""

    DEFAULT = 0
    TIME = 1
    STATE = 2
    SPAWNED = 4
    ALL = 255


class Code(enum.Enum):
    """A result by the name the standard gives it; each service maps the name to its number."""

    OK = 'OK'
    NOT_FOUND = 'NOT_FOUND'
    OPERATION_FAILED = 'OPERATION_FAILED'
    FEATURE_UNSUPPORTED = 'FEATURE_UNSUPPORTED'
    NAME_NOT_UNIQUE = 'NAME_NOT_UNIQUE'
    NAME_INVALID = 'NAME_INVALID'
    UNSUPPORTED_FORMAT = 'UNSUPPORTED_FORMAT'
    MISSING_ASSETS = 'MISSING_ASSETS'
    UNSUPPORTED_ASSETS = 'UNSUPPORTED_ASSETS'
    UNSUPPORTED_ELEMENTS = 'UNSUPPORTED_ELEMENTS'
    NO_WORLD_LOADED = 'NO_WORLD_LOADED'
    NO_RESOURCE = 'NO_RESOURCE'
    NAMESPACE_INVALID = 'NAMESPACE_INVALID'
    RESOURCE_PARSE_ERROR = 'RESOURCE_PARSE_ERROR'
    INVALID_POSE = 'INVALID_POSE'
    ALREADY_IN_TARGET_STATE = 'ALREADY_IN_TARGET_STATE'
    STATE_TRANSITION_ERROR = 'STATE_TRANSITION_ERROR'


class Time(enum.Enum):
    """What a reply asks of the time base, in order."""

    PAUSE = 'pause'      # stand at World.time_ns
    RESUME = 'resume'    # run again from where it stood
    STEP = 'step'        # run the owed steps (World.stepping)
    RESTART = 'restart'  # back to the world's start time; its start tick is run


@dataclass
class Reply:
    """The answer to a request: its code and message, and what changed."""

    code: Code
    message: str = ''
    entity: object = None                         # the entity spawned, found or changed
    state: tuple = None                           # entity_state: (stamp ns, eta, world twist)
    events: list = field(default_factory=list)   # [(group, plant events)]
    added: list = field(default_factory=list)    # entities that need their I/O made
    removed: list = field(default_factory=list)  # entities whose I/O goes
    dropped: list = field(default_factory=list)  # groups emptied and gone
    time: tuple = ()                              # Time actions, in order
    publish: list = field(default_factory=list)  # entities whose state to publish now
    publish_all: bool = False                     # every robot's tick to publish now

    @property
    def ok(self):
        """Return True when the request was carried out."""
        return self.code is Code.OK


class Stepping:
    """A request to run ``steps`` ticks while paused: progress and end told to its caller."""

    def __init__(self, steps, on_progress, on_done):
        """Run ``steps`` ticks; on_progress(completed, remaining) after each; on_done(canceled)."""
        self.left, self.completed = steps, 0
        self.on_progress, self.on_done = on_progress, on_done


class Tick(NamedTuple):
    """What one tick did, for the adapter to publish in this order: odometry, contacts, scans."""

    t_ns: int
    events: list          # [(group, plant events)] to report (the contacts among them)
    odometry: list        # [(group, odom eta (N, 3), odom zeta (N, 3))] of every robot's group
    contacts_began: list  # [(entity, what it touches: 'map' or a robot's name)]
    contacts_ended: list  # [entity] led away from what it touched
    scans: list           # [(group, (N, B) float32 ranges)] of the groups due a scan
