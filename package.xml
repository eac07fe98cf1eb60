<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_manip_planner</name>
  <version>0.1.0</version>
  <description>Contact-mode-guided RRT for moving a cable-suspended object with several drones, using environment contacts (sliding, pivoting, resting) in a vertical plane.</description>
  <maintainer email="maintainers@uav-manip-planner.dev">uav_manip_planner maintainers</maintainer>
  <license file="LICENSE">BSD-3-Clause</license>

  <!-- ROS: the nodes, their interfaces and the launch file -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>uav_manip_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- The core (rosdep keys: system packages, ROS packages, and pip keys where no system package exists).
       pymunk, daqp, foxglove-sdk and ray (sweeps on a Ray cluster) have no rosdep key: docs/ros.md
       installs them with pip in a venv (versions: requirements.txt). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>proxsuite</exec_depend>
  <exec_depend>python3-qpsolvers-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
