"""
The ``robot_description`` tool: print the URDF of the simulated robot.

    ros2 run mobile_robot_kinematics robot_description --drive mecanum > robot.urdf

The geometry is the simulator's: its parameters' defaults, then a ``--params-file`` (the
simulator's section), then the flags. Bad input gets one line and exit code 2.
"""

import sys

from mobile_robot_kinematics.core.robot_description import urdf
from mobile_robot_kinematics.core.wheels import DRIVE_NAMES
from mobile_robot_kinematics.ros.launch_plan import GEOMETRY, simulator_parameters
from mobile_robot_kinematics.tools.simulate_cli import (
    exit_with, finite_float, QuietParser, UsageError)


def build_parser():
    """Return the argument parser of ``robot_description``."""
    parser = QuietParser(prog='robot_description',
                         description='Print the URDF of the robot for robot_state_publisher.')
    parser.add_argument('--drive', choices=DRIVE_NAMES, help="the drive (default: the file's, "
                        "or 'body')")
    parser.add_argument('--params-file', metavar='FILE',
                        help="a ROS parameter file: the simulator's geometry parameters")
    for name, unit in (('wheel_radius', 'm'), ('track_width', 'm'), ('half_length', 'm'),
                       ('half_width', 'm'), ('base_radius', 'm')):
        parser.add_argument('--' + name.replace('_', '-'), type=finite_float, metavar='M',
                            dest=name, help=f'{name} ({unit}), as the simulator parameter')
    parser.add_argument('--omni-angles', nargs='+', type=finite_float, metavar='DEG',
                        dest='omni_angles', help='omni wheel positions in degrees')
    parser.add_argument('--wheel-joint-prefix', dest='wheel_joint_prefix', metavar='PREFIX',
                        help='prefix of the wheel joint names')
    parser.add_argument('--base-frame-id', default='base_link', metavar='FRAME',
                        help='name of the base link (default: base_link)')
    return parser


def run(argv=None):
    """Print the URDF; return 0, or raise UsageError / ValueError / OSError on bad input."""
    args = build_parser().parse_args(argv)
    values = simulator_parameters(args.params_file) if args.params_file else {}
    drive = args.drive or values.get('drive', 'body')
    if drive not in DRIVE_NAMES:
        raise UsageError(f"{args.params_file}: drive must be one of {', '.join(DRIVE_NAMES)} "
                         f'(got {drive!r})')
    geometry = {key: value for key, value in values.items() if key in GEOMETRY}
    geometry.update({key: getattr(args, key) for key in GEOMETRY
                     if getattr(args, key) is not None})
    for key, value in geometry.items():
        numbers = value if isinstance(value, list) else [value]
        if key != 'wheel_joint_prefix' and not all(isinstance(v, (int, float)) for v in numbers):
            raise UsageError(f'{key} must be a number (got {value!r})')
    sys.stdout.write(urdf(drive, base_frame_id=args.base_frame_id, **geometry))
    return 0


def main(argv=None):
    """Console entry point: exit 2 with one line on bad input, never a traceback."""
    exit_with('robot_description', run, argv)


if __name__ == '__main__':
    main()
