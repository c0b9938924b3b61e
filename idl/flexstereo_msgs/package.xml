<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- For ROS 2 users only (flexstereo itself never reads this): see docs/messages.md, "Using the types
     from ROS 2". -->
<package format="3">
  <name>flexstereo_msgs</name>
  <version>0.1.0</version>
  <description>flexstereo messages: synchronized stereo image pairs, baseline (relative rig pose)
    estimates, visual relative-pose measurements, the wing-model baseline prior and depth summaries.</description>
  <maintainer email="flexstereo@localhost">flexstereo</maintainer>
  <license>TBD</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
