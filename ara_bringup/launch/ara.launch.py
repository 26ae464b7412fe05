"""The ARA suite for a robot with ROS 2 Jazzy installed: ``ros2 launch ara_bringup ara.launch.py``.

Arguments: ``namespace:=/ara1`` (the whole robot under a namespace), ``sim:=true`` (also the
simulated world; the fake Arduino is started by ``ara-bringup --sim``, or by hand:
``ara-fake-arduino --link /tmp/ara_arduino``), ``foxglove:=true`` (also the live view, a Foxglove
WebSocket server: ara_inspection's ``live_view``), ``params_dir:=DIR`` (a folder of <node>.yaml
files replacing the packages' own). Same nodes, executables and parameter files as
``ara-bringup`` (a test checks that every one named here exists).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# (package, executable, parameter file in <package>/config/, the launch argument that must be true
# for it to start: None = always)
NODES = [
    ("ara_sim", "sim_world", "sim_world.yaml", "sim"),
    ("ara_magnet", "arduino_bridge", "arduino_bridge.yaml", None),
    ("ara_perception", "surface_assessor", "surface_assessor.yaml", None),
    ("ara_mobile", "odometry", "odometry.yaml", None),
    ("ara_mobile", "marker_localizer", "marker_localizer.yaml", None),
    ("ara_mobile", "mobile_tracker", "mobile_tracker.yaml", None),
    ("ara_inchworm", "arm_driver", "arm_driver.yaml", None),
    ("ara_inchworm", "inchworm_planner", "inchworm_planner.yaml", None),
    ("ara_inspection", "inspector", "inspector.yaml", None),
    ("ara_switching", "switching_controller", "switching_controller.yaml", None),
    ("ara_inspection", "live_view", "live_view.yaml", "foxglove"),
]


def _params(package, filename, params_dir, sim):
    """Lowest priority first, each a partial override of the ones before (as ara-bringup does):
    the package's file, ara_bringup's per-robot file, ara_bringup's sim file, the robot's own."""
    bringup = os.path.join(get_package_share_directory("ara_bringup"), "config")
    candidates = [
        os.path.join(get_package_share_directory(package), "config", filename),
        os.path.join(bringup, filename),
    ]
    if sim:
        candidates.append(os.path.join(bringup, "sim", filename))
    if params_dir:
        candidates.append(os.path.join(params_dir, filename))
    return [c for c in candidates if os.path.isfile(c)]


def _nodes(context):
    ns = LaunchConfiguration("namespace").perform(context)
    params_dir = LaunchConfiguration("params_dir").perform(context)
    sim = LaunchConfiguration("sim").perform(context).lower() in ("true", "1")
    actions = []
    for package, executable, filename, only_with in NODES:
        actions.append(
            Node(
                package=package,
                executable=executable,
                name=executable,
                namespace=ns,
                parameters=_params(package, filename, params_dir, sim),
                output="screen",
                respawn=LaunchConfiguration("respawn").perform(context) == "true",
                condition=IfCondition(LaunchConfiguration(only_with)) if only_with else None,
            )
        )
    return actions


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("namespace", default_value="", description="robot namespace, e.g. /ara1"),
            DeclareLaunchArgument("sim", default_value="false", description="also start ara_sim's sim_world"),
            DeclareLaunchArgument(
                "foxglove", default_value="false", description="also start the live view (Foxglove WebSocket server)"
            ),
            DeclareLaunchArgument("params_dir", default_value="", description="folder of <node>.yaml overrides"),
            DeclareLaunchArgument("respawn", default_value="false", description="restart nodes that die"),
            OpaqueFunction(function=_nodes),
        ]
    )
