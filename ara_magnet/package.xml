<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_magnet</name>
  <version>0.1.0</version>
  <description>ARA low level on the host: the Arduino serial protocol, the arduino_bridge node (magnet arrays, wheels, IMU), a fake Arduino and the simavr firmware-in-the-loop runner.</description>
  <maintainer email="ara@example.org">ARA team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>ara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ara_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-serial</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
