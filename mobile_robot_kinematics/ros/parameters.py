"""
Node parameters on the ROS side: ``Spec`` rows (``core.specs``) declared on a node.

``descriptor`` makes a Spec's ROS ParameterDescriptor; ``ParameterTable`` declares a node's specs,
refuses a bad start-up value with ``ParameterError`` (the name and our own reason) and a bad
run-time value through an on-set callback that passes over names it does not own (use_sim_time,
QoS ...).
"""

from mobile_robot_kinematics.core.specs import type_words
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)
from rclpy.exceptions import (
    InvalidParameterTypeException, InvalidParameterValueException,
    ParameterUninitializedException)


class ParameterError(ValueError):
    """A parameter value that the node refuses: the message names the parameter and why."""


def descriptor(spec, with_range=True):
    """Return the ParameterDescriptor; the range and read-only only ``with_range``."""
    result = ParameterDescriptor(name=spec.name, description=spec.description,
                                 additional_constraints=spec.constraints,
                                 dynamic_typing=spec.dynamic)
    if with_range:
        result.read_only = spec.read_only
        if spec.low is not None and isinstance(spec.default, float):
            result.floating_point_range = [FloatingPointRange(
                from_value=float(spec.low), to_value=float(spec.high), step=0.0)]
        elif spec.low is not None and isinstance(spec.default, int):
            result.integer_range = [IntegerRange(
                from_value=int(spec.low), to_value=int(spec.high), step=0)]
    return result


class ParameterTable:
    """The parameters of one node: declared, checked at start-up, guarded at run time."""

    def __init__(self, node, specs, on_change=None, checks=None):
        """
        Declare ``specs`` on ``node``; raise ParameterError for a bad start-up value.

        ``checks``: {name: reason(value)} for what a Spec row cannot judge in the core (a file
        a value names, read through ``resources``).
        """
        self._node = node
        self._specs = {spec.name: spec for spec in specs}
        self._checks = checks or {}
        self._refusal = None
        self._declared = False
        # Registered first, so that it also judges the start-up values while they are declared.
        node.add_on_set_parameters_callback(self._on_set_parameters)
        for spec in specs:
            self._declare(spec)
        self._declared = True
        if on_change is not None:
            node.add_post_set_parameters_callback(
                lambda parameters: on_change({p.name for p in parameters} & set(self._specs)))

    def _declare(self, spec):
        # Declared without its range first, so a bad value reaches our check (and our reason)
        # rather than rclpy's; the full descriptor follows once the value is known to be good.
        node, name = self._node, spec.name
        try:
            node.declare_parameter(name, spec.default, descriptor(spec, with_range=False))
        except ParameterUninitializedException:
            raise ParameterError(f"parameter '{name}': has no value (an empty list has no "
                                 f'type; expected {type_words(spec.default)})') from None
        except InvalidParameterTypeException:
            raise ParameterError(
                f"parameter '{name}': must be {type_words(spec.default)}") from None
        except InvalidParameterValueException:
            raise ParameterError(f"parameter '{name}': {self._refusal}") from None
        full = descriptor(spec)
        full.type = node.describe_parameter(name).type
        node.set_descriptor(name, full)

    def values(self):
        """Return the current values of the owned parameters as a dict."""
        return {name: _plain(self._node.get_parameter(name).value) for name in self._specs}

    def _on_set_parameters(self, parameters):
        for parameter in parameters:
            spec = self._specs.get(parameter.name)
            if spec is None:
                continue
            reason = spec.reason(parameter.value)
            if not reason and parameter.name in self._checks:
                reason = self._checks[parameter.name](parameter.value)
            if reason:
                self._refusal = reason
                if self._declared:
                    self._node.get_logger().warning(
                        f"refused parameter '{parameter.name}': {reason}")
                return SetParametersResult(successful=False,
                                           reason=f'{parameter.name}: {reason}')
        return SetParametersResult(successful=True)


def _plain(value):
    """Return lists as tuples so a frozen config stays hashable and immutable."""
    if isinstance(value, bytes):  # an empty list, as rclpy types it
        return tuple(value)
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return tuple(value.tolist() if hasattr(value, 'tolist') else value)
    return value
