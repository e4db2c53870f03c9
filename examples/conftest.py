"""Load the kit: isolated ROS, a private context per test, and the ``sim`` fixture."""

pytest_plugins = ['mobile_robot_kinematics.testing']
