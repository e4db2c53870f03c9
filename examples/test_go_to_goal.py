"""The go-to-goal node against a simulated robot, with mobile_robot_kinematics' pytest kit."""

import math

from go_to_goal import GoToGoal
import pytest

pytestmark = pytest.mark.node  # rclpy nodes in this process


def test_robot_reaches_the_goal_and_stops(sim):
    """From the origin to (1.0, 0.5): within 2 cm in under 30 s of simulated time, then still."""
    robot = sim.add_robot()
    sim.add_node(GoToGoal, goal=[1.0, 0.5])

    def at_goal():
        return math.hypot(robot.pose[0] - 1.0, robot.pose[1] - 0.5) < 0.02

    sim.run_until(at_goal, timeout=30.0)  # fails, saying where the robot is, after 30 s
    sim.advance(2.0)
    assert at_goal()
    assert robot.twist == (0.0, 0.0, 0.0)
