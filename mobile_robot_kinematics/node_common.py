"""What the simulator and controller nodes share: the cmd_vel message type and the timer."""

from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import QoSProfile

# cmd_vel, odom, wheel_cmd, joint_states: reliable, volatile, depth 10 (what teleop sends).
QOS = QoSProfile(depth=10)


def command_type(stamped):
    """Return the cmd_vel message type: TwistStamped when ``stamped``, else Twist."""
    return TwistStamped if stamped else Twist


def replace_timer(node, timer, period, callback):
    """Return a new timer of ``period`` seconds in place of ``timer`` (a new dt)."""
    if timer is not None:
        node.destroy_timer(timer)
    return node.create_timer(period, callback)
