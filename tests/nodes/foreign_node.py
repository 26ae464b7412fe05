"""A node of another graph on the suite's names: a publisher on ``surface_assessment`` (it never
publishes: the demo must find it in the graph, not by its data).

``python tests/nodes/foreign_node.py --ros-args -r __node:=NAME`` (``surface_assessor``: a second
node of a suite node's name too).
"""

from __future__ import annotations

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ara_msgs.msg import SurfaceAssessment


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("foreign_node")
    node.create_publisher(
        SurfaceAssessment, "surface_assessment", QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
