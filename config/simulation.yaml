# Defaults of the simulator and the controller (the values they declare), written
# from their declarations by `make docs`: the params_file of simulation.launch.py.
/**/simulator:
  ros__parameters:
    dt: 0.1
    initial_pose: [0.0, 0.0, 0.0]
    integration_method: 'euler'
    cmd_timeout: 0.5
    holonomic: true
    max_linear_speed: 0.0
    max_angular_speed: 0.0
    cmd_vel_stamped: false
    odom_frame_id: 'odom'
    base_frame_id: 'base_link'
    publish_tf: true
    tf_layout: 'prefixed'
    pose_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    twist_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    max_catchup: 1.0
    publish_clock: false
    clock_start: 100.0
    speed_factor: 1.0
    lockstep: false
    lockstep_timeout: 1.0
    drive: 'body'
    wheel_radius: 0.05
    track_width: 0.3
    half_length: 0.15
    half_width: 0.15
    base_radius: 0.15
    omni_angles: [0.0, 120.0, 240.0]
    max_wheel_speed: 0.0
    wheel_joint_prefix: ''
    max_linear_accel: 0.0
    max_angular_accel: 0.0
    max_wheel_accel: 0.0
    odom_noise: [0.0, 0.0, 0.0]
    wheel_noise: 0.0
    noise_seed: 0
    simulation_services: true
    entity_name: 'robot'
    publish_ground_truth: false
    world: ''
    map_topic: ''
    map_frame_id: 'map'
    publish_map_odom_tf: true
    scan: true
    scan_frame_id: 'base_scan'
    scan_range_min: 0.05
    scan_range_max: 30.0
    scan_angle_min: -3.141592653589793
    scan_angle_max: 3.141592653589793
    scan_angle_increment: 0.0261
    scan_use_inf: true
    scan_publish_dur: 0.1
    scan_noise_std: 0.0
    robot_radius: 0.0
    footprint: ''
    collisions: true
    robot_count: 1
    robot_names: ['']
    robot_prefix: 'robot_'
    robot_offset: 0
    initial_poses: []
    formation_spacing: 1.0
    formation_columns: 0
/**/controller:
  ros__parameters:
    dt: 0.1
    trajectory: 'figure8'
    trajectory_file: ''
    size: 1.0
    period: 20.0
    center: [0.0, 0.0]
    heading: 'tangent'
    heading_angle: 0.0
    spin_rate: 0.0
    gains: [1.0, 1.0, 1.0]
    holonomic: true
    lookahead: 0.1
    max_linear_speed: 0.0
    max_angular_speed: 0.0
    cmd_vel_stamped: false
    odom_frame_id: 'odom'
    base_frame_id: 'base_link'
    path_speed: 0.2
    loop: false
    autostart: true
    start_delay: 0.25
    odom_timeout: 0.5
    trigger: 'timer'
    max_linear_accel: 0.0
    max_angular_accel: 0.0
    goal_tolerance: [0.05, 0.1]
    goal_timeout: 0.0
    robot_count: 1
    robot_names: ['']
    robot_prefix: 'robot_'
    robot_offset: 0
    initial_poses: []
    formation_spacing: 1.0
    formation_columns: 0
    fleet_feedback: false
    summary_robots: 20
    drive: 'body'
    wheel_radius: 0.05
    track_width: 0.3
    half_length: 0.15
    half_width: 0.15
    base_radius: 0.15
    omni_angles: [0.0, 120.0, 240.0]
