"""
The parameters of the simulator and the controller, each declared once (see ``specs``).

From these rows come the nodes' descriptors and frozen configs (``SimulatorConfig``,
``ControllerConfig``), the world's checks of a spawned robot's values, config/*.yaml and the
README tables (``parameter_docs``).
"""

import functools
import json
import math
import re

from mobile_robot_kinematics.core.integrators import METHODS
from mobile_robot_kinematics.core.plant import PlantConfig
from mobile_robot_kinematics.core.specs import (
    core_config, core_defaults, drive_specs, DriveConfig, fleet_specs, FleetConfig, frame_id,
    frame_specs, make_config, Spec, speed_limit_specs)
from mobile_robot_kinematics.core.tracker import TrackerConfig
from mobile_robot_kinematics.core.trajectories import (
    AnalyticTrajectory, HEADINGS, SHAPES)

ENTITY_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*\Z')  # a name token: also a namespace


def _entity_name(value):
    if not ENTITY_NAME.match(value):
        return f'must start with a letter and hold only letters, digits and _ (got {value!r})'
    return None


COVARIANCE = [1e-6, 1e-6, 1e12, 1e12, 1e12, 1e-6]
PLANT, TRACKER = core_defaults(PlantConfig), core_defaults(TrackerConfig)  # the core's defaults

SIMULATOR_SPECS = (
    Spec('dt', PLANT['dt'], 'Timer period and integration step, in seconds (s).', 1e-4, 10.0),
    Spec('initial_pose', [0.0, 0.0, 0.0],
         'Pose [x (m), y (m), psi (rad)] in the odom frame at start-up and after ~/reset.',
         length=3),
    Spec('integration_method', PLANT['integration_method'],
         "Integrator of eta_dot = J(psi) zeta: 'euler' (the lecture's), 'rk4' or 'exact'.",
         choices=METHODS),
    Spec('cmd_timeout', PLANT['cmd_timeout'],
         'Stop when no command came for this long, in seconds (s); 0 disables the timeout.',
         0.0, 3600.0),
    Spec('holonomic', PLANT['holonomic'],
         "With drive 'body': true applies u, v and r; false ignores v (a unicycle). A wheeled "
         'drive decides this itself.'),
) + speed_limit_specs(PLANT) + (
    Spec('cmd_vel_stamped', False, 'Subscribe geometry_msgs/TwistStamped on cmd_vel instead '
         'of Twist (a zero stamp = now).', read_only=True),
) + frame_specs('Frame of the pose: header.frame_id of odom and the TF parent.',
                'Frame of the robot body: child_frame_id of odom.') + (
    Spec('publish_tf', True, 'Broadcast odom -> base_link on /tf when tf2_ros is installed.'),
    Spec('tf_layout', 'prefixed', "A fleet's frames and TF: 'prefixed' (<name>/odom -> "
         "<name>/base_link, all on /tf) or 'namespaced' (as nav2_bringup's multi-robot "
         'launch reads them: plain frame ids, each robot on its own <name>/tf).',
         choices=('prefixed', 'namespaced'), read_only=True),
    Spec('pose_covariance_diagonal', COVARIANCE,
         'Variances (x, y, z, roll, pitch, yaw) on the diagonal of odom pose.covariance.',
         length=6, non_negative=True),
    Spec('twist_covariance_diagonal', COVARIANCE,
         'Variances (u, v, w, roll, pitch, yaw rates) on the diagonal of odom twist.covariance.',
         length=6, non_negative=True),
    Spec('max_catchup', PLANT['max_catchup'],
         'Longest clock gap, in seconds (s), that is integrated; a longer one is skipped.',
         1e-6, 3600.0),
    Spec('publish_clock', False, 'Own simulated time: publish rosgraph_msgs/Clock on /clock, '
         'stepping by dt each tick; other nodes then run with use_sim_time.', read_only=True),
    Spec('clock_start', 100.0, 'Simulated time of the first tick with publish_clock, in seconds '
         '(s); above 0, which sim-time nodes read as no clock yet.', 1e-3, 1e9, read_only=True),
    Spec('speed_factor', 1.0, 'Simulated seconds per wall second with publish_clock: a tick '
         'every dt / speed_factor of wall time.', 1e-3, 1e4),
    Spec('lockstep', False, 'With publish_clock: step the clock only when every controller '
         'answered the last odometry (or after lockstep_timeout).', read_only=True),
    Spec('lockstep_timeout', 1.0, 'Wall time in seconds (s) that lock-step waits for answers '
         'before it runs on at speed_factor.', 1e-3, 3600.0),
) + drive_specs("'body': commands are body twists; a wheeled drive also takes wheel_cmd "
                '(rad/s) and publishes joint_states.') + (
    Spec('max_wheel_speed', PLANT['max_wheel_speed'],
         'Limit on every wheel speed in rad/s, scaling all wheels '
         'together so the motion keeps its direction; 0 = no limit.', 0.0, 1e6),
    Spec('wheel_joint_prefix', '', 'Prefix of the wheel joint names in joint_states '
         "(e.g. 'robot1_').", read_only=True),
    Spec('max_linear_accel', PLANT['max_linear_accel'],
         'Limit on the rate of change of (u, v) in m/s^2, along the '
         'direction of the change: the twist ramps to the command; 0 = no limit.', 0.0, 1e6),
    Spec('max_angular_accel', PLANT['max_angular_accel'],
         'Limit on the rate of change of r in rad/s^2; 0 = no limit.',
         0.0, 1e6),
    Spec('max_wheel_accel', PLANT['max_wheel_accel'],
         'Limit on every wheel acceleration in rad/s^2, all wheels '
         'ramping together so the motion keeps its direction; 0 = no limit.', 0.0, 1e6),
    Spec('odom_noise', PLANT['odom_noise'],
         'Standard deviations of the odometry velocity error on '
         '(u, v, r) in (m/s, m/s, rad/s), one draw per dt of time held over it: odom drifts '
         'from ground_truth by a variance of sigma^2 dt per second.', length=3, non_negative=True),
    Spec('wheel_noise', PLANT['wheel_noise'],
         'Standard deviation of each measured wheel speed in rad/s (slip), '
         'applied before W; joint_states report the measured wheels.', 0.0, 1e3),
    Spec('noise_seed', PLANT['noise_seed'],
         'Seed of the odometry noise: the same seed gives the same run.',
         0, 2 ** 31 - 1, read_only=True),
    Spec('simulation_services', True, "Offer the simulation standard's services and action "
         '(~/spawn_entity, ~/step_simulation, ...); false saves the SingleThreadedExecutor '
         'their cost on every wake (make bench 7a).', read_only=True),
    Spec('entity_name', 'robot', 'Name of the single robot as an entity of the simulation '
         "services (a fleet's robots are named by robot_prefix); its topics keep their names.",
         read_only=True, check=_entity_name),
    Spec('publish_ground_truth', False, 'Publish ground_truth (the true pose and twist) also '
         'without noise; with noise it is always published.', read_only=True),
    Spec('world', '', 'Map YAML (nav2_map_server format) loaded at start: a path or '
         "package://PKG/...; '' = the endless empty plane.", read_only=True),
    Spec('map_topic', '', 'Without world: take the map from this OccupancyGrid topic (e.g. a '
         "running map server's /map); '' = none.", read_only=True),
    Spec('map_frame_id', 'map', 'Frame of the map (header.frame_id of /map, the parent of '
         'map -> odom); initialpose may be given in it too.', read_only=True, check=frame_id),
    Spec('publish_map_odom_tf', True, 'With a map: broadcast map -> odom on /tf, so that map '
         '-> odom -> base is the true pose (a perfect localizer; tf2_ros needed).',
         read_only=True),
    Spec('scan', True, 'Publish a LaserScan on scan for every robot while a map is loaded.',
         read_only=True),
    Spec('scan_frame_id', 'base_scan', 'Frame of the scans (a fixed joint at the base origin '
         'in the robot description).', read_only=True, check=frame_id),
    Spec('scan_range_min', 0.05, 'range_min of the scans, in metres (m).', 0.0, 1e3),
    Spec('scan_range_max', 30.0, 'range_max of the scans, in metres (m).', 1e-3, 1e4),
    Spec('scan_angle_min', -math.pi, 'First beam angle, in radians (rad) from the robot x axis.',
         -2 * math.pi, 2 * math.pi),
    Spec('scan_angle_max', math.pi, 'Last beam angle at most, in radians (rad).',
         -2 * math.pi, 2 * math.pi),
    Spec('scan_angle_increment', 0.0261, 'Angle between beams, in radians (rad).', 1e-4, 6.3),
    Spec('scan_use_inf', True, 'A beam that hits nothing within range_max reads inf; false: '
         'range_max + 1 m (above range_max, so consumers drop it).'),
    Spec('scan_publish_dur', 0.1, 'Period of the scans in simulated seconds (s); at most one a '
         'tick.', 1e-4, 3600.0),
    Spec('scan_noise_std', 0.0, 'Standard deviation of Gaussian range noise, in metres (m); '
         'seeded per robot by noise_seed (the same seed, the same scans).', 0.0, 10.0),
    Spec('robot_radius', 0.0, 'Radius of a circular footprint, in metres (m); 0 with footprint '
         "'' = the robot description's body (its bounding circle).", 0.0, 100.0),
    Spec('footprint', '', 'Footprint polygon in the base frame, as Nav2 costmaps give it: '
         "'[[x0, y0], [x1, y1], ...]' in metres (m), 3 or more points; '' = robot_radius.",
         check=lambda value: footprint_reason(value)),
    Spec('collisions', True, 'With a map: a robot stops at the first contact with an occupied '
         'cell or another robot instead of passing through.'),
) + fleet_specs()


@functools.lru_cache(maxsize=64)
def parse_footprint(value):
    """Return the points ((x, y), ...) of a footprint string (cached), or raise ValueError."""
    try:
        points = json.loads(value)
    except ValueError:
        raise ValueError(f"must be '[[x0, y0], [x1, y1], ...]' (got {value[:100]!r})") from None
    if (not isinstance(points, list) or len(points) < 3
            or not all(isinstance(p, list) and len(p) == 2
                       and all(isinstance(c, (int, float)) and not isinstance(c, bool)
                               and math.isfinite(c) for c in p) for p in points)):
        raise ValueError(f'must hold 3 or more points [x, y] of finite numbers (got '
                         f'{value[:100]!r})')
    return tuple((float(x), float(y)) for x, y in points)


def footprint_reason(value):
    """Return why a footprint string is refused, or None ('' is accepted)."""
    if not value:
        return None
    try:
        parse_footprint(value)
    except ValueError as error:
        return str(error)
    return None


class _SimulatorMethods(DriveConfig, FleetConfig):
    """Methods of SimulatorConfig."""

    def check(self):
        """Return why these values cannot go together, or None."""
        if self.lockstep and not self.publish_clock:
            return ("parameter 'lockstep': needs publish_clock: true (got lockstep: true, "
                    'publish_clock: false)')
        return self.fleet_check()

    def plant_config(self):
        """Return the plant's rules from these parameters."""
        return core_config(PlantConfig, self, drive=self.make_drive())

    def footprint_polygon(self):
        """Return the footprint polygon [(x, y), ...] in the base frame, or None (a circle)."""
        return parse_footprint(self.footprint) if self.footprint else None

    def footprint_radius(self):
        """Return the radius of the circle that holds the footprint (what contacts test)."""
        polygon = self.footprint_polygon()
        if polygon:
            return max(math.hypot(x, y) for x, y in polygon)
        if self.robot_radius > 0.0:
            return self.robot_radius
        from mobile_robot_kinematics.core.robot_description import body_radius
        return body_radius(self.drive, self.wheel_radius, self.track_width, self.half_length,
                           self.half_width, self.base_radius, self.omni_angles)


SimulatorConfig = make_config('SimulatorConfig', SIMULATOR_SPECS, _SimulatorMethods)


def simulator_defaults(**values):
    """Return the SimulatorConfig of every row's default, but for ``values``."""
    defaults = {spec.name: tuple(spec.default) if isinstance(spec.default, list) else
                spec.default for spec in SIMULATOR_SPECS}
    return SimulatorConfig(**{**defaults, **values})


CONTROLLER_SPECS = (
    Spec('dt', TRACKER['dt'],
         'Control period, in seconds (s): one cmd_vel per dt on the node clock.',
         1e-4, 10.0),
    Spec('trajectory', 'figure8', 'Built-in trajectory: ' + ', '.join(SHAPES) + '.',
         choices=SHAPES),
    Spec('trajectory_file', '', 'CSV file with header t,x,y,psi (t in s, strictly increasing); '
         "'' = the built-in one."),  # the file is checked where files are read: ros/
    Spec('size', 1.0, 'Size of the built-in trajectory in metres (m): line length, circle '
         'radius, figure8 half-width, square side.', 1e-6, 1e4),
    Spec('period', 20.0, 'Duration of one lap of the built-in trajectory, in seconds (s).',
         1e-3, 1e6),
    Spec('center', [0.0, 0.0], 'Centre [x, y] of the built-in trajectory in the odom frame (m).',
         length=2),
    Spec('heading', 'tangent',
         "Heading along the trajectory: 'tangent', 'fixed' (heading_angle) or 'spin'.",
         choices=HEADINGS),
    Spec('heading_angle', 0.0, "Heading in rad for 'fixed', and the start heading for 'spin'.",
         -1e3, 1e3),
    Spec('spin_rate', 0.0, "Yaw rate in rad/s for heading 'spin'.", -1e3, 1e3),
    Spec('gains', TRACKER['gains'],
         'Feedback gains K = diag(kx, ky, kpsi) in 1/s; [0, 0, 0] = pure inverse kinematics.',
         length=3, non_negative=True),
    Spec('holonomic', True,
         'true: command (u, v, r); false: no lateral command, track a lookahead point.'),
    Spec('lookahead', TRACKER['lookahead'],
         'Distance in metres (m) of the tracked point ahead of the axle when '
         'holonomic is false.', 1e-4, 100.0),
) + speed_limit_specs(TRACKER) + (
    Spec('cmd_vel_stamped', False, 'Publish geometry_msgs/TwistStamped on cmd_vel, not Twist.',
         read_only=True),
) + frame_specs('Frame of the trajectory, of odometry and of ~/path poses.',
                'Robot body frame: of ~/tracking_error and TwistStamped.') + (
    Spec('path_speed', 0.2, 'Speed in m/s that times a ~/path whose stamps are all zero.',
         1e-6, 100.0),
    Spec('loop', TRACKER['loop'],
         'Repeat the trajectory; false: stop at its end and log a summary.'),
    Spec('autostart', TRACKER['autostart'],
         'Start at the first odometry; false: wait for ~/start.'),
    Spec('start_delay', TRACKER['start_delay'],
         'Time in seconds (s) that cmd_vel must have had a subscriber '
         'before the trajectory starts (zero commands meanwhile), so the first commands are not '
         'lost or late while DDS discovery settles.', 0.0, 60.0),
    Spec('odom_timeout', TRACKER['odom_timeout'],
         'Send zero commands when no odometry came for this long, in '
         'seconds (s).', 1e-3, 3600.0),
    Spec('trigger', 'timer', "'timer': a command every dt on the node clock; 'odometry': one "
         'command answering each odometry (stamped with its stamp), for lock-step.',
         choices=('timer', 'odometry'), read_only=True),
    Spec('max_linear_accel', TRACKER['max_linear_accel'],
         'Limit on the change of the commanded (u, v) in m/s^2, along '
         'the direction of the change; 0 = no limit (zero commands are never limited).',
         0.0, 1e6),
    Spec('max_angular_accel', TRACKER['max_angular_accel'],
         'Limit on the change of the commanded r in rad/s^2; '
         '0 = no limit.', 0.0, 1e6),
    Spec('goal_tolerance', TRACKER['goal_tolerance'],
         'Distance (m) and heading error (rad) within which the '
         'final pose of a trajectory that is not looped counts as reached.', length=2,
         non_negative=True),
    Spec('goal_timeout', TRACKER['goal_timeout'],
         'Time in seconds (s) past the end of a trajectory that is not '
         'looped to keep driving to its final pose until within goal_tolerance; 0 = end at '
         'the end.', 0.0, 3600.0),
) + fleet_specs() + (
    Spec('fleet_feedback', False, 'With a fleet: also publish ~/<name>/reference and '
         '~/<name>/tracking_error for every robot (off: two more publishers and messages per '
         'robot and tick).', read_only=True),
    Spec('summary_robots', 20, "With a fleet: after the fleet's summary line, one line per "
         'robot (RMS, max, final, goal) for the first this many robots, in order; 0 = the '
         "fleet line only. Every robot's figures are in the summary data either way.",
         0, 100000),
) + drive_specs("'body': cmd_vel only; a wheeled drive also gets wheel_cmd = W^+ zeta (rad/s), "
                'and differential or skid_steer use the lookahead law.')

TRAJECTORY_PARAMETERS = {'trajectory', 'trajectory_file', 'size', 'period', 'center',
                         'heading', 'heading_angle', 'spin_rate'}


class _ControllerMethods(DriveConfig, FleetConfig):
    """Methods of ControllerConfig."""

    def check(self):
        """Return why these values cannot go together, or None."""
        return self.fleet_check()

    def make_trajectory(self, read_trajectory):
        """Return the trajectory these parameters describe (``read_trajectory(path)``: a file)."""
        if self.trajectory_file:
            return read_trajectory(self.trajectory_file)
        return AnalyticTrajectory(self.trajectory, self.size, self.period, self.center,
                                  self.heading, self.heading_angle, self.spin_rate)

    def tracker_config(self, drive):
        """Return the tracker's settings; the lookahead law when the robot cannot strafe."""
        lookahead_law = not self.holonomic if drive is None else not drive.holonomic
        return core_config(TrackerConfig, self, lookahead_law=lookahead_law)


ControllerConfig = make_config('ControllerConfig', CONTROLLER_SPECS, _ControllerMethods)
