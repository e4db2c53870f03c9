"""
Declared, described and validated node parameters, shared by the nodes.

A node lists its parameters as ``Spec`` rows. ``ParameterTable`` declares each with a descriptor
(description, range, constraints), checks the start-up values (raising ``ParameterError`` with the
name and the reason), and refuses bad run-time values through an on-set callback that passes over
names it does not own (use_sim_time, QoS overrides ...).
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional

from mobile_robot_kinematics.wheels import make_drive, omni
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException, ParameterUninitializedException


class ParameterError(ValueError):
    """A parameter value that the node refuses: the message names the parameter and why."""


@dataclass(frozen=True)
class Spec:
    """One parameter: its default, its description (with its unit) and its check."""

    name: str
    default: object
    description: str
    check: Optional[Callable[[object], Optional[str]]] = None
    low: Optional[float] = None
    high: Optional[float] = None
    constraints: str = ''

    def descriptor(self):
        """Return the ParameterDescriptor shown by ``ros2 param describe``."""
        descriptor = ParameterDescriptor(
            name=self.name, description=self.description,
            additional_constraints=self.constraints)
        if self.low is not None and isinstance(self.default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=self.low, to_value=self.high, step=0.0)]
        return descriptor

    def reason(self, value):
        """Return why ``value`` is refused, or None when it is accepted."""
        return self.check(value) if self.check is not None else None


def number(low=None, high=None, low_open=False):
    """Return a check for a finite float in [low, high] (or (low, high] with low_open)."""
    def check(value):
        if not math.isfinite(value):
            return f'must be a finite number (got {value})'
        if low is not None and (value < low or (low_open and value == low)):
            return f'must be {">" if low_open else ">="} {low:g} (got {value:g})'
        if high is not None and value > high:
            return f'must be <= {high:g} (got {value:g})'
        return None
    return check


def numbers(length, non_negative=False):
    """Return a check for a list of ``length`` finite floats (each >= 0 if non_negative)."""
    def check(value):
        if len(value) != length:
            return f'must have {length} values (got {len(value)})'
        if not all(math.isfinite(v) for v in value):
            return f'must be finite numbers (got {list(value)})'
        if non_negative and any(v < 0.0 for v in value):
            return f'must be >= 0 (got {list(value)})'
        return None
    return check


def choice(options):
    """Return a check that the value is one of ``options``."""
    def check(value):
        if value not in options:
            return f"must be one of {', '.join(options)} (got {value!r})"
        return None
    return check


def frame_id(value):
    """Check a TF frame id: not empty, no leading slash (tf2 refuses those)."""
    if not value or value.startswith('/') or ' ' in value:
        return f'must be a frame name without spaces or a leading slash (got {value!r})'
    return None


class ParameterTable:
    """The parameters of one node: declared, checked at start-up, guarded at run time."""

    def __init__(self, node, specs, on_change=None):
        """Declare ``specs`` on ``node``; raise ParameterError for a bad start-up value."""
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        for spec in specs:
            try:
                node.declare_parameter(spec.name, spec.default, spec.descriptor())
                value = node.get_parameter(spec.name).value
            except ParameterUninitializedException:
                raise ParameterError(f"parameter '{spec.name}': has no value (an empty list "
                                     f'has no type; expected {_kind(spec.default)})') from None
            except ParameterException as error:
                raise ParameterError(
                    f"parameter '{spec.name}': {_reason_of(error, spec.name)}") from None
            reason = spec.reason(value)
            if reason:
                raise ParameterError(f"parameter '{spec.name}': {reason}")
        node.add_on_set_parameters_callback(self._on_set_parameters)
        if on_change is not None:
            node.add_post_set_parameters_callback(
                lambda parameters: on_change({p.name for p in parameters} & set(self._specs)))

    def values(self):
        """Return the current values of the owned parameters as a dict."""
        return {name: _plain(self._node.get_parameter(name).value) for name in self._specs}

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            reason = spec.reason(parameter.value)
            if reason:
                self._node.get_logger().warning(
                    f"refused parameter '{parameter.name}': {reason}")
                return SetParametersResult(successful=False,
                                           reason=f'{parameter.name}: {reason}')
        return SetParametersResult(successful=True)


def _plain(value):
    """Return lists as tuples so a frozen config stays hashable and immutable."""
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return tuple(value.tolist() if hasattr(value, 'tolist') else value)
    return value


def _reason_of(error, name):
    """Return the readable part of an rclpy parameter exception about ``name``."""
    message = str(error.args[0]) if error.args else str(error)
    return message.split('Reason: ', 1)[-1].removesuffix(f': {name}')


def _kind(default):
    """Return a short name of the type of a default value."""
    if isinstance(default, (list, tuple)):
        return f'{len(default)} numbers'
    return {bool: 'true or false', float: 'a number', str: 'a string'}.get(type(default),
                                                                           type(default).__name__)


DRIVE_NAMES = ('body', 'differential', 'skid_steer', 'mecanum', 'omni')


def drive_specs(what):
    """Return the wheel-drive parameters shared by the nodes; ``what`` says what drive does."""
    return (
        Spec('drive', 'body', what, choice(DRIVE_NAMES),
             constraints='one of ' + ', '.join(DRIVE_NAMES)),
        Spec('wheel_radius', 0.05, 'Wheel radius in metres (m).',
             number(0.0, 10.0, low_open=True), 1e-4, 10.0),
        Spec('track_width', 0.3, 'Distance between left and right wheels in metres (m) '
             '(differential, skid_steer).', number(0.0, 100.0, low_open=True), 1e-4, 100.0),
        Spec('half_length', 0.15, 'Half the distance between front and rear axles in metres (m) '
             '(mecanum, skid_steer).', number(0.0, 100.0, low_open=True), 1e-4, 100.0),
        Spec('half_width', 0.15, 'Half the distance between left and right wheels in metres (m) '
             '(mecanum).', number(0.0, 100.0, low_open=True), 1e-4, 100.0),
        Spec('base_radius', 0.15, 'Distance of each omni wheel from the centre in metres (m).',
             number(0.0, 100.0, low_open=True), 1e-4, 100.0),
        Spec('omni_angles', [0.0, 120.0, 240.0], 'Omni wheel positions in degrees, '
             'counter-clockwise from the x axis (3 or more).', _angles,
             constraints='3 or more finite numbers'),
    )


def _angles(value):
    if len(value) < 3:
        return f'must have at least 3 values (got {len(value)})'
    if not all(math.isfinite(v) for v in value):
        return f'must be finite numbers (got {list(value)})'
    try:
        omni(1.0, 1.0, value)
    except ValueError as error:
        return f'{error} (got {list(value)})'
    return None


@dataclass(frozen=True)
class DriveConfig:
    """The frozen values of ``drive_specs``, shared by the nodes' configs."""

    drive: str
    wheel_radius: float
    track_width: float
    half_length: float
    half_width: float
    base_radius: float
    omni_angles: tuple

    def make_drive(self):
        """Return the WheelConfiguration of a wheeled drive, or None for 'body'."""
        if self.drive == 'body':
            return None
        return make_drive(self.drive, self.wheel_radius, self.track_width, self.half_length,
                          self.half_width, self.base_radius, self.omni_angles)
