<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_sim</name>
  <version>0.1.0</version>
  <description>Simulated steel structure (planar surfaces with holes, rust, ArUco markers), wheel plant and
    Xtion-like RGB-D camera for the ARA hybrid inspection robot.</description>
  <maintainer email="ara@example.org">ARA control stack team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>ara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>ara_msgs</exec_depend>
  <exec_depend>ara_magnet</exec_depend>
  <exec_depend>ara_perception</exec_depend>
  <exec_depend>ara_mobile</exec_depend>  <!-- the wheel plant (diff_drive_sim) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
