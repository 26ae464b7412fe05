<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_common</name>
  <version>0.1.0</version>
  <description>ARA shared plain-Python core used by every ara_* package: rigid transforms and quaternions
    (one validation rule), yaw and stamp helpers, the foot / magnet-mode / mission-state / surface-mode
    enums, the mission event names, a typed node-parameter helper and run_node(), the common node main.</description>
  <maintainer email="ara@example.org">ARA team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>ara_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
