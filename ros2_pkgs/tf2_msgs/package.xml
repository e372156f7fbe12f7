<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.1.0</version>
  <description>tf2_msgs/msg/TFMessage (the message of /tf and /tf_static), vendored from
    ros2/geometry2 (tf2_msgs, msg/TFMessage.msg unchanged) because there is no tf2_msgs wheel:
    built by pip into the venv as vbi_interfaces is. Only the message is vendored (not the
    TF2Error message, the FrameGraph service or the LookupTransform action).</description>
  <maintainer email="vbi@example.org">vbi maintainers</maintainer>
  <!-- Upstream: Eitan Marder-Eppstein and the ROS 2 geometry2 maintainers. -->
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
