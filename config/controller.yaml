# Defaults of the controller node (the values it declares), written from its
# declarations by `make docs`. Use with:
#   ros2 run mobile_robot_kinematics controller --ros-args --params-file config/controller.yaml
/**:
  ros__parameters:
    # Control period, in seconds (s): one cmd_vel per dt on the node clock.
    dt: 0.1
    # Built-in trajectory: line, circle, figure8, square.
    trajectory: 'figure8'
    # CSV file with header t,x,y,psi (t in s, strictly increasing); '' = the built-in one.
    trajectory_file: ''
    # Size of the built-in trajectory in metres (m): line length, circle radius, figure8 half-
    # width, square side.
    size: 1.0
    # Duration of one lap of the built-in trajectory, in seconds (s).
    period: 20.0
    # Centre [x, y] of the built-in trajectory in the odom frame (m).
    center: [0.0, 0.0]
    # Heading along the trajectory: 'tangent', 'fixed' (heading_angle) or 'spin'.
    heading: 'tangent'
    # Heading in rad for 'fixed', and the start heading for 'spin'.
    heading_angle: 0.0
    # Yaw rate in rad/s for heading 'spin'.
    spin_rate: 0.0
    # Feedback gains K = diag(kx, ky, kpsi) in 1/s; [0, 0, 0] = pure inverse kinematics.
    gains: [1.0, 1.0, 1.0]
    # true: command (u, v, r); false: no lateral command, track a lookahead point.
    holonomic: true
    # Distance in metres (m) of the tracked point ahead of the axle when holonomic is false.
    lookahead: 0.1
    # Limit on |(u, v)| in m/s, scaling (u, v) so its direction is kept; 0 = no limit.
    max_linear_speed: 0.0
    # Limit on |r| in rad/s; 0 = no limit.
    max_angular_speed: 0.0
    # Publish geometry_msgs/TwistStamped on cmd_vel, not Twist. Read-only: set it at start-up.
    cmd_vel_stamped: false
    # Frame of the trajectory, of odometry and of ~/path poses. Read-only: set it at start-up.
    odom_frame_id: 'odom'
    # Robot body frame: of ~/tracking_error and TwistStamped. Read-only: set it at start-up.
    base_frame_id: 'base_link'
    # Speed in m/s that times a ~/path whose stamps are all zero.
    path_speed: 0.2
    # Repeat the trajectory; false: stop at its end and log a summary.
    loop: false
    # Start at the first odometry; false: wait for ~/start.
    autostart: true
    # Time in seconds (s) that cmd_vel must have had a subscriber before the trajectory starts
    # (zero commands meanwhile), so the first commands are not lost or late while DDS discovery
    # settles.
    start_delay: 0.25
    # Send zero commands when no odometry came for this long, in seconds (s).
    odom_timeout: 0.5
    # 'timer': a command every dt on the node clock; 'odometry': one command answering each
    # odometry (stamped with its stamp), for lock-step. Read-only: set it at start-up.
    trigger: 'timer'
    # Limit on the change of the commanded (u, v) in m/s^2, along the direction of the change;
    # 0 = no limit (zero commands are never limited).
    max_linear_accel: 0.0
    # Limit on the change of the commanded r in rad/s^2; 0 = no limit.
    max_angular_accel: 0.0
    # Distance (m) and heading error (rad) within which the final pose of a trajectory that is
    # not looped counts as reached.
    goal_tolerance: [0.05, 0.1]
    # Time in seconds (s) past the end of a trajectory that is not looped to keep driving to
    # its final pose until within goal_tolerance; 0 = end at the end.
    goal_timeout: 0.0
    # Number of robots; 1 with robot_offset 0 keeps the plain topic and frame names, more scope
    # them by robot name. Read-only: set it at start-up.
    robot_count: 1
    # The robots' names (as nav2_bringup's robots: robot1, robot2 ...), each scoping its
    # topics; when given, robot_count is their number and robot_prefix / robot_offset are not
    # used. [''] = named by robot_prefix. Read-only: set it at start-up.
    robot_names: ['']
    # Robot i is named <robot_prefix><robot_offset + i>: its topics <name>/cmd_vel, <name>/odom
    # ..., its frames <name>/odom -> <name>/base_link. Read-only: set it at start-up.
    robot_prefix: 'robot_'
    # Index of the first robot, so that several processes can share one fleet (e.g. 0 and 500).
    # Read-only: set it at start-up.
    robot_offset: 0
    # Start poses of a fleet, flat [x0, y0, psi0, x1, ...] in m and rad; empty: the grid
    # (formation_spacing, formation_columns). Read-only: set it at start-up.
    initial_poses: []
    # Distance in metres (m) between neighbours of the start grid: robot_0 at (0, 0), columns
    # along +x, rows along +y, headings 0. Read-only: set it at start-up.
    formation_spacing: 1.0
    # Robots per row of the start grid, by global index; 0 = ceil(sqrt(robot_count)). Processes
    # sharing a fleet set the same value. Read-only: set it at start-up.
    formation_columns: 0
    # With a fleet: also publish ~/<name>/reference and ~/<name>/tracking_error for every robot
    # (off: two more publishers and messages per robot and tick). Read-only: set it at start-
    # up.
    fleet_feedback: false
    # With a fleet: after the fleet's summary line, one line per robot (RMS, max, final, goal)
    # for the first this many robots, in order; 0 = the fleet line only. Every robot's figures
    # are in the summary data either way.
    summary_robots: 20
    # 'body': cmd_vel only; a wheeled drive also gets wheel_cmd = W^+ zeta (rad/s), and
    # differential or skid_steer use the lookahead law. Read-only: set it at start-up.
    drive: 'body'
    # Wheel radius in metres (m).
    wheel_radius: 0.05
    # Distance between left and right wheels in metres (m) (differential, skid_steer).
    track_width: 0.3
    # Half the distance between front and rear axles in metres (m) (mecanum, skid_steer).
    half_length: 0.15
    # Half the distance between left and right wheels in metres (m) (mecanum).
    half_width: 0.15
    # Distance of each omni wheel from the centre in metres (m).
    base_radius: 0.15
    # Omni wheel positions in degrees, counter-clockwise from the x axis (3 or more). Read-
    # only: set it at start-up.
    omni_angles: [0.0, 120.0, 240.0]
