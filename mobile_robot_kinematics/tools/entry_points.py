"""
Console entry points that import their node lazily, so Ctrl-C during start-up exits quietly.

The executables' scripts import this light module; a SIGINT while rclpy and numpy are still
loading then ends the process with exit code 130 and no traceback.
"""

import sys


def _run(module):
    try:
        main = __import__(f'mobile_robot_kinematics.{module}', fromlist=['main']).main
    except KeyboardInterrupt:
        sys.exit(130)
    main()


def simulate():
    """Run the simulate tool."""
    _run('tools.simulate_cli')


def simulator():
    """Run the simulator node."""
    _run('ros.simulator_node')


def controller():
    """Run the controller node."""
    _run('ros.controller_node')


def record():
    """Run the record node."""
    _run('ros.recorder_node')


def foxglove():
    """Run the Foxglove live-view node."""
    _run('ros.foxglove_node')


def demo():
    """Run the demo."""
    _run('tools.demo')


def robot_description():
    """Print the robot's URDF."""
    _run('tools.robot_description_cli')
