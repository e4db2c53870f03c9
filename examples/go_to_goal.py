"""A go-to-goal node, written as a user of mobile_robot_kinematics would write it: rclpy only."""

import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import rclpy
from rclpy.node import Node


class GoToGoal(Node):
    """Drive a holonomic robot straight to ``goal`` (x, y) in the odom frame, then stop."""

    def __init__(self, **kwargs):
        """Declare the goal, gain, speed limit and tolerance; subscribe odom, publish cmd_vel."""
        super().__init__('go_to_goal', **kwargs)
        self.goal = self.declare_parameter('goal', [1.0, 0.5]).value
        self.gain = self.declare_parameter('gain', 1.0).value  # 1/s
        self.max_speed = self.declare_parameter('max_speed', 0.5).value  # m/s
        self.tolerance = self.declare_parameter('tolerance', 0.005).value  # m
        self.cmd_pub = self.create_publisher(Twist, 'cmd_vel', 10)
        self.create_subscription(Odometry, 'odom', self.on_odom, 10)

    def on_odom(self, msg):
        """Command a body velocity toward the goal, proportional to the distance, capped."""
        position, q = msg.pose.pose.position, msg.pose.pose.orientation
        psi = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        dx, dy = self.goal[0] - position.x, self.goal[1] - position.y
        cmd = Twist()
        distance = math.hypot(dx, dy)
        if distance > self.tolerance:
            speed = min(self.gain * distance, self.max_speed)
            cmd.linear.x = speed * (math.cos(psi) * dx + math.sin(psi) * dy) / distance
            cmd.linear.y = speed * (-math.sin(psi) * dx + math.cos(psi) * dy) / distance
        self.cmd_pub.publish(cmd)


def main():
    """Run the node until Ctrl-C."""
    rclpy.init()
    node = GoToGoal()
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()
