<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_inchworm</name>
  <version>0.1.0</version>
  <description>ARA inch-worm transformation: URDF model, IK, collision checking, OMPL RRTConnect jump planning,
    the jump sequence, the inchworm_planner and arm_driver nodes.</description>
  <maintainer email="ara@example.org">ARA team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>ara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ara_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- PyPI: python-fcl, ompl (requirements.txt) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
