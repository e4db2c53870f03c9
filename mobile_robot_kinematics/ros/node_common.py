"""What the nodes share: names, the cmd_vel type, QoS, event logging, TF, timers, executables."""

import os
import time

from geometry_msgs.msg import Twist, TwistStamped
from mobile_robot_kinematics.core.world import scoped  # noqa: F401 (the nodes' one name)
from rclpy.clock import JumpThreshold
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.qos import QoSProfile

try:
    from tf2_ros import TransformBroadcaster
except ImportError:
    TransformBroadcaster = None
try:
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

PACKAGE = 'mobile_robot_kinematics'

# cmd_vel, odom, wheel_cmd, joint_states: reliable, volatile, depth 10 (what teleop sends).
QOS = QoSProfile(depth=10)


def executable_path(name):
    """Find an installed executable the way ``ros2 run`` does: through the ament index."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        path = os.path.join(get_package_prefix(PACKAGE), 'lib', PACKAGE, name)
    except PackageNotFoundError:
        raise FileNotFoundError(f'{PACKAGE} is not in the ament index (AMENT_PREFIX_PATH): '
                                'build and source install/setup.bash first') from None
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'{path} is not installed: build the package first')
    return path


_NO_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)


def publisher(node, msg_type, topic, qos=QOS):
    """
    Return a publisher of ``node`` without rclpy's default QoS-event handlers.

    Each such handler is a waitable that rclpy's SingleThreadedExecutor visits on every wake
    (about 20 us a publisher a wake here); a subscriber with an incompatible QoS still says so
    on its own side, as rclcpp's, rclpy's and RViz's subscriptions do by default.
    """
    return node.create_publisher(msg_type, topic, qos, event_callbacks=_NO_EVENTS)


def command_type(stamped):
    """Return the cmd_vel message type: TwistStamped when ``stamped``, else Twist."""
    return TwistStamped if stamped else Twist


INFO, ONCE, WARN = 'info', 'once', 'warning'  # ONCE: info, the first time only


class EventLog:
    """Log the core's events by a table {kind: (level, text)}: warnings throttled by kind."""

    def __init__(self, node, messages, names=('',), throttle=1.0):
        """Log through ``node``'s logger the texts of ``messages``, robot i named names[i]."""
        self._logger, self._messages, self._throttle = node.get_logger(), messages, throttle
        self._names = names
        self._last = {}  # kind: wall time of its last line (rclpy throttles by call site)

    def log(self, events):
        """Log each event whose kind the table knows."""
        for event in events:
            level, text = self._messages.get(event.kind, (None, None))
            if level is None:
                continue
            now = time.monotonic()
            last = self._last.get(event.kind)
            if last is None or level == INFO or (level == WARN and now - last >= self._throttle):
                self._last[event.kind] = now
                if event.robot >= 0 and self._names[event.robot]:
                    text = f'{self._names[event.robot]}: {text}'
                if level != WARN:  # one call site per severity, as rclpy requires
                    self._logger.info(text.format(value=event.value))
                else:
                    self._logger.warning(text.format(value=event.value))


def tf_broadcaster(node, enabled):
    """Return a TransformBroadcaster of ``node``, or None when off or without tf2_ros."""
    if enabled and TransformBroadcaster is None:
        node.get_logger().info('tf2_ros is not installed: odom -> base_link TF is off '
                               '(odometry is still published on odom)', once=True)
    return TransformBroadcaster(node) if enabled and TransformBroadcaster else None


def robot_tf_publisher(node, scope):
    """
    Return a TFMessage publisher on ``<scope>/tf`` (tf2_ros's QoS), or None without tf2_msgs.

    The namespaced TF layout: each robot's own TF tree, as nav2_bringup remaps /tf to tf.
    """
    if TFMessage is None:
        node.get_logger().info('tf2_msgs is not installed: the TF of each robot is off '
                               '(odometry is still published on odom)', once=True)
        return None
    return node.create_publisher(TFMessage, scoped(scope, 'tf'), QoSProfile(depth=100))


def replace_timer(node, timer, period, callback):
    """Return a new timer of ``period`` seconds in place of ``timer`` (a new dt)."""
    if timer is not None:
        node.destroy_timer(timer)
    return node.create_timer(period, callback)


def drop_clock_subscription(node):
    """
    Destroy the /clock subscription of ``node``'s TimeSource: its clock is set by the caller.

    For a node whose time is given to it in process (the test kit), or is the stamp of what it
    answers (a lock-step controller): the subscription would only wake its executor again each
    tick. Return True when there was one.
    """
    from rclpy.time_source import TimeSource
    dropped = False
    for subscription in list(node.subscriptions):
        if isinstance(getattr(subscription.callback, '__self__', None), TimeSource):
            dropped = node.destroy_subscription(subscription) or dropped
    return dropped


def on_clock_jump_back(node, callback):
    """
    Call ``callback(jump)`` after the node's clock jumps back; return the handle to keep.

    Sim time going back (a restarted simulator) would leave a timer waiting for the old time:
    the nodes re-arm their timers here.
    """
    return node.get_clock().create_jump_callback(
        JumpThreshold(min_forward=None, min_backward=Duration(nanoseconds=-1),
                      on_clock_change=False), post_callback=callback)
