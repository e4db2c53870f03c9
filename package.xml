<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mobile_robot_kinematics</name>
  <version>0.1.0</version>
  <description>
    Kinematic simulation and control of a land-based mobile robot: eta_dot = J(psi) zeta as a
    numpy core, an offline simulation tool, and ROS 2 simulator and controller nodes.
  </description>
  <maintainer email="mobile-robot-kinematics@example.org">mobile_robot_kinematics maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- the scan cast's C kernel (core/_cast.c): a C compiler and the Python headers -->
  <build_depend>python3-dev</build_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- on the pip route interfaces/simulation_interfaces is built instead (see the Makefile) -->
  <exec_depend>simulation_interfaces</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- bags (simulate, the kit and record): rosbags from PyPI through rosdep -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the foxglove executable needs foxglove-sdk, which has no rosdep key: pip install
       foxglove-sdk (requirements.txt), or use foxglove_bridge on a ROS install -->
  <!-- mobile_robot_kinematics.testing, the pytest kit for users' own tests -->
  <exec_depend>python3-pytest</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-websockets</test_depend>
  <!-- a killed recording is read back with mcap (the MCAP project's stream reader), which has
       no rosdep key: pip install mcap (requirements.txt) -->
  <!-- the documentation site (doc/, built by a test; rosdoc2 builds it the same way) -->
  <test_depend>python3-sphinx</test_depend>
  <test_depend>python3-myst-parser-pip</test_depend>
  <test_depend>python3-docutils</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
