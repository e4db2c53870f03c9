# Defaults of the simulator node (the values it declares), written from its
# declarations by `make docs`. Use with:
#   ros2 run mobile_robot_kinematics simulator --ros-args --params-file config/simulator.yaml
/**:
  ros__parameters:
    # Timer period and integration step, in seconds (s).
    dt: 0.1
    # Pose [x (m), y (m), psi (rad)] in the odom frame at start-up and after ~/reset.
    initial_pose: [0.0, 0.0, 0.0]
    # Integrator of eta_dot = J(psi) zeta: 'euler' (the lecture's), 'rk4' or 'exact'.
    integration_method: 'euler'
    # Stop when no command came for this long, in seconds (s); 0 disables the timeout.
    cmd_timeout: 0.5
    # With drive 'body': true applies u, v and r; false ignores v (a unicycle). A wheeled drive
    # decides this itself.
    holonomic: true
    # Limit on |(u, v)| in m/s, scaling (u, v) so its direction is kept; 0 = no limit.
    max_linear_speed: 0.0
    # Limit on |r| in rad/s; 0 = no limit.
    max_angular_speed: 0.0
    # Subscribe geometry_msgs/TwistStamped on cmd_vel instead of Twist (a zero stamp = now).
    # Read-only: set it at start-up.
    cmd_vel_stamped: false
    # Frame of the pose: header.frame_id of odom and the TF parent. Read-only: set it at start-
    # up.
    odom_frame_id: 'odom'
    # Frame of the robot body: child_frame_id of odom. Read-only: set it at start-up.
    base_frame_id: 'base_link'
    # Broadcast odom -> base_link on /tf when tf2_ros is installed.
    publish_tf: true
    # A fleet's frames and TF: 'prefixed' (<name>/odom -> <name>/base_link, all on /tf) or
    # 'namespaced' (as nav2_bringup's multi-robot launch reads them: plain frame ids, each
    # robot on its own <name>/tf). Read-only: set it at start-up.
    tf_layout: 'prefixed'
    # Variances (x, y, z, roll, pitch, yaw) on the diagonal of odom pose.covariance.
    pose_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    # Variances (u, v, w, roll, pitch, yaw rates) on the diagonal of odom twist.covariance.
    twist_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    # Longest clock gap, in seconds (s), that is integrated; a longer one is skipped.
    max_catchup: 1.0
    # Own simulated time: publish rosgraph_msgs/Clock on /clock, stepping by dt each tick;
    # other nodes then run with use_sim_time. Read-only: set it at start-up.
    publish_clock: false
    # Simulated time of the first tick with publish_clock, in seconds (s); above 0, which sim-
    # time nodes read as no clock yet. Read-only: set it at start-up.
    clock_start: 100.0
    # Simulated seconds per wall second with publish_clock: a tick every dt / speed_factor of
    # wall time.
    speed_factor: 1.0
    # With publish_clock: step the clock only when every controller answered the last odometry
    # (or after lockstep_timeout). Read-only: set it at start-up.
    lockstep: false
    # Wall time in seconds (s) that lock-step waits for answers before it runs on at
    # speed_factor.
    lockstep_timeout: 1.0
    # 'body': commands are body twists; a wheeled drive also takes wheel_cmd (rad/s) and
    # publishes joint_states. Read-only: set it at start-up.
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
    # Limit on every wheel speed in rad/s, scaling all wheels together so the motion keeps its
    # direction; 0 = no limit.
    max_wheel_speed: 0.0
    # Prefix of the wheel joint names in joint_states (e.g. 'robot1_'). Read-only: set it at
    # start-up.
    wheel_joint_prefix: ''
    # Limit on the rate of change of (u, v) in m/s^2, along the direction of the change: the
    # twist ramps to the command; 0 = no limit.
    max_linear_accel: 0.0
    # Limit on the rate of change of r in rad/s^2; 0 = no limit.
    max_angular_accel: 0.0
    # Limit on every wheel acceleration in rad/s^2, all wheels ramping together so the motion
    # keeps its direction; 0 = no limit.
    max_wheel_accel: 0.0
    # Standard deviations of the odometry velocity error on (u, v, r) in (m/s, m/s, rad/s), one
    # draw per dt of time held over it: odom drifts from ground_truth by a variance of sigma^2
    # dt per second.
    odom_noise: [0.0, 0.0, 0.0]
    # Standard deviation of each measured wheel speed in rad/s (slip), applied before W;
    # joint_states report the measured wheels.
    wheel_noise: 0.0
    # Seed of the odometry noise: the same seed gives the same run. Read-only: set it at start-
    # up.
    noise_seed: 0
    # Offer the simulation standard's services and action (~/spawn_entity, ~/step_simulation,
    # ...); false saves the SingleThreadedExecutor their cost on every wake (make bench 7a).
    # Read-only: set it at start-up.
    simulation_services: true
    # Name of the single robot as an entity of the simulation services (a fleet's robots are
    # named by robot_prefix); its topics keep their names. Read-only: set it at start-up.
    entity_name: 'robot'
    # Publish ground_truth (the true pose and twist) also without noise; with noise it is
    # always published. Read-only: set it at start-up.
    publish_ground_truth: false
    # Map YAML (nav2_map_server format) loaded at start: a path or package://PKG/...; '' = the
    # endless empty plane. Read-only: set it at start-up.
    world: ''
    # Without world: take the map from this OccupancyGrid topic (e.g. a running map server's
    # /map); '' = none. Read-only: set it at start-up.
    map_topic: ''
    # Frame of the map (header.frame_id of /map, the parent of map -> odom); initialpose may be
    # given in it too. Read-only: set it at start-up.
    map_frame_id: 'map'
    # With a map: broadcast map -> odom on /tf, so that map -> odom -> base is the true pose (a
    # perfect localizer; tf2_ros needed). Read-only: set it at start-up.
    publish_map_odom_tf: true
    # Publish a LaserScan on scan for every robot while a map is loaded. Read-only: set it at
    # start-up.
    scan: true
    # Frame of the scans (a fixed joint at the base origin in the robot description). Read-
    # only: set it at start-up.
    scan_frame_id: 'base_scan'
    # range_min of the scans, in metres (m).
    scan_range_min: 0.05
    # range_max of the scans, in metres (m).
    scan_range_max: 30.0
    # First beam angle, in radians (rad) from the robot x axis.
    scan_angle_min: -3.141592653589793
    # Last beam angle at most, in radians (rad).
    scan_angle_max: 3.141592653589793
    # Angle between beams, in radians (rad).
    scan_angle_increment: 0.0261
    # A beam that hits nothing within range_max reads inf; false: range_max + 1 m (above
    # range_max, so consumers drop it).
    scan_use_inf: true
    # Period of the scans in simulated seconds (s); at most one a tick.
    scan_publish_dur: 0.1
    # Standard deviation of Gaussian range noise, in metres (m); seeded per robot by noise_seed
    # (the same seed, the same scans).
    scan_noise_std: 0.0
    # Radius of a circular footprint, in metres (m); 0 with footprint '' = the robot
    # description's body (its bounding circle).
    robot_radius: 0.0
    # Footprint polygon in the base frame, as Nav2 costmaps give it: '[[x0, y0], [x1, y1],
    # ...]' in metres (m), 3 or more points; '' = robot_radius.
    footprint: ''
    # With a map: a robot stops at the first contact with an occupied cell or another robot
    # instead of passing through.
    collisions: true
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
