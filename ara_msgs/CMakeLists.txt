cmake_minimum_required(VERSION 3.8)
project(ara_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SurfaceAssessment.msg"
  "msg/MagnetState.msg"
  "msg/RobotMode.msg"
  "msg/DefectRegion.msg"
  "msg/DefectSummary.msg"
  "msg/Defect.msg"
  "msg/DefectMap.msg"
  "srv/SetMagnetMode.srv"
  "srv/AssessSurface.srv"
  "action/InchwormJump.action"
  "action/TrackPath.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs nav_msgs trajectory_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
