# The loopback_simulator section of nav2_bringup's nav2_params.yaml (Jazzy 1.3.13), for
# launch/nav2_loopback.launch.py: the simulator reads it by its own names (update_duration is
# dt; see mobile_robot_kinematics.ros.loopback_plan).
loopback_simulator:
  ros__parameters:
    base_frame_id: "base_footprint"
    odom_frame_id: "odom"
    map_frame_id: "map"
    scan_frame_id: "base_scan"
    update_duration: 0.02
    scan_range_min: 0.05
    scan_range_max: 30.0
    scan_angle_min: -3.1415
    scan_angle_max: 3.1415
    scan_angle_increment: 0.02617
    scan_use_inf: true
