<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_bringup</name>
  <version>0.1.0</version>
  <description>ARA bringup: the launch file, ara-bringup (one process per node), per-robot config, ara-record / ara-replay.</description>
  <maintainer email="ara@example.org">ARA team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>ara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ara_msgs</exec_depend>
  <exec_depend>ara_magnet</exec_depend>
  <exec_depend>ara_perception</exec_depend>
  <exec_depend>ara_mobile</exec_depend>
  <exec_depend>ara_inchworm</exec_depend>
  <exec_depend>ara_inspection</exec_depend>
  <exec_depend>ara_switching</exec_depend>
  <exec_depend>ara_sim</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-rosbags</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
