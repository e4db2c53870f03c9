"""
The ``simulate`` tool: the lecture's MATLAB script from the command line, with CSV, plot, GIF.

The defaults are the lecture's final run: zeta = (0.1, 0.05, 0), eta0 = (0, 0, pi/4), dt = 0.1 s,
t_final = 10 s, Euler. Bad input gets one line naming the flag or the file line, and exit code 2.
"""

import argparse
import csv
import math
import os
import sys

from mobile_robot_kinematics.core.integrators import METHODS
from mobile_robot_kinematics.core.simulation import simulate, time_grid
from mobile_robot_kinematics.core.trajectories import zero_order_hold
from mobile_robot_kinematics.core.wheels import DRIVES, make_drive
from mobile_robot_kinematics.resources import read_time_series
import numpy as np


class UsageError(Exception):
    """Bad command-line input: the message is printed on one line, exit code 2."""


class QuietParser(argparse.ArgumentParser):
    """An argument parser that raises UsageError instead of printing usage and exiting."""

    def error(self, message):
        raise UsageError(message)


def finite_float(text):
    """Parse a finite float for argparse, naming the bad text."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be finite (got {text!r})')
    return value


def build_parser():
    """Return the argument parser of ``simulate``."""
    parser = QuietParser(
        prog='simulate',
        description='Integrate eta_dot = J(psi) zeta over t = 0:dt:t_final (the lecture).')
    source = parser.add_mutually_exclusive_group()
    source.add_argument('--zeta', nargs=3, type=finite_float, metavar=('U', 'V', 'R'),
                        default=[0.1, 0.05, 0.0],
                        help='constant body velocity u [m/s], v [m/s], r [rad/s] '
                             '(default: 0.1 0.05 0)')
    source.add_argument('--zeta-csv', metavar='FILE',
                        help='body velocity from a CSV with header t,u,v,r; each row holds '
                             'from its t until the next row')
    source.add_argument('--omega', nargs='+', type=finite_float, metavar='W',
                        help='constant wheel speeds in rad/s, one per wheel of --drive')
    source.add_argument('--omega-csv', metavar='FILE',
                        help='wheel speeds from a CSV with header t,w1,...,wn (rad/s)')
    parser.add_argument('--drive', choices=DRIVES,
                        help='a wheeled drive: zeta = W omega, wheel speeds plotted')
    for flag, default, what in (('--wheel-radius', 0.05, 'wheel radius'),
                                ('--track-width', 0.3, 'left-right wheel distance'),
                                ('--half-length', 0.15, 'half the axle distance (mecanum)'),
                                ('--half-width', 0.15, 'half the wheel track (mecanum)'),
                                ('--base-radius', 0.15, 'omni wheel distance from centre')):
        parser.add_argument(flag, type=finite_float, default=default,
                            help=f'{what} in metres (default: {default})')
    parser.add_argument('--eta0', nargs=3, type=finite_float, metavar=('X', 'Y', 'PSI'),
                        default=[0.0, 0.0, math.pi / 4],
                        help='initial pose x [m], y [m], psi [rad] (default: 0 0 pi/4)')
    parser.add_argument('--dt', type=finite_float, default=0.1,
                        help='integration step in seconds (default: 0.1)')
    parser.add_argument('--t-final', type=finite_float, default=10.0,
                        help='final time in seconds (default: 10)')
    parser.add_argument('--method', choices=METHODS, default='euler',
                        help='integrator (default: euler, as in the lecture)')
    parser.add_argument('--csv', metavar='FILE', help='write t,x,y,psi,u,v,r samples')
    parser.add_argument('--plot', metavar='FILE.png', help='write x(t), y(t), psi(t) and path')
    parser.add_argument('--animate', metavar='FILE.gif', help='write an animation of the robot')
    parser.add_argument('--bag', metavar='DIR', help='write the run as a rosbag2 bag (MCAP): '
                        '/odom, /tf, /cmd_vel and /clock at every step, stamped with t')
    parser.add_argument('--world', metavar='MAP.yaml',
                        help='with --bag: a map (nav2_map_server YAML, or package://PKG/...) '
                        'the run is in; its /map and a 241-beam /scan every 0.1 s (exact to '
                        'the grid, as the simulator casts them) go into the bag')
    parser.add_argument('--quiet', action='store_true', help='print nothing on success')
    return parser


def zeta_from_csv(path, t):
    """Return zeta (N, 3) on the grid t from a t,u,v,r CSV (zero-order hold)."""
    return zero_order_hold(read_time_series(path, ('t', 'u', 'v', 'r')), t)


def write_csv(result, path, wheels=None):
    """Write the samples of a run as t,x,y,psi,u,v,r (and w1..wn with a wheeled drive)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    columns = [result.t, result.eta, result.zeta]
    header = ['t', 'x', 'y', 'psi', 'u', 'v', 'r']
    if wheels is not None:
        columns.append(wheels[1])
        header += [f'w{i + 1}' for i in range(wheels[0].wheel_count)]
    with open(path, 'w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for row in np.column_stack(columns):
            writer.writerow([repr(float(value)) for value in row])


def wheels_from_args(args, t):
    """Return (drive or None, omega (N, n) or None) from the wheel flags."""
    if (args.omega or args.omega_csv) and not args.drive:
        raise UsageError('argument --omega/--omega-csv: needs --drive')
    if not args.drive:
        return None, None
    for flag in ('wheel_radius', 'track_width', 'half_length', 'half_width', 'base_radius'):
        if getattr(args, flag) <= 0.0:
            raise UsageError(f"argument --{flag.replace('_', '-')}: must be > 0 "
                             f'(got {getattr(args, flag):g})')
    drive = make_drive(args.drive, args.wheel_radius, args.track_width, args.half_length,
                       args.half_width, args.base_radius)
    n = drive.wheel_count
    if args.omega:
        if len(args.omega) != n:
            raise UsageError(f'argument --omega: a {args.drive} drive has {n} wheels '
                             f'({", ".join(drive.wheel_names)}), got {len(args.omega)} speeds')
        return drive, np.broadcast_to(np.array(args.omega), (t.size, n))
    if args.omega_csv:
        names = ['t'] + [f'w{i + 1}' for i in range(n)]
        return drive, zero_order_hold(read_time_series(args.omega_csv, names), t)
    return drive, None


def _progress(stream):
    """Return a progress printer for a terminal, or None when output is not a terminal."""
    if not stream.isatty():
        return None

    def show(done, total):
        stream.write(f'\ranimating: frame {done}/{total}')
        if done == total:
            stream.write('\n')
        stream.flush()
    return show


def run(argv=None):
    """Run the tool; return the exit code (2 for bad input, with one line on stderr)."""
    args = build_parser().parse_args(argv)
    if args.dt <= 0.0:
        raise UsageError(f'argument --dt: must be > 0 (got {args.dt:g})')
    if args.t_final < args.dt:
        raise UsageError(f'argument --t-final: must be >= dt = {args.dt:g} '
                         f'(got {args.t_final:g})')
    if args.bag:
        from mobile_robot_kinematics.ros.bags import check_output
        why = check_output(args.bag)
        if why:
            raise UsageError(f'argument --bag: {why}')
    grid = None
    if args.world:
        if not args.bag:
            raise UsageError('argument --world: needs --bag (the scans go into the bag)')
        from mobile_robot_kinematics.core.maps import MapError
        from mobile_robot_kinematics.resources import load
        try:
            grid = load(args.world)
        except MapError as error:
            raise UsageError(f'argument --world: {error}') from None
    t = time_grid(args.dt, args.t_final)
    drive, omega = wheels_from_args(args, t)
    if omega is not None:
        zeta = drive.to_body(omega)
    else:
        zeta = zeta_from_csv(args.zeta_csv, t) if args.zeta_csv else args.zeta
        if drive is not None:
            omega = drive.to_wheels(np.broadcast_to(zeta, (t.size, 3)))
            zeta = drive.to_body(omega)  # what the drive makes of it (projected)
    result = simulate(zeta, args.eta0, args.dt, args.t_final, args.method)
    wheels = None if drive is None else (drive, np.broadcast_to(omega, (t.size,
                                                                        drive.wheel_count)))
    if args.csv:
        write_csv(result, args.csv, wheels)
    if args.bag:
        from mobile_robot_kinematics.ros.bags import write_run
        write_run(args.bag, result.t, result.eta, result.zeta, grid=grid)
    if args.plot:
        from mobile_robot_kinematics.tools.plotting import plot_run
        plot_run(result, args.plot, wheels=wheels)
    if args.animate:
        from mobile_robot_kinematics.tools.plotting import animate_run
        animate_run(result, args.animate, progress=_progress(sys.stderr), wheels=wheels)
    if not args.quiet:
        x, y, psi = result.eta[-1]
        print(f'simulated {result.t.size - 1} steps of {args.method} (dt = {args.dt:g} s) to '
              f't = {result.t[-1]:g} s: x = {x:.6f} m, y = {y:.6f} m, psi = {psi:.6f} rad')
        for flag, path in (('csv', args.csv), ('plot', args.plot), ('animation', args.animate)):
            if path:
                print(f'wrote {flag}: {path}')
    return 0


def exit_with(prog, run_tool, argv=None):
    """Run a tool and exit: 2 with one line on bad input (never a traceback), 130 on Ctrl-C."""
    try:
        code = run_tool(argv)
    except (UsageError, ValueError) as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        code = 130
    except OSError as error:
        print(f'{prog}: error: {error.filename or ""}: {error.strerror or error}',
              file=sys.stderr)
        code = 2
    sys.exit(code)


def main(argv=None):
    """Console entry point of ``simulate``."""
    exit_with('simulate', run, argv)


if __name__ == '__main__':
    main()
