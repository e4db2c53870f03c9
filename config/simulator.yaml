# Defaults of the simulator node (the values it declares). Use with:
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
    # true: u, v and r are all applied; false: v is ignored (differential drive, unicycle).
    holonomic: true
    # Limit on |(u, v)| in m/s, scaling (u, v) so its direction is kept; 0 = no limit.
    max_linear_speed: 0.0
    # Limit on |r| in rad/s; 0 = no limit.
    max_angular_speed: 0.0
    # Subscribe geometry_msgs/TwistStamped on cmd_vel instead of Twist (a zero stamp = now).
    cmd_vel_stamped: false
    # Frame of the pose: header.frame_id of odom and the TF parent.
    odom_frame_id: 'odom'
    # Frame of the robot body: child_frame_id of odom.
    base_frame_id: 'base_link'
    # Broadcast odom -> base_link on /tf when tf2_ros is installed.
    publish_tf: true
    # Variances (x, y, z, roll, pitch, yaw) on the diagonal of odom pose.covariance.
    pose_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    # Variances (u, v, w, roll, pitch, yaw rates) on the diagonal of odom twist.covariance.
    twist_covariance_diagonal: [1.0e-06, 1.0e-06, 1000000000000.0, 1000000000000.0, 1000000000000.0, 1.0e-06]
    # Longest clock gap, in seconds (s), that is integrated; a longer one is skipped.
    max_catchup: 1.0
