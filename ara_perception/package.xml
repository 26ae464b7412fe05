<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ara_perception</name>
  <version>0.1.0</version>
  <description>ARA perception: pass-through, voxel, RANSAC planes, Algorithm 1 boundary, Algorithm 2 and footprint foothold search, height check; the surface_assessor node and the ara-assess CLI.</description>
  <maintainer email="ara@example.org">ARA team</maintainer>
  <license>BSD-2-Clause</license>

  <exec_depend>ara_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ara_msgs</exec_depend>
  <exec_depend>ara_inchworm</exec_depend>  <!-- the arm's reach table (ara_inchworm.reach, NumPy only) -->
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-open3d-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
