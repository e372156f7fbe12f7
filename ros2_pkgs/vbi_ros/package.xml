<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vbi_ros</name>
  <version>0.1.0</version>
  <description>Live ROS 2 emulation of drive-by frequency identification of a cable-stayed
    bridge in cross winds: wind, simulator and estimator nodes, recorder, player, vbi CLI
    (with the pure-physics Python package sim_core).</description>
  <maintainer email="vbi@example.org">vbi maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages (rosdep resolves them to ros-jazzy-*). -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>vbi_interfaces</exec_depend>
  <!-- Python packages: keys of rosdep's python.yaml (apt, or pip for the *-pip keys and
       mcap-ros2-support, which brings mcap, lz4 and zstandard; rosbags brings apsw).
       dask, distributed and foxglove-sdk have no rosdep key: pip install them
       (docs/ros.md). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
